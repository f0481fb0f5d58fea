"""Fast tangent operators (dualkin.kinematics.fast) vs the numpy reference and Pinocchio.

    PYTHONPATH=src python benchmarks/tangent_fast.py [--poses 1000000] [--rounds 3] [--n 3]
        [--threads 2] [--operators dcay dexp ...] [--json out.json]

Per-pose time of every fast operator and of its numpy reference on the same inputs
(:func:`dualkin.kinematics.tangent_bench.tangent_samples`: principal-chart Cayley-n coordinates and
dual Euler vectors with rotation angles uniform in [0, π), normal translations and twists),
measured interleaved in one run (each round runs every contender once, the best round is
kept: the machine is shared and noisy, docs/performance.md), the first call of each
(compilation or cache load) made before the rounds. Fast results are fresh arrays, input
checks included.

Pinocchio, per call on 10⁴ motions in a Python loop, timed in the same rounds:
``pin.Jexp6(Motion(α⁰, α))`` — the 6×6 block of dexp_αᵀ (docs/maths.md §2), so it sits on
the ``dexp`` and ``dexp_body`` rows — and ``pin.Jlog6(exp6(Motion))``, the block of
dexp_α^{−T} (``dexp_inv_body``). Columns ``peer/fast`` compare a call with one pose of the batch.

``max diff`` is the scale-relative max difference between fast and reference over the
whole batch (per pose max|Δ| / max(1, max|ref|), real and dual parts); the last line
checks the fast ``dexp_body`` blocks against ``pin.Jexp6`` on the 10⁴ motions (at
θ ≥ 0.07: below, Pinocchio 4.1's Jexp6 itself loses up to 1e-4, tests/test_tangent.py).
"""

from __future__ import annotations

import argparse
import json
import os

import numpy as np
import pinocchio as pin

from dualkin import _threads
from dualkin.kinematics import fast, tangent_bench

#: Pinocchio calls per peer round
PIN_MOTIONS = 10_000


def pinocchio_peers(n_poses: int, seed: int = 0):
    """``pin.Jexp6`` / ``pin.Jlog6`` loops over 10⁴ of the benchmark's dual Euler vectors (timed
    per call): the peers of the ``dexp``/``dexp_body`` and ``dexp_inv_body`` rows. Returns
    ``(peers, a, motions)`` (see :func:`dualkin.kinematics.fast.tangent_rows`)."""
    _, a, _ = tangent_bench.tangent_samples(n_poses, 3, seed)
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


def jexp6_agreement(a, motions) -> tuple[float, float]:
    """max |block(dexp_body_fast(a)) − Jexp6|, scale-relative per motion: (θ ≥ 0.07, θ < 0.07).

    Below θ = 0.07 Pinocchio 4.1's Jexp6 cancels (up to ~1e-4 for 1e-4 < θ < 0.07;
    tests/test_tangent.py::test_pinocchio_jexp6_jlog6_lose_accuracy_at_small_angles).
    """
    T = fast.dexp_body_fast(a).block_matrix()
    J = np.stack([pin.Jexp6(m) for m in motions])
    err = np.abs(T - J).max((1, 2)) / np.maximum(1.0, np.abs(J).max((1, 2)))
    big = np.linalg.norm(a.real, axis=-1) >= 0.07
    return float(err[big].max(initial=0.0)), float(err[~big].max(initial=0.0))


def table(rows) -> str:
    out = ["| operator | n | fast ns/pose | numpy ns/pose | speed-up | max diff | peer |"
           " peer ns/call | peer/fast |",
           "| --- | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: |"]
    for r in rows:
        peer = (f"{r['peer']} | {r['peer_ns']:.0f} | {r['peer_ratio']:.1f}" if "peer" in r
                else "— | — | —")
        out.append(f"| {r['operator']} | {r['n'] if r['n'] is not None else '—'} |"
                   f" {r['fast_ns']:.1f} | {r['reference_ns']:.0f} | {r['speedup']:.0f}× |"
                   f" {r['max_difference']:.1e} | {peer} |")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=1_000_000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--n", type=int, default=3, help="Cayley order")
    ap.add_argument("--threads", type=int, default=None, help="kernel threads (default: all)")
    ap.add_argument("--operators", nargs="+", default=list(tangent_bench.OPERATORS),
                    choices=tangent_bench.OPERATORS)
    ap.add_argument("--json", help="also write the rows here")
    args = ap.parse_args()
    peers, a, motions = pinocchio_peers(args.poses)
    rows = tangent_bench.tangent_rows(args.poses, args.rounds, n=args.n, operators=args.operators,
                             threads=args.threads, peers=peers,
                             progress=lambda s: print("…", s, flush=True))
    threads = args.threads or _threads.threads()
    print()
    print(f"{args.poses} poses, Cayley order {args.n}, threads {threads}, best of"
          f" {args.rounds} interleaved rounds, load average {os.getloadavg()[0]:.2f};"
          f" Pinocchio {pin.__version__}, {len(motions)} motions per peer round")
    print()
    print(table(rows))
    print()
    big, small = jexp6_agreement(a, motions)
    print(f"dexp_body_fast block vs pin.Jexp6 on {len(motions)} motions, max scale-relative"
          f" difference: {big:.1e} at θ ≥ 0.07, {small:.1e} below (Pinocchio 4.1's own"
          " cancellation there, tests/test_tangent.py)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
