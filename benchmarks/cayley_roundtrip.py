"""Round-trip accuracy of the Cayley-n coordinates, n = 1 … 12, over ≥ 10⁵ poses + edge cases.

    PYTHONPATH=src python benchmarks/cayley_roundtrip.py [--poses 100000] [--orders 12]

Prints one table row per order n. Poses: uniform random rotations (the full range 0 … π) with
normal translations (σ = 2), plus curated edge poses built directly as dual quaternions:
the identity, pure translations (up to 10³), pure rotations and screws at rotation angles
0, 1e-15, 1e-12, 1e-9, 1e-6, 1e-3, 0.5, π/2, 2.5, π − 1e-3, π − 1e-6, π − 1e-9, π − 1e-12 and
π (within 1e-9 of each branch's singular angle: α = 0 for the shadows and for branch n/2,
α = π for branch (n − 1)/2 and for n = 1), about several axes, with zero, axial, lateral and
large translations.

Columns (errors are max over all poses and, unless stated, all n branches):

* ``pose auto``: forward∘inverse with branch="auto", pose error (raw).
* ``pose/κ``: forward∘inverse on every branch, pose error divided by κ = max(1, 1/margin),
  margin = ``cayley_margin(v, n)`` (pose-angle radians to the chart's singular set). A float64
  **v** pins the pose only to ≈ ε·κ (near the pole ‖v‖ ≈ 2n/margin; near the shadows' α → 0
  degeneracy the dual part ≈ 1/margin), so this is the meaningful bound; ``pose raw`` is
  the unnormalised maximum (``pose raw (random)``: over the random poses only).
* ``coord vs truth/κ`` (and ``raw``): relative error max|Δv|/max|v| (six components) of cayley_inverse
  against a 60-digit evaluation of tan((θ + kπ)/n) **q**/sin θ from the same float pose
  (mpmath, dual part by the complex step), all branches, all edge poses and 500 random
  ones (the α = 0 shadow families are checked separately by the tests); divided by κ, the
  chart's condition number: near the shadows' α → 0 degeneracy, u⁰ = q⁰⊥/|q| amplifies the
  rounding of the input's components by 1/α.
* ``coord rt/κ``: inverse∘forward (**v**_k → pose → branch k) relative error divided by κ,
  random and edge poses except exact shell boundaries (α = 0 or π exactly, where the label
  is ambiguous); ``coord rt raw (random)`` is the unnormalised maximum over the random poses.

Pose error: max(|Δr|∞, |Δs|∞/max(1, |s|∞)) between unit dual quaternions up to sign.
"""

from __future__ import annotations

import argparse
import time

import mpmath as mp
import numpy as np

import dualkin.cayley as dc
from dualkin.algebra import DualVector
from dualkin.quaternion import DualQuaternion

EDGE_ANGLES = [0.0, 1e-15, 1e-12, 1e-9, 1e-6, 1e-3, 0.5, np.pi / 2, 2.5]
EDGE_DEFICITS = [1e-3, 1e-6, 1e-9, 1e-12, 0.0]  # α = π − deficit


def random_poses(rng, count: int) -> DualQuaternion:
    r = rng.normal(size=(count, 4))
    r /= np.linalg.norm(r, axis=-1, keepdims=True)
    p = 2.0 * rng.normal(size=(count, 3))
    return DualQuaternion.from_rotation_translation(r, p)


def edge_poses(rng) -> DualQuaternion:
    axes = [[1.0, 0, 0], [0, 0, 1.0], [1.0, 1.0, 1.0], [0.3, -0.2, 0.9]]
    axes += list(rng.normal(size=(2, 3)))
    rows = []
    for axis in axes:
        u = np.asarray(axis, float)
        u /= np.linalg.norm(u)
        lateral = np.cross(u, [0.3, 0.5, 0.7])
        translations = [np.zeros(3), 1.5 * u, lateral, [0.4, -1.2, 0.7], [1e3, -2e3, 5e2]]
        halves = [(np.cos(a / 2), np.sin(a / 2)) for a in EDGE_ANGLES]
        halves += [(np.sin(d / 2), np.cos(d / 2)) for d in EDGE_DEFICITS]  # α = π − d exactly
        for c, s in halves:
            r = np.concatenate([[c], s * u])
            r /= np.linalg.norm(r)
            for p in translations:
                rows.append((r, np.asarray(p, float)))
    for p in ([1.0, 2.0, 3.0], [0.0, 0.0, 1e-9], [1e3, -2e3, 5e2]):
        rows.append((np.array([1.0, 0, 0, 0]), np.asarray(p)))
    r = np.array([x[0] for x in rows])
    p = np.array([x[1] for x in rows])
    return DualQuaternion.from_rotation_translation(r, p)


