"""``dualkin bench``: batched dual FK (compiled kernel) against looped Pinocchio, and more."""

from __future__ import annotations

import argparse

NAME = "bench"
ORDER = 30
HELP = "time batched dual FK (with and without velocities) against looped pin.forwardKinematics"
DESCRIPTION = """\
Per-configuration time of the batched dual FK of every joint (the numba kernel of
dualkin.bridge.fast, placements and with --v twists) against pin.forwardKinematics(q) and
pin.forwardKinematics(q, v) looped from Python, measured side by side in this run
(interleaved rounds, best of each). Both sides are timed per configuration; 'ratio' is
Pinocchio / dual (> 1: dual is faster). 'reuse' writes into preallocated result arrays,
as the chunked driver does; the other column allocates fresh ones (the OS zeroes new
pages, which at these speeds is a large part of the cost).

Optional tables: --scaling (cost against the number of joints), --flat (cost against N,
10^3 ... 10^6 through the chunked driver), --big (10^7 configurations in a subprocess:
wall time and peak memory, with a progress bar), --cayley (Cayley-3 of 10^6 dual
quaternions against SciPy's MRP), --tangent (the compiled tangent operators dcay_n, dexp and
their inverses on 10^6 poses against the numpy reference and pin.Jexp6/Jlog6), --agreement
(kernel vs numpy reference on every model of 'dualkin validate --all'). Timings are noisy on
a shared machine: compare ratios.

examples:
  dualkin bench                          # panda, ur5, talos_full, tiago_dual; N = 1 ... 10^5
  dualkin bench panda --sizes 10000 --rounds 15
  dualkin bench --scaling --flat --cayley
  dualkin bench panda --big              # 10^7 configurations, bounded memory
  dualkin bench --agreement --json bench.json
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("robots", nargs="*", metavar="ROBOT",
                   help="robot names (default: panda ur5 talos_full tiago_dual)")
    p.add_argument("--sizes", nargs="+", type=int, metavar="N",
                   default=[1, 10, 100, 1000, 10000, 100000],
                   help="batch sizes (default 1 10 100 1000 10000 100000; add 1000000 for 10^6)")
    p.add_argument("--rounds", type=int, default=7, help="interleaved rounds (best kept, 7)")
    p.add_argument("--threads", type=int, default=None, help="kernel threads (default: all CPUs)")
    p.add_argument("--scaling", action="store_true", help="cost against the number of joints")
    p.add_argument("--flat", action="store_true", help="cost against N (10^3 ... 10^6), chunked")
    p.add_argument("--big", action="store_true",
                   help="10^7 configurations (first robot) in a subprocess: time and peak memory")
    p.add_argument("--big-n", type=int, default=10_000_000, help="N of --big (10^7)")
    p.add_argument("--cayley", action="store_true", help="Cayley-3 of 10^6 poses vs SciPy MRP")
    p.add_argument("--tangent", action="store_true",
                   help="tangent operators of 10^6 poses vs numpy and pin.Jexp6/Jlog6")
    p.add_argument("--tangent-poses", type=int, default=1_000_000, metavar="N",
                   help="poses of --tangent (10^6)")
    p.add_argument("--agreement", action="store_true",
                   help="kernel vs numpy reference on every model of 'validate --all'")
    p.add_argument("--no-fk", action="store_true", help="skip the main FK table")
    p.add_argument("--json", metavar="FILE", help="also write every table as JSON")


def _fmt(x, width=9, prec=1):
    if isinstance(x, float):
        return f"{x:{width}.{prec}f}"
    return f"{x!s:>{width}}"


def _print_fk(row, header=False):
    cols = ["robot", "N", "pin_q", "dual_q", "dual_q_reuse", "ratio_q", "ratio_q_reuse",
            "pin_qv", "dual_qv", "dual_qv_reuse", "ratio_qv", "ratio_qv_reuse"]
    if header:
        print("per configuration, ns (ratio = Pinocchio / dual)")
        print(f"{'robot':<11}" + "".join(f"{c:>14}" for c in cols[1:]), flush=True)
        return
    print(f"{row['robot']:<11}" + "".join(_fmt(row[c], 14) for c in cols[1:]), flush=True)


def run(args) -> int:
    import json
    import platform

    from ..cli import UsageError

    try:
        from ..bridge.fast import bench, numba_available, set_threads, threads, warm_up
    except ImportError as exc:  # pragma: no cover
        raise UsageError(f"dualkin bench needs the bridge: {exc}") from None
    if not numba_available():
        raise UsageError("dualkin bench needs numba: pip install 'dualkin[fast]'")
    if any(n < 1 for n in args.sizes):
        raise UsageError("--sizes must be positive integers")
    if args.rounds < 1:
        raise UsageError(f"--rounds must be ≥ 1, got {args.rounds}")
    robots = args.robots or list(bench.BENCH_ROBOTS)
    from ..robots import available

    known = set(available())
    for r in robots:
        if r not in known:
            raise UsageError(f"unknown robot '{r}' (see dualkin.robots.available())")
    if args.threads is not None:
        set_threads(args.threads)
    report = {"machine": {"python": platform.python_version(), "threads": threads(),
                          "cpu": platform.processor() or platform.machine()}}
    compile_s = warm_up()
    report["warm_up_seconds"] = compile_s
    print(f"kernel warm-up (compile or cache load, excluded from timings): "
          f"{sum(compile_s.values()):.2f} s; threads: {threads()}", flush=True)
    if not args.no_fk:
        _print_fk(None, header=True)
        report["fk"] = bench.fk_rows(robots, args.sizes, rounds=args.rounds, progress=_print_fk)
    if args.scaling:
        print("\ncost against the number of joints (kernel, reused arrays, ns per configuration)")
        print(f"{'model':<12}{'joints':>7}{'q':>10}{'q/joint':>10}{'q,v':>10}{'q,v/joint':>11}")
        rows = bench.joint_scaling_rows()
        for r in rows:
            print(f"{r['model']:<12}{r['njoints']:>7}{r['ns_q']:10.1f}{r['ns_per_joint_q']:10.2f}"
                  f"{r['ns_qv']:10.1f}{r['ns_per_joint_qv']:11.2f}")
        report["scaling"] = rows
    if args.flat:
        print(f"\ncost against N ({robots[0]}, chunked driver, end-effector kept, ns/config)")
        print(f"{'N':>10}{'v':>4}{'chunk':>8}{'samples':>8}{'fk':>10}{'fk med':>10}{'total':>10}")
        rows = []
        for vel in (False, True):
            for r in bench.flatness_rows(robots[0], velocities=vel):
                print(f"{r['N']:>10}{'y' if vel else 'n':>4}{r['chunk']:>8}{r['samples']:>8}"
                      f"{r['ns_fk']:10.1f}{r['ns_fk_median']:10.1f}{r['ns_total']:10.1f}",
                      flush=True)
                rows.append(r)
        report["flat"] = rows
    if args.big:
        print(f"\n{args.big_n:.0e} configurations of {robots[0]} in a subprocess (chunked,"
              " sampled per chunk, end-effector placement kept)", flush=True)
        r = bench.peak_memory_big_run(robots[0], args.big_n, progress=True)
        print(f"  wall {r['seconds']:.1f} s, FK {r['seconds_fk']:.1f} s ({r['ns_fk']:.1f} ns/config),"
              f" peak RSS {r['maxrss_MB']:.0f} MB (kept {r['kept_MB']:.0f} MB)")
        report["big"] = r
    if args.cayley:
        print("\nCayley-3 of 10^6 dual quaternions vs SciPy MRP of 10^6 rotations (ms)")
        rows = bench.cayley_rows()
        for r in rows:
            print(f"  {r['direction']:<30} dual {r['dual_ms']:8.1f}  scipy {r['scipy_ms']:8.1f}"
                  f"  dual/scipy {r['ratio']:5.2f}")
        report["cayley"] = rows
    if args.tangent:
        if args.tangent_poses < 1:
            raise UsageError(f"--tangent-poses must be ≥ 1, got {args.tangent_poses}")
        print(f"\ntangent operators of {args.tangent_poses} poses (n = 3), ns per pose;"
              " peers per call")
        print(f"{'operator':<16}{'fast':>8}{'numpy':>9}{'speed-up':>10}{'max diff':>10}"
              f"{'peer':>12}{'peer ns':>9}{'peer/fast':>10}")
        rows = bench.tangent_rows(args.tangent_poses, rounds=min(args.rounds, 3))
        for r in rows:
            peer = (f"{r['peer']:>12}{r['peer_ns']:9.0f}{r['peer_ratio']:10.1f}" if "peer" in r
                    else f"{'—':>12}{'—':>9}{'—':>10}")
            print(f"{r['operator']:<16}{r['fast_ns']:8.1f}{r['reference_ns']:9.0f}"
                  f"{r['speedup']:9.0f}×{r['max_difference']:10.1e}" + peer, flush=True)
        report["tangent"] = rows
    if args.agreement:
        print("\nkernel vs numpy reference (scale-relative max difference)")

        def show(r):
            if r["status"] != "ok":
                print(f"  {r['model']:<28} {r['status']}: {r['reason']}", flush=True)
            else:
                print(f"  {r['model']:<28} placements {r['placements']:.1e} frames"
                      f" {r['frames']:.1e} twists {r['twists']:.1e} frame twists"
                      f" {r['frame_twists']:.1e}", flush=True)

        rows = bench.agreement_rows(progress=show)
        worst = max((r["max"] for r in rows if r["status"] == "ok"), default=0.0)
        print(f"  worst: {worst:.2e} over {sum(r['status'] == 'ok' for r in rows)} models")
        report["agreement"] = rows
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(report, fh, indent=2, default=float)
        print(f"wrote {args.json}")
    return 0
