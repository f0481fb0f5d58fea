"""Measurements behind ``dualkin bench`` and ``benchmarks/engine.py`` (never asserted by tests).

The protocol of every ratio: the two contenders are measured side by side in one process,
**alternated** — each round times the Pinocchio side, then the dual side (pin, dual, pin,
dual, …; the pairs of a table follow each other within the round) — and the ratio
Pinocchio / dual is computed *per round*. A row gives the median of the per-round ratios
over ``rounds`` (``ratio``), their range (``ratio_min`` … ``ratio_max``) and, as an extra
only, the ratio of the two best times (``ratio_best``). Each timing repeats its callable
``number`` times, the same for both sides, chosen before the rounds so that one pair lasts
at least :data:`MIN_TIME` (timeit's rule; 1 for a 10⁴ batch), with the garbage collector
off. Per-configuration times are the medians over the rounds. The dual side is timed from
q as a user calls it: ``dm.forward_kinematics(Q, …)`` with its input checks and result
object, and whatever is then asked of the result. Before the rounds each callable runs
twice (compilation or cache load, first allocations, pool threads).
"""

from __future__ import annotations

import gc
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

__all__ = ["BENCH_ROBOTS", "FK_CASES", "MIN_TIME", "agreement_rows", "alternated", "cayley_rows",
           "compile_seconds", "fk_rows", "jacobian_rows", "latency_rows", "tangent_rows"]

#: robots of the FK table by default (``ur5`` is accepted too)
BENCH_ROBOTS = ("panda", "talos_full", "tiago_dual")
#: the four columns of :func:`fk_rows`
FK_CASES = ("data_q", "fresh_q", "data_qv", "fresh_qv")
#: seconds a timed pair lasts at least (``number`` repetitions per timing)
MIN_TIME = 0.005


def _timed(fn, number: int) -> float:
    t0 = time.perf_counter()
    for _ in range(number):
        fn()
    return (time.perf_counter() - t0) / number


def alternated(pairs: dict, rounds: int = 5, min_time: float = MIN_TIME) -> dict:
    """Time every ``key: (a, b)`` pair of callables alternately: ``{key: (ta, tb, number)}``.

    Per round and key, a then b, ``number`` calls each; ``ta`` / ``tb`` are arrays of the
    seconds per call, one per round.
    """
    numbers = {}
    for key, (a, b) in pairs.items():
        a(), b(), a(), b()
        numbers[key] = max(1, math.ceil(min_time / max(_timed(a, 1) + _timed(b, 1), 1e-9)))
    out = {key: ([], []) for key in pairs}
    enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(rounds):
            for key, (a, b) in pairs.items():
                out[key][0].append(_timed(a, numbers[key]))
                out[key][1].append(_timed(b, numbers[key]))
    finally:
        if enabled:
            gc.enable()
    return {key: (np.array(ta), np.array(tb), numbers[key]) for key, (ta, tb) in out.items()}


def _summary(ta, tb, number, per: int = 1, a="pin", b="dual", ratio="ratio", scale=1e9,
             unit="ns") -> dict:
    r = ta / tb
    return {f"{a}_{unit}": scale * float(np.median(ta)) / per,
            f"{b}_{unit}": scale * float(np.median(tb)) / per,
            ratio: float(np.median(r)), f"{ratio}_min": float(r.min()),
            f"{ratio}_max": float(r.max()), f"{ratio}_best": float(ta.min() / tb.min()),
            "rounds": len(r), "number": number}


def _setup(name: str, n: int, seed: int):
    """(robot, pin data, DualModel, Q (n, nq) within the limits, V (n, nv) standard normal)."""
    from ..robots import load, random_configurations, random_velocities
    from .model import DualModel

    robot = load(name, geometry=False)
    return (robot, robot.model.createData(), DualModel(robot.model, robot.name),
            random_configurations(robot.model, n, rng=seed),
            random_velocities(robot.model, n, rng=seed + 1))


def _threads() -> int:
    from .._threads import threads

    return threads()