def pose_error(a: DualQuaternion, b: DualQuaternion) -> np.ndarray:
    s = np.where(np.einsum("...i,...i->...", a.real, b.real) < 0, -1.0, 1.0)[..., None]
    dr = np.abs(a.real - s * b.real).max(-1)
    dd = np.abs(a.dual - s * b.dual).max(-1) / np.maximum(1.0, np.abs(b.dual).max(-1))
    return np.maximum(dr, dd)


def rel_error(v: DualVector, ref: DualVector) -> np.ndarray:
    num = np.maximum(np.abs(v.real - ref.real).max(-1), np.abs(v.dual - ref.dual).max(-1))
    den = np.maximum(np.abs(ref.real).max(-1), np.abs(ref.dual).max(-1))
    return num / np.where(den > 0, den, 1.0)


# --- independent 60-digit truth -----------------------------------------------------------------
def _truth_f(x, n: int, k: int):
    """tan((θ + kπ)/n) x_v/sin θ, θ = atan2(|x_v|, x_w), analytic in the components of x."""
    w = x[0]
    xv = x[1:]
    s2 = sum(c * c for c in xv)
    mag = mp.sqrt(s2)
    if mp.re(w) >= mp.re(mag):
        theta = mp.atan(mag / w)
    else:
        theta = mp.pi / 2 - mp.atan(w / mag)
    if k == 0:
        # tan(θ/n)/sin θ is even and analytic in θ: fine at mag = 0 through the complex step
        g = mp.tan(theta / n) / mp.sin(theta) if mp.re(mag) != 0 else mp.mpf(1) / n
    else:
        g = mp.tan((theta + k * mp.pi) / n) / mp.sin(theta)
    return [g * c for c in xv]


def truth(q: DualQuaternion, n: int, k: int) -> np.ndarray | None:
    """(6,) [real, dual] of branch k from one canonical float pose, or None at a family/pole."""
    r = [mp.mpf(float(c)) for c in q.real]
    d = [mp.mpf(float(c)) for c in q.dual]
    w, xv = q.real[0], q.real[1:]
    first = next((c for c in xv if c != 0), 0.0)
    if w < 0 or (w == 0 and first < 0):
        r = [-c for c in r]
        d = [-c for c in d]
    if k > 0 and all(c == 0 for c in r[1:]):
        return None  # pure translation / identity: a family (tested separately)
    h = mp.mpf("1e-40")
    try:
        fr = _truth_f(r, n, k)
        fc = _truth_f([a + 1j * h * b for a, b in zip(r, d)], n, k)
    except ZeroDivisionError:
        return None
    if not all(mp.isfinite(c) for c in fr):
        return None
    return np.array([float(c) for c in fr] + [float(mp.im(c) / h) for c in fc])


