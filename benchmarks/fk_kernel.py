"""Issue 7 figures: the compiled dual FK kernel against looped Pinocchio, scaling, memory.

    PYTHONPATH=src python benchmarks/fk_kernel.py                 # everything but 10^7
    PYTHONPATH=src python benchmarks/fk_kernel.py --big           # + 10^7 configurations
    PYTHONPATH=src python benchmarks/fk_kernel.py --quick         # N <= 10^4, 2 robots

Prints, in one run on this machine (all comparisons interleaved, best round kept, see
``dualkin.bridge.fast.bench``):

1. per-configuration time of dual FK of every joint (with and without velocities) vs
   looped ``pin.forwardKinematics(q)`` / ``(q, v)``, N = 1 … 10⁶, panda, ur5, talos_full,
   tiago_dual; fresh result arrays and reused ones;
2. cost against the number of joints (revolute chains of 1 … 200 joints and the robots);
3. cost against N (10³ … 10⁶, and 10⁷ with ``--big``) through the chunked driver;
4. the 10⁷ run in a subprocess: wall time, FK time, peak resident memory;
5. Cayley-3 of 10⁶ dual quaternions vs SciPy ``from_mrp``/``as_mrp`` of 10⁶ rotations;
6. kernel vs numpy reference on every model of ``dualkin validate --all``;
7. the compiled tangent operators of 10⁶ poses vs the numpy reference and pin.Jexp6/Jlog6.

``--json FILE`` writes every table. Benchmark numpy with OPENBLAS_CORETYPE unset (env
README); the kernels do not use BLAS.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time

from dualkin.bridge.fast import bench, threads, warm_up


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--big", action="store_true", help="also run 10^7 configurations (panda)")
    p.add_argument("--quick", action="store_true", help="N up to 10^4, panda and ur5 only")
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--json", metavar="FILE")
    p.add_argument("--skip", nargs="*", default=[],
                   choices=["fk", "scaling", "flat", "cayley", "tangent", "agreement"])
    args = p.parse_args(argv)
    report = {"python": platform.python_version(), "threads": threads(),
              "started": time.strftime("%Y-%m-%d %H:%M:%S")}
    report["warm_up_seconds"] = warm_up()
    print(f"warm-up (compile or cache load, not timed below): {report['warm_up_seconds']}")
    robots = ("panda", "ur5") if args.quick else bench.BENCH_ROBOTS
    sizes = (1, 100, 10_000) if args.quick else (1, 10, 100, 1000, 10_000, 100_000, 1_000_000)

    if "fk" not in args.skip:
        print("\n1. per configuration (ns); ratio = Pinocchio / dual")
        hdr = ("robot", "N", "pin q", "dual q", "reuse", "ratio", "r.reuse", "pin q,v",
               "dual q,v", "reuse", "ratio", "r.reuse")
        print(f"{hdr[0]:<11}" + "".join(f"{h:>10}" for h in hdr[1:]))

        def show(r):
            cells = [r["N"], r["pin_q"], r["dual_q"], r["dual_q_reuse"], r["ratio_q"],
                     r["ratio_q_reuse"], r["pin_qv"], r["dual_qv"], r["dual_qv_reuse"],
                     r["ratio_qv"], r["ratio_qv_reuse"]]
            print(f"{r['robot']:<11}" + "".join(
                f"{c:>10}" if isinstance(c, int) else f"{c:>10.1f}" for c in cells), flush=True)

        # N = 10⁶ for the two small robots only: one FK of tiago_dual with velocities of
        # 10⁶ configurations is 11 GB of results (6.5 KB of placements and 4.9 KB of
        # twists per configuration), talos_full 5.4 GB, and the table holds two such
        # results per contender; their 10⁶ figures come from the chunked driver (table 3)
        rows = []
        for r in robots:
            sz = sizes if r in ("panda", "ur5") else tuple(n for n in sizes if n <= 100_000)
            rows += bench.fk_rows((r,), sz, rounds=args.rounds, progress=show)
        report["fk"] = rows

    if "scaling" not in args.skip:
        print("\n2. cost against the number of joints (kernel, reused arrays, N = 20000)")
        print(f"{'model':<12}{'joints':>7}{'ns q':>9}{'ns/joint':>10}{'ns q,v':>9}{'ns/joint':>10}")
        rows = bench.joint_scaling_rows(robots=robots, rounds=args.rounds)
        for r in rows:
            print(f"{r['model']:<12}{r['njoints']:>7}{r['ns_q']:9.1f}{r['ns_per_joint_q']:10.2f}"
                  f"{r['ns_qv']:9.1f}{r['ns_per_joint_qv']:10.2f}", flush=True)
        report["scaling"] = rows

    if "flat" not in args.skip:
        print("\n3. cost against N (chunked driver, end-effector kept)")
        print(f"{'robot':<11}{'N':>10}{'v':>3}{'chunk':>8}{'samples':>8}{'ns fk':>9}{'median':>9}"
              f"{'ns total':>10}")
        sizes_flat = (1000, 10_000, 100_000, 1_000_000)
        rows = []
        for robot in robots:
            for vel in (False, True):
                for r in bench.flatness_rows(robot, sizes_flat, velocities=vel):
                    rows.append(r)
                    print(f"{robot:<11}{r['N']:>10}{'y' if vel else 'n':>3}{r['chunk']:>8}"
                          f"{r['samples']:>8}{r['ns_fk']:9.1f}{r['ns_fk_median']:9.1f}"
                          f"{r['ns_total']:10.1f}", flush=True)
        report["flat"] = rows

    if args.big:
        print("\n4. 10^7 configurations of panda in a subprocess (sampled per chunk)")
        big = []
        for vel in (False, True):
            r = bench.peak_memory_big_run("panda", 10_000_000, velocities=vel, progress=True)
            big.append(r)
            print(f"  v={'y' if vel else 'n'}: wall {r['seconds']:.1f} s, FK {r['seconds_fk']:.2f} s"
                  f" = {r['ns_fk']:.1f} ns/config (total {r['ns_total']:.1f}), peak RSS"
                  f" {r['maxrss_MB']:.0f} MB, kept {r['kept_MB']:.0f} MB", flush=True)
        report["big"] = big

    if "cayley" not in args.skip:
        print("\n5. Cayley-3, 10^6 poses (ms)")
        rows = bench.cayley_rows(rounds=args.rounds)
        for r in rows:
            print(f"  {r['direction']:<30} dual {r['dual_ms']:7.1f}  SciPy MRP {r['scipy_ms']:7.1f}"
                  f"  ratio {r['ratio']:.2f}", flush=True)
        report["cayley"] = rows

    if "tangent" not in args.skip:
        print("\n7. tangent operators of 10^6 poses (n = 3), ns per pose; Pinocchio per call")
        rows = bench.tangent_rows(10_000 if args.quick else 1_000_000, rounds=3)
        for r in rows:
            peer = (f"  {r['peer']} {r['peer_ns']:.0f} ns (peer/fast {r['peer_ratio']:.1f})"
                    if "peer" in r else "")
            print(f"  {r['operator']:<16} fast {r['fast_ns']:6.1f}  numpy {r['reference_ns']:6.0f}"
                  f"  ({r['speedup']:.0f}×, max diff {r['max_difference']:.1e}){peer}", flush=True)
        report["tangent"] = rows

    if "agreement" not in args.skip and not args.quick:
        print("\n6. kernel vs numpy reference (scale-relative max difference)")
        rows = bench.agreement_rows()
        ok = [r for r in rows if r["status"] == "ok"]
        for r in rows:
            if r["status"] == "ok":
                print(f"  {r['model']:<28}{r['max']:9.1e}")
            else:
                print(f"  {r['model']:<28} skipped ({r['reason'][:60]})")
        print(f"  worst {max(r['max'] for r in ok):.2e} over {len(ok)} models")
        report["agreement"] = rows

    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(report, fh, indent=2, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