def fk_rows(robots=BENCH_ROBOTS, sizes=(10_000,), rounds: int = 5, seed: int = 0,
            progress=None) -> list:
    """FK of every joint: ``pin.forwardKinematics`` looped over N configurations vs one dual call.

    Four pairs per robot and N (:data:`FK_CASES`), the Pinocchio side
    ``for q in Q: pin.forwardKinematics(model, pdata, q)`` (``…, q, v`` over ``zip(Q, V)``
    for the ``_qv`` cases), the dual side

    * ``data_q`` / ``data_qv``: ``dm.forward_kinematics(Q[, V], data=data)`` into a DualData
      made once (``data = dm.create_data(N)``);
    * ``fresh_q`` / ``fresh_qv``: ``dm.forward_kinematics(Q[, V])``, a result owning new buffers.

    Row: ``robot``, ``N``, ``njoints``, ``threads``, ``pin_q_ns`` / ``pin_qv_ns`` (median
    Pinocchio time per configuration over both pairs), and per case ``{case}_pin_ns``,
    ``{case}_dual_ns`` (per configuration), ``{case}_ratio`` (median of the per-round
    ratios), ``{case}_ratio_min`` / ``_max`` / ``_best``.
    """
    rows = []
    for name in robots:
        for n in sizes:
            rows.append(_fk_row(name, n, rounds, seed))
            if progress is not None:
                progress(rows[-1])
    return rows


def _pin_fk(model, pdata, Q, V=None):
    """``pin.forwardKinematics`` on one configuration (Q of shape (nq,)) or looped over Q."""
    import pinocchio as pin

    fk = pin.forwardKinematics
    if Q.ndim == 1:
        return (lambda: fk(model, pdata, Q)) if V is None else (lambda: fk(model, pdata, Q, V))

    def loop_q():
        for q in Q:
            fk(model, pdata, q)

    def loop_qv():
        for q, v in zip(Q, V):
            fk(model, pdata, q, v)

    return loop_q if V is None else loop_qv


def _fk_row(name: str, n: int, rounds: int, seed: int) -> dict:
    robot, pdata, dm, Q, V = _setup(name, n, seed)
    data, fk = dm.create_data(n), dm.forward_kinematics
    pin_q, pin_qv = _pin_fk(robot.model, pdata, Q), _pin_fk(robot.model, pdata, Q, V)
    timed = alternated({
        "data_q": (pin_q, lambda: fk(Q, data=data)),
        "fresh_q": (pin_q, lambda: fk(Q)),
        "data_qv": (pin_qv, lambda: fk(Q, V, data=data)),
        "fresh_qv": (pin_qv, lambda: fk(Q, V)),
    }, rounds)
    row = {"robot": name, "N": n, "njoints": dm.njoints - 1, "threads": _threads()}
    for v in ("q", "qv"):
        both = np.concatenate([timed[f"data_{v}"][0], timed[f"fresh_{v}"][0]])
        row[f"pin_{v}_ns"] = 1e9 * float(np.median(both)) / n
    for case, (ta, tb, number) in timed.items():
        row.update({f"{case}_{k}": x for k, x in _summary(ta, tb, number, n).items()})
    return row


def latency_rows(robot: str = "panda", sizes=(1, 8), rounds: int = 5, seed: int = 0,
                 min_time: float = 0.02) -> list:
    """Small calls into a reused DualData: ``dm.forward_kinematics(q[, v], data=data)`` vs
    Pinocchio, timeit-style (``number`` calls per timing, a pair ≥ ``min_time`` s).

    N = 1: q of shape ``(nq,)`` (``data = dm.create_data(1)``) vs one
    ``pin.forwardKinematics(model, pdata, q)``; N > 1: Q ``(N, nq)`` vs N looped calls.
    With and without v. Row: ``robot``, ``N``, ``v``, ``pin_us`` / ``dual_us`` (per call:
    the whole loop / the one dual call), ``ratio`` and its range.
    """
    rows = []
    for n in sizes:
        for v, (ta, tb, number) in alternated(_latency_pairs(robot, n, seed), rounds,
                                              min_time).items():
            rows.append({"robot": robot, "N": n, "v": v, "threads": _threads(),
                         **_summary(ta, tb, number, scale=1e6, unit="us")})
    return rows


def _latency_pairs(robot: str, n: int, seed: int) -> dict:
    r, pdata, dm, Q, V = _setup(robot, n, seed)
    data, fk = dm.create_data(n), dm.forward_kinematics
    if n == 1:
        Q, V = Q[0], V[0]
    return {False: (_pin_fk(r.model, pdata, Q), lambda: fk(Q, data=data)),
            True: (_pin_fk(r.model, pdata, Q, V), lambda: fk(Q, V, data=data))}


