"""Issue-3 acceptance: round trips over 10⁵ random poses for n = 1 … 12 plus curated edges.

Measures (stated in docs and in benchmarks/cayley_roundtrip.py, which prints the table):

* pose error of forward∘inverse: max(|Δr|∞, |Δs|∞/max(1, |s|∞)) up to the sign of q̂;
* relative coordinate error max|Δv|/max|v| over the six components;
* κ = max(1, 1/margin), margin = ``cayley_margin(v, n)`` (pose-angle radians to the chart's
  singular set). Near a singular angle the coordinates themselves are ill-conditioned
  (a float64 v of size 1/margin pins the pose only to ε/margin), so errors on every branch
  are compared after dividing by κ; the principal/auto branch never needs it for n ≥ 2.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from tolerances import CAYLEY_COORDINATE, CAYLEY_POSE

import dualkin.cayley as dc
from dualkin.quaternion import DualQuaternion

ORDERS = range(1, 13)
N_POSES = 100_000
N_ALL_BRANCHES = 10_000


def pose_errors(a: DualQuaternion, b: DualQuaternion) -> np.ndarray:
    s = np.where(np.einsum("...i,...i->...", a.real, b.real) < 0, -1.0, 1.0)[..., None]
    dr = np.abs(a.real - s * b.real).max(-1)
    dd = np.abs(a.dual - s * b.dual).max(-1) / np.maximum(1.0, np.abs(b.dual).max(-1))
    return np.maximum(dr, dd)


def rel_errors(v, ref) -> np.ndarray:
    num = np.maximum(np.abs(v.real - ref.real).max(-1), np.abs(v.dual - ref.dual).max(-1))
    den = np.maximum(np.abs(ref.real).max(-1), np.abs(ref.dual).max(-1))
    return num / np.where(den > 0, den, 1.0)


def kappa(v, n) -> np.ndarray:
    return np.maximum(1.0, 1.0 / np.maximum(dc.cayley_margin(v, n), 1e-300))


@pytest.fixture(scope="module")
def poses():
    rng = np.random.default_rng(3)
    r = rng.normal(size=(N_POSES, 4))
    r /= np.linalg.norm(r, axis=-1, keepdims=True)  # uniform rotations: the full range 0 … π
    return DualQuaternion.from_rotation_translation(r, 2.0 * rng.normal(size=(N_POSES, 3)))


@pytest.fixture(scope="module")
def edge_poses():
    """Identity, pure translations, pure rotations and screws at α ∈ {0, 1e-15, 1e-12, 1e-9,
    1e-6, 1e-3, …, π − 1e-3, π − 1e-6, π − 1e-9, π − 1e-12, π}, built as exact half-angles."""
    rng = np.random.default_rng(11)
    angles = [0.0, 1e-15, 1e-12, 1e-9, 1e-6, 1e-3, 0.5, np.pi / 2, 2.5]
    deficits = [1e-3, 1e-6, 1e-9, 1e-12, 0.0]
    axes = [np.array(a, float) for a in ([1, 0, 0], [0, 0, 1], [1, 1, 1], [0.3, -0.2, 0.9])]
    axes += list(rng.normal(size=(2, 3)))
    rows, trans = [], []
    for u in axes:
        u = u / np.linalg.norm(u)
        halves = [(np.cos(a / 2), np.sin(a / 2)) for a in angles]
        halves += [(np.sin(d / 2), np.cos(d / 2)) for d in deficits]
        for c, s in halves:
            for p in (np.zeros(3), 1.5 * u, np.cross(u, [0.3, 0.5, 0.7]), [0.4, -1.2, 0.7],
                      [1e3, -2e3, 5e2]):
                r = np.concatenate([[c], s * u])
                rows.append(r / np.linalg.norm(r))
                trans.append(np.asarray(p, float))
    return DualQuaternion.from_rotation_translation(np.array(rows), np.array(trans))


def finite_branch_mask(q: DualQuaternion, n: int, k: int) -> np.ndarray:
    """Poses where branch k has finite coordinates (it raises exactly on the others)."""
    qc = q.canonical()
    w = qc.real[..., 0]
    s = np.linalg.norm(qc.real[..., 1:], axis=-1)
    ok = np.ones(q.batch_shape, dtype=bool)
    if n == 1:
        ok &= w != 0
    if n % 2 == 0 and k == n // 2:
        ok &= s != 0
    if n % 2 == 1 and k == (n - 1) // 2:
        ok &= w != 0
    return ok


@pytest.mark.parametrize("n", ORDERS)
def test_principal_and_auto_round_trips_on_1e5_poses(poses, edge_poses, n):
    q = DualQuaternion.concatenate([poses, edge_poses])
    ok = finite_branch_mask(q, n, 0)
    branch = "auto" if n > 1 else 0
    v = dc.cayley_inverse(q[ok], n, branch)
    q2 = dc.cayley(v, n)
    err = pose_errors(q2, q[ok])
    if n == 1:  # the Gibbs chart is itself singular at half-turns: |v| = tan(α/2)
        assert np.max(err / kappa(v, 1)) < CAYLEY_POSE
    else:
        assert np.max(err) < CAYLEY_POSE
        assert np.all(np.linalg.norm(v.real, axis=-1) <= np.tan(np.pi / (2 * n)) * (1 + 1e-15))
    qc = q[ok].canonical()  # exact shell boundaries (α = 0 or π exactly): the label is ambiguous
    interior = ~((qc.real[..., 0] == 0) | (np.linalg.norm(qc.real[..., 1:], axis=-1) == 0))
    back = dc.cayley_inverse(q2[interior], n, branch)
    assert np.max(rel_errors(back, v[interior]) / kappa(v[interior], n)) < CAYLEY_COORDINATE
    assert np.max(rel_errors(back[: N_POSES // 2], v[: N_POSES // 2])) < CAYLEY_COORDINATE


@pytest.mark.parametrize("n", ORDERS)
def test_every_branch_round_trips(poses, edge_poses, n):
    q = DualQuaternion.concatenate([poses[:N_ALL_BRANCHES], edge_poses])
    qc = q.canonical()
    boundary = (qc.real[..., 0] == 0) | (np.linalg.norm(qc.real[..., 1:], axis=-1) == 0)
    for k in range(n):
        ok = finite_branch_mask(q, n, k)
        if not np.all(ok):
            with pytest.raises(dc.SingularBranchError, match="works|n ≥ 2"):
                dc.cayley_inverse(q[~ok][:3], n, k)
        with warnings.catch_warnings(record=True) as rec:
            warnings.simplefilter("always")
            v = dc.cayley_inverse(q[ok], n, k)
        kap = kappa(v, n)
        q2 = dc.cayley(v, n)
        assert np.all(q2.is_unit(1e-12))
        assert np.max(pose_errors(q2, q[ok]) / kap) < CAYLEY_POSE
        # the forward error is what the condition number of the coordinates says it is, and
        # the branches where that is large say so: only next to the chart's singular set
        # (shadows at α → 0, the singular shadow of odd n at α → π; issue 18)
        cond, _ = dc.cayley_condition(v, n)
        assert np.max(pose_errors(q2, q[ok]) / cond) < CAYLEY_POSE
        flagged = (cond > dc.SHADOW_CONDITION_LIMIT) & (k != 0)
        assert np.all(dc.cayley_margin(v, n)[flagged] < 1e-2)
        assert [w.category for w in rec] == ([dc.IllConditionedBranchWarning] if flagged.any() else [])
        if flagged.any():
            assert f"at {np.count_nonzero(flagged)} of {len(v.real)} poses" in str(rec[0].message)
        inner = ~boundary[ok]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", dc.IllConditionedBranchWarning)
            back = dc.cayley_inverse(q2[inner], n, k)
        assert np.max(rel_errors(back, v[inner]) / kap[inner]) < CAYLEY_COORDINATE
        random = np.nonzero(ok)[0][inner] < N_ALL_BRANCHES
        assert np.max(rel_errors(back[random], v[inner][random])) < CAYLEY_COORDINATE
