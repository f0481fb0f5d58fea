"""``dualkin bench``: the engine against Pinocchio, side by side (dualkin.bridge.bench)."""

from __future__ import annotations

import argparse

NAME = "bench"
ORDER = 30
HELP = "time batched dual FK, Jacobians and Cayley coordinates against looped Pinocchio"
DESCRIPTION = """\
Measures, in this process, the batched dual engine against Pinocchio called in a Python
loop. Every ratio is Pinocchio / dual (> 1: dual is faster), timed ALTERNATELY (pin, dual,
pin, dual, ...) and computed per round; a cell shows the median of the per-round ratios
over --rounds, their range in brackets and the ratio of the best times. Times are medians
per configuration. The dual side is timed from q as a user calls it (input checks and
result object included). Kernel compilation is done before (warm-up) and not timed.

Tables:
  FK       every joint, N = --sizes, the robots: dm.forward_kinematics(Q[, V]) into a
           reused DualData (data = dm.create_data(N)) and into a fresh result, vs
           pin.forwardKinematics(model, data, q[, v]) looped over the N configurations
  latency  first robot, reused DualData: one configuration vs one pin call, 8 vs 8
  Jacobian --jacobian-robots at the largest N: joint_jacobians() vs computeJointJacobians;
           frame_jacobian(end effector, LOCAL | WORLD | LOCAL_WORLD_ALIGNED) vs
           computeJointJacobians + updateFramePlacements + getFrameJacobian
  Cayley   first robot, largest N: res.placements.cayley(3, "auto") of every joint as a
           multiple of the FK call that made res
Optional: --compile (first FK call on an empty numba cache, in a subprocess), --tangent
(dualkin.kinematics.fast.tangent_rows), --agreement (numba vs numpy backend on every model
of 'dualkin validate --all'). Timings are noisy on a shared machine: compare ratios.

examples:
  dualkin bench                                  # panda talos_full tiago_dual, N = 10^4
  dualkin bench panda ur5 --sizes 1000 10000 --rounds 9
  dualkin bench --compile --agreement --json bench.json
"""

TABLES = ("fk", "latency", "jacobians", "cayley")


def add_arguments(p: argparse.ArgumentParser) -> None:
    from . import integer, output_file

    p.add_argument("robots", nargs="*", metavar="ROBOT",
                   help="robots of the FK table (default: panda talos_full tiago_dual); the"
                        " first also for latency and Cayley")
    p.add_argument("--sizes", nargs="+", type=integer(1), metavar="N", default=[10_000],
                   help="batch sizes of the FK table (default 10000); the largest is the N"
                        " of the Jacobian and Cayley tables")
    p.add_argument("--rounds", type=integer(1), default=5,
                   help="alternated rounds, >= 1 (default 5)")
    p.add_argument("--threads", type=integer(1), default=None,
                   help="threads, >= 1 (default: all CPUs)")
    p.add_argument("--jacobian-robots", nargs="+", metavar="ROBOT",
                   default=["panda", "talos_full"], help="default: panda talos_full")
    p.add_argument("--skip", nargs="+", choices=TABLES, default=[], help="tables to leave out")
    p.add_argument("--compile", action="store_true",
                   help="compile time: first FK call (panda, 10^4, q and v) on an empty cache")
    p.add_argument("--tangent", action="store_true", help="tangent operators vs numpy reference")
    p.add_argument("--tangent-poses", type=integer(1), default=1_000_000, metavar="N",
                   help="poses of --tangent (10^6)")
    p.add_argument("--agreement", action="store_true",
                   help="numba vs numpy backend on every model of 'validate --all'")
    p.add_argument("--json", metavar="FILE", type=output_file("JSON"),
                   help="also write every table as JSON")


def _table(headers, rows, left: int = 1) -> None:
    """A markdown table, columns padded; the first ``left`` columns left-aligned."""
    cells = [list(map(str, headers))] + [list(map(str, r)) for r in rows]
    w = [max(3, *(len(c[i]) for c in cells)) for i in range(len(headers))]

    def line(c):
        return "| " + " | ".join(x.ljust(w[i]) if i < left else x.rjust(w[i])
                                 for i, x in enumerate(c)) + " |"

    print(line(cells[0]))
    print("| " + " | ".join("-" * w[i] if i < left else "-" * (w[i] - 1) + ":"
                            for i in range(len(w))) + " |")
    for c in cells[1:]:
        print(line(c))
    print(flush=True)


def _x(x: float) -> str:
    return f"{x:.2f}" if x < 1 else f"{x:.1f}"


def _ratio(r: dict, key: str = "ratio", prefix: str = "") -> str:
    k = prefix + key
    return (f"{_x(r[k])} ({_x(r[k + '_min'])}–{_x(r[k + '_max'])};"
            f" best {_x(r[k + '_best'])})")


def _ns(x: float) -> str:
    return f"{x:.0f}" if x >= 100 else f"{x:.1f}"