def jacobian_rows(robots=("panda", "talos_full"), n: int = 10_000, rounds: int = 5,
                  seed: int = 0, progress=None) -> list:
    """Jacobians of N configurations, per configuration, into a reused DualData.

    * ``joint_jacobians``: ``dm.forward_kinematics(Q, data=data).joint_jacobians()`` vs
      ``for q in Q: pin.computeJointJacobians(model, pdata, q)``;
    * ``frame LOCAL`` / ``WORLD`` / ``LOCAL_WORLD_ALIGNED``:
      ``dm.forward_kinematics(Q, data=data).frame_jacobian(f, r)`` vs
      ``computeJointJacobians`` + ``updateFramePlacements`` + ``getFrameJacobian(model,
      pdata, f, r)`` per q, with f the robot's default end-effector frame
      (``dualkin.robots.load(name).end_effector``).

    Row: ``robot``, ``N``, ``what``, ``frame``, ``pin_ns``, ``dual_ns``, ``ratio`` and range.
    """
    rows = []
    for name in robots:
        robot, pairs = _jacobian_pairs(name, n, seed)
        for what, (ta, tb, number) in alternated(pairs, rounds).items():
            rows.append({"robot": name, "N": n, "what": what, "frame": robot.end_effector,
                         "threads": _threads(), **_summary(ta, tb, number, n)})
            if progress is not None:
                progress(rows[-1])
    return rows


def _jacobian_pairs(name: str, n: int, seed: int):
    import pinocchio as pin

    robot, pdata, dm, Q, _ = _setup(name, n, seed)
    model, data, f = robot.model, dm.create_data(n), robot.end_effector_id

    def pin_joint():
        for q in Q:
            pin.computeJointJacobians(model, pdata, q)

    pairs = {"joint_jacobians": (pin_joint,
                                 lambda: dm.forward_kinematics(Q, data=data).joint_jacobians())}
    for ref in (pin.LOCAL, pin.WORLD, pin.LOCAL_WORLD_ALIGNED):
        def pin_frame(ref=ref):
            for q in Q:
                pin.computeJointJacobians(model, pdata, q)
                pin.updateFramePlacements(model, pdata)
                pin.getFrameJacobian(model, pdata, f, ref)

        def dual_frame(ref=ref):
            return dm.forward_kinematics(Q, data=data).frame_jacobian(f, ref)

        pairs[f"frame {ref.name}"] = (pin_frame, dual_frame)
    return robot, pairs


def cayley_rows(robot: str = "panda", n: int = 10_000, order: int = 3, rounds: int = 5,
                seed: int = 0) -> list:
    """Cayley-``order`` coordinates of every joint as a multiple of the FK call that made them.

    Alternated pair: ``res.placements.cayley(order, "auto")`` (all joints, N configurations;
    ``res`` from the last FK call) and ``res = dm.forward_kinematics(Q, data=data)``. Row:
    ``robot``, ``N``, ``order``, ``joints``, ``cayley_ns`` / ``fk_ns`` per configuration,
    ``multiple`` = Cayley / FK (median of the per-round multiples) and its range.
    """
    _, _, dm, Q, _ = _setup(robot, n, seed)
    data = dm.create_data(n)
    state = {"res": dm.forward_kinematics(Q, data=data)}

    def fk():
        state["res"] = dm.forward_kinematics(Q, data=data)

    ta, tb, number = alternated(
        {"cayley": (lambda: state["res"].placements.cayley(order, "auto"), fk)}, rounds)["cayley"]
    return [{"robot": robot, "N": n, "order": order, "joints": dm.njoints, "threads": _threads(),
             **_summary(ta, tb, number, n, a="cayley", b="fk", ratio="multiple")}]


_CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from dualkin._threads import set_threads
from dualkin.bridge import DualModel
from dualkin.robots import load, random_configurations, random_velocities
name, n, threads = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
if threads:
    set_threads(threads)
