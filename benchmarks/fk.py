"""Batched dual forward kinematics against ``pin.forwardKinematics`` looped from Python.

    PYTHONPATH=src python benchmarks/fk.py [--robots panda ur5 talos_full] [--sizes 1 100 10000 100000]

For each robot and batch size N, both sides are measured in the same run, interleaved
(dual, Pinocchio, dual, …), best of ``--repeat`` (15) short runs each, so that both sides
get the quiet moments of a shared machine:

* ``pin FK``: ``for q in Q: pin.forwardKinematics(model, data, q)`` (all joints, data.oMi);
* ``dual FK``: ``DualModel.forward_kinematics(Q)``: the unit dual quaternions of every
  joint for the whole batch (input checks included);
* ``pin FK+v`` / ``dual FK+v``: the same with velocities (data.v / the LOCAL dual twists).

Times are per configuration (µs); ``ratio`` = pin / dual (> 1: the dual batch is faster).
By default the clock is the CPU time of this process (``--clock cpu``): on a shared machine
the elapsed time also counts the waits for a core; ``--clock wall`` measures elapsed time.
The machine is shared and noisy (PERF.md): only ratios measured side by side mean anything.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import pinocchio as pin

from dualkin.bridge.model import DualModel
from dualkin.robots import load, random_configurations, random_velocities

CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}


def best_time(fn, repeat: int, number: int, clock=time.process_time) -> float:
    """Best time of ``fn`` over ``repeat`` runs of ``number`` calls, per call."""
    best = float("inf")
    for _ in range(repeat):
        t0 = clock()
        for _ in range(number):
            fn()
        best = min(best, (clock() - t0) / number)
    return best


def callables(dm, model, data, Q, V, backend: str):
    """The four timed functions for one batch (N = 1: the single configuration itself)."""
    if Q.shape[0] == 1:
        q1, v1 = Q[0], V[0]
        return {
            "dual": lambda: dm.forward_kinematics(q1, backend=backend),
            "pin": lambda: pin.forwardKinematics(model, data, q1),
            "dual_v": lambda: dm.forward_kinematics(q1, v1, backend=backend),
            "pin_v": lambda: pin.forwardKinematics(model, data, q1, v1),
        }

    def pin_fk():
        for q in Q:
            pin.forwardKinematics(model, data, q)

    def pin_v():
        for q, v in zip(Q, V):
            pin.forwardKinematics(model, data, q, v)

    return {
        "dual": lambda: dm.forward_kinematics(Q, backend=backend),
        "pin": pin_fk,
        "dual_v": lambda: dm.forward_kinematics(Q, V, backend=backend),
        "pin_v": pin_v,
    }


def bench_robot(name: str, sizes, repeat: int, seed: int, backend: str = "numpy", clock="cpu"):
    model = load(name, geometry=False).model
    data = model.createData()
    dm = DualModel(model, name)
    rows = []
    for n in sizes:
        Q = random_configurations(model, n, rng=seed)
        V = random_velocities(model, n, rng=seed + 1)
        fns = callables(dm, model, data, Q, V, backend)
        number = 2000 if n == 1 else max(1, 20_000 // n)
        for fn in fns.values():  # warm up (allocations, caches, compiled kernels)
            fn()
        t = dict.fromkeys(fns, np.inf)
        for _ in range(repeat):  # interleaved: both sides see the same machine state
            for key, fn in fns.items():
                t[key] = min(t[key], best_time(fn, 1, number, CLOCKS[clock]))
        per = {k: v / n * 1e6 for k, v in t.items()}
        rows.append((name, model.njoints - 1, n, per))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=["panda", "ur5", "talos_full"])
    ap.add_argument("--sizes", nargs="+", type=int, default=[1, 100, 10_000, 100_000])
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--clock",
        default="cpu",
        choices=sorted(CLOCKS),
        help="cpu: CPU time of this process (default; on a shared machine wall time also"
        " counts the waits for a core), wall: elapsed time",
    )
    ap.add_argument(
        "--backend",
        default="numpy",
        choices=["numpy", "numba", "auto"],
        help="DualModel.forward_kinematics backend (default: numpy, the reference)",
    )
    args = ap.parse_args(argv)
    print(
        f"numpy {np.__version__}, pinocchio {pin.__version__}, python {platform.python_version()},"
        f" {os.cpu_count()} CPUs, backend {args.backend}; per-configuration {args.clock} times"
        f" in µs, best of {args.repeat}"
    )
    head = (
        f"{'robot':<11} {'joints':>6} {'N':>7} | {'pin FK':>8} {'dual FK':>8} {'ratio':>6} |"
        f" {'pin FK+v':>8} {'dual FK+v':>9} {'ratio':>6}"
    )
    print(head)
    print("-" * len(head))
    for name in args.robots:
        for robot, nj, n, p in bench_robot(
            name, args.sizes, args.repeat, args.seed, args.backend, args.clock
        ):
            print(
                f"{robot:<11} {nj:>6} {n:>7} | {p['pin']:8.3f} {p['dual']:8.3f}"
                f" {p['pin'] / p['dual']:6.2f} | {p['pin_v']:8.3f} {p['dual_v']:9.3f}"
                f" {p['pin_v'] / p['dual_v']:6.2f}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