def table(pose_count: int, orders: int, seed: int = 20261214):
    mp.mp.dps = 60
    rng = np.random.default_rng(seed)
    q_rand = random_poses(rng, pose_count)
    q_edge = edge_poses(rng)
    q_all = DualQuaternion.concatenate([q_rand, q_edge])
    n_truth_random = min(500, pose_count)
    truth_set = DualQuaternion.concatenate([q_edge, q_rand[:n_truth_random]])
    qc_all = q_all.canonical()
    w_all = qc_all.real[:, 0]
    boundary = (w_all == 0) | (np.linalg.norm(qc_all.real[:, 1:], axis=-1) == 0)
    rows = []
    for n in range(1, orders + 1):
        t0 = time.perf_counter()
        v_auto = dc.cayley_inverse(q_all, n, "auto" if n > 1 else 0) if n > 1 else None
        if n == 1:
            ok1 = w_all != 0
            v_auto = dc.cayley_inverse(q_all[ok1], 1)
            pose_auto = pose_error(dc.cayley(v_auto, 1), q_all[ok1]).max()
        else:
            pose_auto = pose_error(dc.cayley(v_auto, n), q_all).max()
        pose_norm = pose_raw = pose_raw_random = rt_norm = rt_raw = 0.0
        coord_truth = coord_truth_norm = 0.0
        for k in range(n):
            margins = dc.cayley_branch_margins(q_all, n)[:, k]
            ok = margins > 0
            if n == 1:
                ok = w_all != 0
            if n % 2 == 0 and k == n // 2:
                ok &= np.linalg.norm(qc_all.real[:, 1:], axis=-1) > 0
            if n % 2 == 1 and k == (n - 1) // 2:
                ok &= w_all != 0
            qk = q_all[ok]
            v = dc.cayley_inverse(qk, n, k)
            kappa = np.maximum(1.0, 1.0 / np.maximum(dc.cayley_margin(v, n), 1e-300))
            q2 = dc.cayley(v, n)
            e = pose_error(q2, qk)
            pose_norm = max(pose_norm, float(np.max(e / kappa)))
            pose_raw = max(pose_raw, float(np.max(e)))
            pose_raw_random = max(pose_raw_random, float(np.max(e[np.nonzero(ok)[0] < pose_count])))
            interior = ~boundary[ok]
            v2 = dc.cayley_inverse(q2[interior], n, k)
            c = rel_error(v2, v[interior])
            rt_norm = max(rt_norm, float(np.max(c / kappa[interior])))
            is_random = np.nonzero(ok)[0][interior] < pose_count
            rt_raw = max(rt_raw, float(np.max(c[is_random])))
        # 60-digit truth on edge poses + a random subset
        tq = truth_set.canonical()
        for k in range(n):
            margins = dc.cayley_branch_margins(truth_set, n)[:, k]
            ok = (margins > 0) if n > 1 else (tq.real[:, 0] != 0)
            ok &= ~((n % 2 == 0) & (k == n // 2) & (np.linalg.norm(tq.real[:, 1:], axis=-1) == 0))
            ok &= ~((n % 2 == 1) & (k == (n - 1) // 2) & (tq.real[:, 0] == 0))
            idx = np.nonzero(ok)[0]
            got = dc.cayley_inverse(truth_set[idx], n, k)
            g = np.concatenate([got.real, got.dual], -1)
            kappa = np.maximum(1.0, 1.0 / np.maximum(dc.cayley_margin(got, n), 1e-300))
            for j, i in enumerate(idx):
                ref = truth(tq[i], n, k)
                if ref is None:
                    continue
                err = np.max(np.abs(g[j] - ref)) / max(np.max(np.abs(ref)), 1e-300)
                coord_truth = max(coord_truth, float(err))
                coord_truth_norm = max(coord_truth_norm, float(err / kappa[j]))
        rows.append((n, pose_auto, pose_norm, pose_raw, pose_raw_random, coord_truth_norm, coord_truth,
                     rt_norm, rt_raw,
                     time.perf_counter() - t0))
    return rows, q_rand.batch_shape[0], q_edge.batch_shape[0], n_truth_random


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=100_000)
    ap.add_argument("--orders", type=int, default=12)
    args = ap.parse_args()
    rows, n_rand, n_edge, n_truth = table(args.poses, args.orders)
    print(f"Cayley-n round trips: {n_rand} random poses + {n_edge} edge poses, all branches"
          f" (truth: edge + {n_truth} random)")
    head = ("| n | pose auto | pose/κ | pose raw | pose raw (random) | coord vs truth/κ |"
            " coord vs truth raw | coord rt/κ | coord rt raw (random) | s |")
    print(head)
    print("|" + "---|" * 10)
    for n, pa, pn, pr, prr, ctn, ct, rn, rr, sec in rows:
        print(f"| {n} | {pa:.1e} | {pn:.1e} | {pr:.1e} | {prr:.1e} | {ctn:.1e} | {ct:.1e} |"
              f" {rn:.1e} | {rr:.1e} | {sec:.1f} |")
    print()
    print("n → ∞: normal dual Rodrigues (a = 2n) at fixed v (100 random v, |v| ~ 1.7) vs exp")
    print("| n | max error of q̂_n(v) vs exp(½v) | max error of R_n(v) vs exp(ṽ) | ratio to previous n |")
    print("|---|---|---|---|")
    for n, eq, eR, ratio in limit_rows():
        print(f"| {n} | {eq:.2e} | {eR:.2e} | {ratio} |")


def limit_rows():
    from dualkin.algebra import DualTensor

    rng = np.random.default_rng(7)
    v = DualVector(rng.normal(size=(100, 3)), rng.normal(size=(100, 3)))
    ref_q = DualQuaternion.exp(v * 0.5)
    ref_R = DualTensor.exp(v)
    out, prev = [], None
    for n in (4, 8, 16, 32, 64, 128, 256, 1024):
        p = dc.NormalRodrigues(n)
        eq = float(np.max(pose_error(p.to_dual_quaternion(v), ref_q)))
        R = p.to_dual_tensor(v)
        eR = float(max(np.max(np.abs(R.real - ref_R.real)), np.max(np.abs(R.dual - ref_R.dual))))
        out.append((n, eq, eR, "—" if prev is None else f"{prev / eq:.2f}"))
        prev = eq
    return out


if __name__ == "__main__":
    main()