model = load(name, geometry=False).model
dm = DualModel(model, name)
Q = random_configurations(model, n, rng=0)
V = random_velocities(model, n, rng=1)
t1 = time.perf_counter()
dm.forward_kinematics(Q, V)
t2 = time.perf_counter()
dm.forward_kinematics(Q, V)
t3 = time.perf_counter()
print(json.dumps({"import_and_setup_s": t1 - t0, "first_call_s": t2 - t1, "second_call_s": t3 - t2}))
"""


def compile_seconds(robot: str = "panda", n: int = 10_000, threads: int | None = None) -> dict:
    """The first FK call (q and v of N configurations) of a fresh process, twice.

    Two subprocesses share a ``NUMBA_CACHE_DIR`` that starts as an empty temporary folder:
    in the first, the first call compiles the FK kernel (``compile_s``); in the second it
    loads numba's cache (``cache_load_s``). Both include the import of numba and the
    kernel module. ``second_call_s``: the call after it, in the first process.
    """
    pkg = Path(__file__).resolve().parents[2]
    with tempfile.TemporaryDirectory(prefix="dualkin-bench-cache-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache,
                   PYTHONPATH=os.pathsep.join(filter(None, [str(pkg),
                                                             os.environ.get("PYTHONPATH")])))
        runs = []
        for _ in range(2):
            out = subprocess.run([sys.executable, "-c", _CHILD, robot, str(n), str(threads or 0)],
                                 capture_output=True, text=True, env=env, check=False)
            if out.returncode != 0:
                raise RuntimeError(f"compile run failed:\n{out.stderr}")
            runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return {"robot": robot, "N": n, "compile_s": runs[0]["first_call_s"],
            "cache_load_s": runs[1]["first_call_s"], "second_call_s": runs[0]["second_call_s"],
            "import_and_setup_s": runs[0]["import_and_setup_s"]}


def agreement_rows(targets=None, samples: int = 200, seed: int = 0, progress=None) -> list:
    """numba vs numpy backend: largest scale-relative difference of the node buffers.

    ``targets``: (name, mimic) pairs, default every model of
    :func:`dualkin.bridge.validate.validation_targets`. Inputs: half the configurations
    within the joint limits, half outside, standard-normal velocities. ``placements`` /
    ``twists``: max over nodes and configurations of max|numba − numpy| / max(1,
    max|numpy|) per dual quaternion / twist (``res._node_dq`` / ``res._node_tw``, first N
    columns). Row: ``model``, ``status`` ("ok" or "skipped" with ``reason``), ``nq``,
    ``nodes``, ``placements``, ``twists``, ``max``.
    """
    from ..robots import load, random_configurations, random_velocities
    from .model import DualModel

    if targets is None:
        from .validate import validation_targets

        targets = validation_targets()

    def rel(a, b):
        den = np.maximum(1.0, np.abs(b).max(axis=1))
        return float((np.abs(a - b).max(axis=1) / den).max(initial=0.0))

    rows = []
    for name, mimic in targets:
        label = f"{name}+mimic" if mimic else name
        try:
            model = load(name, mimic=mimic, geometry=False).model
            dm = DualModel(model, label)
        except (RuntimeError, ValueError, NotImplementedError, ImportError) as exc:
            rows.append({"model": label, "status": "skipped", "reason": str(exc)[:100]})
        else:
            rng = np.random.default_rng(seed)
            Q = np.concatenate([
                random_configurations(model, samples - samples // 2, rng=rng),
                random_configurations(model, samples // 2, rng=rng, outside_limits=True)])
            V = random_velocities(model, samples, rng=rng)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                a = dm.forward_kinematics(Q, V, backend="numba")
                b = dm.forward_kinematics(Q, V, backend="numpy")
            row = {"model": label, "status": "ok", "nq": dm.nq, "nodes": dm.n_nodes,
                   "placements": rel(a._node_dq[..., :samples], b._node_dq[..., :samples]),
                   "twists": rel(a._node_tw[..., :samples], b._node_tw[..., :samples])}
            row["max"] = max(row["placements"], row["twists"])
            rows.append(row)
        if progress is not None:
            progress(rows[-1])
    return rows


def tangent_rows(n_poses: int = 1_000_000, rounds: int = 3, n: int = 3, operators=None,
                 progress=None) -> list:
    """:func:`dualkin.kinematics.fast.tangent_rows` (fast tangent operators vs the numpy
    reference, per pose; its own protocol: best round) with ``pin.Jexp6`` / ``pin.Jlog6``
    looped over ≤ 10⁴ of the same dual Euler vectors as peers of ``dexp``, ``dexp_body``
    and ``dexp_inv_body`` (per call)."""
    import pinocchio as pin

    from ..kinematics import tangent_bench

    _, a, _ = tangent_bench.tangent_samples(n_poses, n, 0)
    motions = [pin.Motion(a.dual[i], a.real[i]) for i in range(min(10_000, n_poses))]
    placements = [pin.exp6(m) for m in motions]
    peers = [{"name": "pin.Jexp6", "fn": lambda: [pin.Jexp6(m) for m in motions],
              "calls": len(motions), "operators": ("dexp", "dexp_body")},
             {"name": "pin.Jlog6", "fn": lambda: [pin.Jlog6(M) for M in placements],
              "calls": len(motions), "operators": ("dexp_inv_body",)}]
    if operators is None:
        operators = tangent_bench.OPERATORS
    peers = [p for p in peers if set(p["operators"]) & set(operators)]
    return tangent_bench.tangent_rows(n_poses, rounds, n=n, operators=operators, peers=peers,
                             progress=progress)