def run(args) -> int:
    import json
    import platform
    import time

    from .. import _compiled
    from ..cli import UsageError
    from . import check_robot_name, load_robot

    if not _compiled.numba_available():
        raise UsageError("dualkin bench needs numba: pip install numba")
    from .. import _threads
    from ..bridge import bench
    from ..bridge.warmup import warm_up

    robots = args.robots or list(bench.BENCH_ROBOTS)
    for r in robots:
        check_robot_name(r, "ROBOT")
    for r in args.jacobian_robots:
        check_robot_name(r, "--jacobian-robots")
    for names, argument in ((robots, "ROBOT"), (args.jacobian_robots, "--jacobian-robots")):
        for r in names:  # loadable here (cassie needs SDFormat), before any timing starts
            load_robot(r, argument, geometry=False)
    _threads.set_threads(args.threads)
    n_big, first = max(args.sizes), robots[0]
    report = {"started": time.strftime("%Y-%m-%d %H:%M:%S"), "rounds": args.rounds,
              "machine": {"python": platform.python_version(), "threads": _threads.threads(),
                          "cpu": platform.processor() or platform.machine()}}
    report["warm_up_seconds"] = warm = warm_up()
    print(f"warm-up (compile or cache load, not timed): {sum(warm.values()):.2f} s;"
          f" threads {_threads.threads()}; {args.rounds} alternated rounds; cells: median"
          " ratio Pinocchio / dual (min–max; best-of)\n", flush=True)

    if "fk" not in args.skip:
        print("FK of every joint, per configuration (ns); data = reused DualData,"
              " fresh = new result")
        rows = bench.fk_rows(robots, args.sizes, rounds=args.rounds)
        _table(["robot", "N", "pin q", "dual data q", "ratio data q", "dual fresh q",
                "ratio fresh q", "pin q,v", "dual data q,v", "ratio data q,v",
                "dual fresh q,v", "ratio fresh q,v"],
               [[r["robot"], r["N"], _ns(r["pin_q_ns"]),
                 _ns(r["data_q_dual_ns"]), _ratio(r, prefix="data_q_"),
                 _ns(r["fresh_q_dual_ns"]), _ratio(r, prefix="fresh_q_"), _ns(r["pin_qv_ns"]),
                 _ns(r["data_qv_dual_ns"]), _ratio(r, prefix="data_qv_"),
                 _ns(r["fresh_qv_dual_ns"]), _ratio(r, prefix="fresh_qv_")] for r in rows])
        report["fk"] = rows
    if "latency" not in args.skip:
        print(f"latency, {first}, reused DualData (µs per call: N looped pin calls / one dual"
              " call)")
        rows = bench.latency_rows(first, rounds=args.rounds)
        _table(["robot", "N", "v", "pin µs", "dual µs", "ratio"],
               [[r["robot"], r["N"], "yes" if r["v"] else "no", f"{r['pin_us']:.2f}",
                 f"{r['dual_us']:.2f}", _ratio(r)] for r in rows])
        report["latency"] = rows
    if "jacobians" not in args.skip:
        print(f"Jacobians, N = {n_big}, reused DualData, per configuration (ns)")
        rows = bench.jacobian_rows(args.jacobian_robots, n_big, rounds=args.rounds)
        _table(["robot", "what", "frame", "N", "pin", "dual", "ratio"],
               [[r["robot"], r["what"], r["frame"], r["N"], _ns(r["pin_ns"]),
                 _ns(r["dual_ns"]), _ratio(r)] for r in rows], left=3)
        report["jacobians"] = rows
    if "cayley" not in args.skip:
        print(f"Cayley-3 of every joint, {first}, N = {n_big}: multiple of the FK call"
              " (reused DualData), per configuration (ns)")
        rows = bench.cayley_rows(first, n_big, rounds=args.rounds)
        _table(["robot", "N", "joints", "FK", "Cayley-3", "Cayley / FK"],
               [[r["robot"], r["N"], r["joints"], _ns(r["fk_ns"]), _ns(r["cayley_ns"]),
                 _ratio(r, "multiple")] for r in rows])
        report["cayley"] = rows
    if args.compile:
        print("compile time: first FK call, panda, 10^4 configurations, q and v, fresh"
              " subprocess, empty NUMBA_CACHE_DIR", flush=True)
        r = bench.compile_seconds(threads=args.threads)
        print(f"  compile {r['compile_s']:.1f} s; cache load (second process)"
              f" {r['cache_load_s']:.2f} s; the call after {1e3 * r['second_call_s']:.1f} ms;"
              f" imports and set-up {r['import_and_setup_s']:.1f} s\n", flush=True)
        report["compile"] = r
    if args.tangent:
        print(f"tangent operators of {args.tangent_poses} poses (n = 3), ns per pose, best of"
              f" {min(args.rounds, 3)} rounds; Pinocchio per call", flush=True)
        rows = bench.tangent_rows(args.tangent_poses, rounds=min(args.rounds, 3))
        _table(["operator", "fast", "numpy", "speed-up", "max diff", "peer", "peer ns",
                "peer / fast"],
               [[r["operator"], f"{r['fast_ns']:.1f}", _ns(r["reference_ns"]),
                 f"{r['speedup']:.0f}×", f"{r['max_difference']:.1e}", r.get("peer", "—"),
                 _ns(r["peer_ns"]) if "peer" in r else "—",
                 f"{r['peer_ratio']:.1f}" if "peer" in r else "—"] for r in rows])
        report["tangent"] = rows
    if args.agreement:
        print("numba vs numpy backend, scale-relative max difference (placements, twists)",
              flush=True)
        rows = bench.agreement_rows()
        for r in rows:
            print(f"  {r['model']:<32} placements {r['placements']:.1e}  twists"
                  f" {r['twists']:.1e}" if r["status"] == "ok"
                  else f"  {r['model']:<32} skipped: {r['reason']}")
        ok = [r for r in rows if r["status"] == "ok"]
        print(f"  worst {max((r['max'] for r in ok), default=0.0):.2e} over {len(ok)} models"
              f" ({len(rows) - len(ok)} skipped)\n")
        report["agreement"] = rows
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(report, fh, indent=2, default=float)
        print(f"wrote {args.json}")
    return 0
