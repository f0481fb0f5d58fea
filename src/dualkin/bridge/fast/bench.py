"""Measurements behind ``dualkin bench`` and ``benchmarks/fk_kernel.py`` (never asserted by tests).

Every comparison is measured side by side in one process, *interleaved*: each round runs
every contender once and the best round of each is kept, so that all contenders get the
quiet moments of a shared machine (PERF.md: the same Pinocchio loop varies 2× between
runs here). Times are per configuration.

Tables:

* :func:`fk_rows` — per robot and N: looped ``pin.forwardKinematics(q)`` /
  ``(q, v)`` against the batched dual FK of every joint (the kernel, into fresh result
  arrays and into reused ones), and the ratios;
* :func:`joint_scaling_rows` — the kernel's cost against the number of joints (revolute
  chains of 1…k joints built here, and the example robots);
* :func:`flatness_rows` — cost per configuration from N = 10³ to 10⁶ (10⁷ with ``big``)
  through the chunked driver (bounded memory);
* :func:`peak_memory_big_run` — a 10⁷-configuration run in a subprocess, its maximum
  resident set (``resource.getrusage``) and wall time;
* :func:`cayley_rows` — Cayley-n (n = 3) of 10⁶ dual quaternions, forward and inverse,
  against SciPy's ``Rotation.from_mrp``/``as_mrp`` on 10⁶ rotations;
* :func:`agreement_rows` — kernel against the numpy reference on every model of
  ``dualkin validate --all``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np

__all__ = [
    "agreement_rows",
    "cayley_rows",
    "pinocchio_tangent_peers",
    "tangent_rows",
    "chain_model",
    "fk_rows",
    "flatness_rows",
    "interleaved",
    "joint_scaling_rows",
    "peak_memory_big_run",
]

BENCH_ROBOTS = ("panda", "ur5", "talos_full", "tiago_dual")


def interleaved(fns: dict, rounds: int, clock=time.perf_counter, seed: int = 0) -> dict:
    """Best time (s) of each callable over ``rounds`` interleaved rounds.

    Each round runs every contender once, in an order shuffled per round (seeded): a fixed
    order would always give the contender that follows a long Pinocchio loop a sleeping
    helper thread and cold caches (≈ 100–200 µs here), the others none.
    """
    rng = np.random.default_rng(seed)
    keys = list(fns)
    best = {k: float("inf") for k in keys}
    for _ in range(rounds):
        for i in rng.permutation(len(keys)):
            k = keys[i]
            t0 = clock()
            fns[k]()
            best[k] = min(best[k], clock() - t0)
    return best


def _load(name):
    from ...robots import load
    from ..model import DualModel

    robot = load(name, geometry=False)
    return robot.model, DualModel(robot.model, robot.name)


def _rounds_for(n: int, base: int) -> int:
    return max(3, min(base, int(2e6 // max(n, 1))))


def fk_rows(robots=BENCH_ROBOTS, sizes=(1, 10, 100, 1000, 10_000, 100_000, 1_000_000),
            rounds: int = 7, seed: int = 0, pin_cap: int = 20_000, progress=None) -> list:
    """Per-configuration times (ns) of dual FK vs looped ``pin.forwardKinematics``.

    Per robot and N: ``pin_q`` / ``pin_qv`` (Pinocchio loop over min(N, pin_cap)
    configurations: its per-call cost does not depend on N), ``dual_q`` / ``dual_qv`` (the
    kernel through :func:`dualkin.bridge.fast.forward_kinematics`, input checks and fresh
    result arrays included), ``dual_q_reuse`` / ``dual_qv_reuse`` (the kernel writing into
    reused arrays, as the chunked driver does), and ``ratio_*`` = pin / dual.
    """
    import pinocchio as pin

    from ...robots import random_configurations, random_velocities
    from . import empty_outputs, forward_kinematics, run_kernel, warm_up

    warm_up()
    rows = []
    for name in robots:
        model, dm = _load(name)
        data = model.createData()
        for n in sizes:
            Q = random_configurations(model, n, rng=seed)
            V = random_velocities(model, n, rng=seed + 1)
            npin = min(n, pin_cap)
            Qp, Vp = Q[:npin], V[:npin]
            Qc = dm.check_configuration(Q)
            out_q = empty_outputs(dm, n)
            out_v = empty_outputs(dm, n, velocities=True)

            def pin_q(Qp=Qp, model=model, data=data):
                for q in Qp:
                    pin.forwardKinematics(model, data, q)

            def pin_qv(Qp=Qp, Vp=Vp, model=model, data=data):
                for q, v in zip(Qp, Vp):
                    pin.forwardKinematics(model, data, q, v)

            fns = {
                "pin_q": pin_q,
                "pin_qv": pin_qv,
                "dual_q": lambda Q=Q, dm=dm: forward_kinematics(dm, Q, backend="numba"),
                "dual_qv": lambda Q=Q, V=V, dm=dm: forward_kinematics(dm, Q, V, backend="numba"),
                "dual_q_reuse": lambda Qc=Qc, o=out_q, dm=dm: run_kernel(dm, Qc, out=o),
                "dual_qv_reuse": lambda Qc=Qc, V=V, o=out_v, dm=dm: run_kernel(dm, Qc, V, out=o),
            }
            best = interleaved(fns, _rounds_for(n, rounds))
            row = {"robot": name, "N": n, "njoints": dm.njoints - 1}
            for k, t in best.items():
                row[k] = 1e9 * t / (npin if k.startswith("pin") else n)
            for k in ("q", "qv"):
                row[f"ratio_{k}"] = row[f"pin_{k}"] / row[f"dual_{k}"]
                row[f"ratio_{k}_reuse"] = row[f"pin_{k}"] / row[f"dual_{k}_reuse"]
            rows.append(row)
            if progress is not None:
                progress(row)
    return rows


def chain_model(k: int):
    """A chain of k revolute joints (axes cycling z, y, x) with random placements (pin.Model)."""
    import pinocchio as pin

    rng = np.random.default_rng(k)
    model = pin.Model()
    model.name = f"chain{k}"
    parent = 0
    joints = [pin.JointModelRZ, pin.JointModelRY, pin.JointModelRX]
    for i in range(k):
        R = pin.Quaternion(*rng.normal(size=4)).normalized().matrix()
        M = pin.SE3(R, rng.normal(size=3) * 0.1)
        parent = model.addJoint(parent, joints[i % 3](), M, f"j{i}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    return model


def joint_scaling_rows(ks=(1, 2, 5, 10, 20, 50, 100, 200), n: int = 20_000, rounds: int = 7,
                       robots=BENCH_ROBOTS, threads=None) -> list:
    """Kernel time per configuration against the number of joints (revolute chains, robots).

    ``ns_q`` / ``ns_qv``: per configuration, into reused arrays; ``ns_per_joint_*`` the
    same divided by the number of joints (flat for a cost linear in the joints).
    """
    from ...robots import random_configurations, random_velocities
    from ..model import DualModel
    from . import empty_outputs, run_kernel, warm_up

    warm_up()
    models = [(f"chain{k}", chain_model(k)) for k in ks]
    for name in robots:
        models.append((name, _load(name)[0]))
    rows = []
    for name, model in models:
        dm = DualModel(model, name)
        Q = dm.check_configuration(random_configurations(model, n, rng=0))
        V = random_velocities(model, n, rng=1)
        oq = empty_outputs(dm, n)
        ov = empty_outputs(dm, n, velocities=True)
        best = interleaved(
            {
                "q": lambda Q=Q, o=oq, dm=dm: run_kernel(dm, Q, out=o, threads=threads),
                "qv": lambda Q=Q, V=V, o=ov, dm=dm: run_kernel(dm, Q, V, out=o, threads=threads),
            },
            rounds,
        )
        nj = dm.njoints - 1
        rows.append({
            "model": name,
            "njoints": nj,
            "ns_q": 1e9 * best["q"] / n,
            "ns_qv": 1e9 * best["qv"] / n,
            "ns_per_joint_q": 1e9 * best["q"] / n / nj,
            "ns_per_joint_qv": 1e9 * best["qv"] / n / nj,
        })
    return rows


def _sampler(model, seed: int):
    from ...robots import random_configurations

    def q(a, b):
        return random_configurations(model, b - a, rng=np.random.default_rng((seed, a)))

    return q


def flatness_rows(robot: str = "panda", sizes=(1000, 10_000, 100_000, 1_000_000),
                  velocities: bool = False, rounds: int = 5, progress: bool = False,
                  seed: int = 0) -> list:
    """Cost per configuration against N through the chunked driver (end-effector kept).

    The sizes up to 10⁶ are measured in the same rounds, in an order shuffled per round
    (seeded), so that the machine's noise — which comes and goes over milliseconds here —
    falls on every N alike; in each round a size of N < 10⁵ runs ``min(10, 10⁵ // N)``
    times in a row (short runs need more samples, as ``timeit`` gives them), larger ones
    once. Beyond 10⁶, q is sampled chunk by chunk and each size runs once, after the rest.

    ``ns_fk``: time inside the FK calls (kernel + input checks) per configuration, best
    of the samples, ``ns_fk_median`` their median, ``samples`` their number;
    ``ns_total``: the whole chunked run (best sample) including the copy of the kept
    placements, and beyond N = 10⁶ (``sampled_in_run``) the sampling of q chunk by chunk
    (below, q is pre-generated).
    """
    from ...robots import random_configurations, random_velocities
    from ..chunked import forward_kinematics_chunked
    from . import warm_up

    warm_up()
    model, dm = _load(robot)
    ee = len(dm.joint_names) - 1
    inputs = {}
    for n in sizes:
        if n <= 1_000_000:
            inputs[n] = (random_configurations(model, n, rng=0),
                         random_velocities(model, n, rng=1) if velocities else None)
        else:
            def v(a, b):
                return random_velocities(model, b - a, rng=np.random.default_rng((1, a)))

            inputs[n] = (_sampler(model, 0), v if velocities else None)
    fk_times = {n: [] for n in sizes}
    totals = {n: [] for n in sizes}
    chunks = {}

    def run(n):
        q, v = inputs[n]
        res = forward_kinematics_chunked(dm, q, v, n=n, joints=[ee], backend="numba",
                                         progress=progress and n >= 1_000_000)
        fk_times[n].append(res.seconds_fk)
        totals[n].append(res.seconds)
        chunks[n] = res.chunk_size

    interleaved = [n for n in sizes if n <= 1_000_000]
    rng = np.random.default_rng(seed)
    for _ in range(rounds):
        for i in rng.permutation(len(interleaved)):
            n = interleaved[i]
            for _ in range(min(10, 100_000 // n) if n < 100_000 else 1):
                run(n)
    for n in sizes:
        if n > 1_000_000:
            run(n)
    return [{
        "robot": robot,
        "N": n,
        "velocities": velocities,
        "chunk": chunks[n],
        "ns_fk": 1e9 * min(fk_times[n]) / n,
        "ns_fk_median": 1e9 * float(np.median(fk_times[n])) / n,
        "samples": len(fk_times[n]),
        "ns_total": 1e9 * min(totals[n]) / n,
        "sampled_in_run": n > 1_000_000,
    } for n in sizes]


_BIG_RUN = r"""
import json, resource, sys, time
import numpy as np
from dualkin.bridge.fast import warm_up
from dualkin.bridge.fast.bench import _load, _sampler
from dualkin.bridge.chunked import forward_kinematics_chunked
from dualkin.robots import random_velocities
robot, n, with_v, progress = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1", sys.argv[4] == "1"


def peak_mb():
    # VmHWM: peak resident set of this process's memory map. (ru_maxrss would also count
    # the parent's pages at fork time: Linux keeps it across exec.)
    try:
        for line in open("/proc/self/status"):
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


warm_up()
model, dm = _load(robot)
rss0 = peak_mb()
v = None
if with_v:
    def v(a, b):
        return random_velocities(model, b - a, rng=np.random.default_rng((1, a)))
t0 = time.perf_counter()
res = forward_kinematics_chunked(dm, _sampler(model, 0), v, n=n, joints=[dm.njoints - 1],
                                 backend="numba", progress=progress)
wall = time.perf_counter() - t0
ee = res.joint_placements
print(json.dumps({"robot": robot, "N": n, "velocities": with_v, "chunk": res.chunk_size,
                  "chunks": res.chunks, "seconds": wall, "seconds_fk": res.seconds_fk,
                  "ns_fk": 1e9 * res.seconds_fk / n, "ns_total": 1e9 * wall / n,
                  "maxrss_MB_before": rss0,
                  "maxrss_MB": peak_mb(),
                  "kept_MB": ee.nbytes / 2**20,
                  "ee_finite": bool(np.isfinite(ee).all())}))
"""


def peak_memory_big_run(robot: str = "panda", n: int = 10_000_000, velocities: bool = False,
                        progress: bool = False) -> dict:
    """Run N configurations through the chunked driver in a fresh subprocess.

    The configurations are sampled chunk by chunk, the end-effector placement of each
    (``N × 8`` doubles) is kept. Returns the subprocess's report: wall and FK seconds,
    ``maxrss_MB`` (peak resident set, ``resource.getrusage``), the size of what was kept.
    """
    env = dict(os.environ)
    src = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(__file__))))
    env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run(
        [sys.executable, "-c", _BIG_RUN, robot, str(n), "1" if velocities else "0",
         "1" if progress else "0"],
        stdout=subprocess.PIPE, stderr=None if progress else subprocess.PIPE, text=True,
        env=env, check=False,
    )
    if out.returncode != 0:
        raise RuntimeError(f"big run failed: {out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def cayley_rows(n_poses: int = 1_000_000, n: int = 3, rounds: int = 5, seed: int = 0) -> list:
    """Cayley-n of 10⁶ dual quaternions (fast kernels) against SciPy MRP on 10⁶ rotations."""
    from scipy.spatial.transform import Rotation

    from ...cayley.fast import cayley_arrays, cayley_inverse_arrays
    from ...quaternion import DualQuaternion

    rng = np.random.default_rng(seed)
    r = rng.normal(size=(n_poses, 4))
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    q = DualQuaternion.from_rotation_translation(r, rng.normal(size=(n_poses, 3)))
    qr, qd = np.ascontiguousarray(q.real), np.ascontiguousarray(q.dual)
    rot = Rotation.from_quat(r[:, [1, 2, 3, 0]])
    mrp = rot.as_mrp()
    vr, vd = cayley_inverse_arrays(qr, qd, n, check=False)
    cayley_arrays(vr, vd, n)  # compile / load
    best = interleaved(
        {
            "scipy_as_mrp": lambda: rot.as_mrp(),
            "dual_inverse": lambda: cayley_inverse_arrays(qr, qd, n, check=False),
            "dual_inverse_checked": lambda: cayley_inverse_arrays(qr, qd, n, check=True),
            "scipy_from_mrp": lambda: Rotation.from_mrp(mrp),
            "dual_forward": lambda: cayley_arrays(vr, vd, n),
        },
        rounds,
    )
    ms = {k: 1e3 * v for k, v in best.items()}
    return [
        {"direction": "inverse (pose → coordinates)", "dual_ms": ms["dual_inverse"],
         "dual_checked_ms": ms["dual_inverse_checked"], "scipy_ms": ms["scipy_as_mrp"],
         "ratio": ms["dual_inverse"] / ms["scipy_as_mrp"]},
        {"direction": "forward (coordinates → pose)", "dual_ms": ms["dual_forward"],
         "dual_checked_ms": float("nan"), "scipy_ms": ms["scipy_from_mrp"],
         "ratio": ms["dual_forward"] / ms["scipy_from_mrp"]},
    ]


def agreement_rows(targets=None, samples: int = 200, seed: int = 0, progress=None) -> list:
    """Kernel vs numpy reference, scale-relative max differences, per model.

    ``targets``: (name, mimic) pairs, default every model of ``dualkin validate --all``.
    Configurations: half inside the joint limits, half outside (as ``validate``), and
    standard-normal velocities.
    """
    from ...robots import load, random_configurations, random_velocities
    from ..model import DualModel
    from . import compare_with_reference

    if targets is None:
        from ..validate import validation_targets

        targets = validation_targets()
    rows = []
    for name, mimic in targets:
        label = f"{name}+mimic" if mimic else name
        try:
            robot = load(name, mimic=mimic, geometry=False)
        except (RuntimeError, ValueError) as exc:
            rows.append({"model": label, "status": "skipped", "reason": str(exc)[:80]})
            if progress is not None:
                progress(rows[-1])
            continue
        model = robot.model
        dm = DualModel(model, label)
        rng = np.random.default_rng(seed)
        half = samples // 2
        Q = np.concatenate([
            random_configurations(model, samples - half, rng=rng),
            random_configurations(model, half, rng=rng, outside_limits=True),
        ])
        V = random_velocities(model, samples, rng=rng)
        d = compare_with_reference(dm, Q, V, frames=True)
        row = {"model": label, "status": "ok", "nq": dm.nq, "nodes": dm.n_nodes,
               "kinds": sorted({int(k) for k in dm.nodes_kind[1:]})}
        row.update(d)
        row["max"] = max(d.values())
        rows.append(row)
        if progress is not None:
            progress(row)
    return rows


#: Pinocchio calls per peer round of :func:`tangent_rows`
PIN_MOTIONS = 10_000


def pinocchio_tangent_peers(n_poses: int, seed: int = 0):
    """``pin.Jexp6`` / ``pin.Jlog6`` loops over 10⁴ of the tangent benchmark's dual Euler
    vectors (timed per call): the peers of the ``dexp``/``dexp_body`` and
    ``dexp_inv_body`` rows. Returns ``(peers, a, motions)`` (see
    :func:`dualkin.kinematics.fast.tangent_rows`)."""
    import pinocchio as pin

    from ...kinematics import fast as tfast

    _, a, _ = tfast.tangent_samples(n_poses, 3, seed)
    k = min(PIN_MOTIONS, n_poses)
    motions = [pin.Motion(a.dual[i], a.real[i]) for i in range(k)]
    placements = [pin.exp6(m) for m in motions]

    def jexp6():
        for m in motions:
            pin.Jexp6(m)

    def jlog6():
        for M in placements:
            pin.Jlog6(M)

    peers = [
        {"name": "pin.Jexp6", "fn": jexp6, "calls": k, "operators": ("dexp", "dexp_body")},
        {"name": "pin.Jlog6", "fn": jlog6, "calls": k, "operators": ("dexp_inv_body",)},
    ]
    return peers, a[:k], motions


def tangent_rows(n_poses: int = 1_000_000, rounds: int = 3, n: int = 3, progress=None) -> list:
    """Fast tangent operators (:mod:`dualkin.kinematics.fast`) of ``n_poses`` poses vs the
    numpy reference and Pinocchio's Jexp6/Jlog6, interleaved in one run (per pose / call)."""
    from ...kinematics import fast as tfast

    peers, _, _ = pinocchio_tangent_peers(n_poses)
    return tfast.tangent_rows(n_poses, rounds, n=n, peers=peers, progress=progress)
