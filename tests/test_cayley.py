"""Cayley-n maps: forward, tensor, inverse branches, shadows, margins, composition, bridge.

Independent truths: repeated dual-quaternion products (1 + v)ⁿ/N^{n/2} (Eq. 53), the literal
fractional power (1 + v)^{n/2}(1 − v)^{−n/2} through the quaternion log/exp, the trigonometric
form cos(nβ) + u sin(nβ) (β = arctan|v|), the matrix power ((I + ṽ)(I − ṽ)⁻¹)ⁿ, complex
arithmetic in mpmath for p_n, q_n, the closed forms typed from the paper, finite differences
of real parts (transference), quaternion products for composition, and Pinocchio.
"""

from __future__ import annotations

import warnings

import mpmath as mp
import numpy as np
import pytest
from helpers import richardson_derivative
from tolerances import CAYLEY_COORDINATE, CAYLEY_POSE, EXACT, FINITE_DIFFERENCE

import dualkin as dk
import dualkin.cayley as dc
from dualkin.algebra import DualNumber, DualTensor, DualVector
from dualkin.algebra import functions as F
from dualkin.quaternion import DualQuaternion

ORDERS = range(1, 9)


# --- helpers (no dualkin.cayley code in the truths) ----------------------------------------------
def dv(rng, shape, scale=1.0, dual_scale=1.0):
    shape = tuple(shape)
    return DualVector(scale * rng.normal(size=shape + (3,)), dual_scale * rng.normal(size=shape + (3,)))


def random_pose(rng, shape, scale=2.0):
    shape = tuple(shape)
    r = rng.normal(size=shape + (4,))
    r /= np.linalg.norm(r, axis=-1, keepdims=True)
    return DualQuaternion.from_rotation_translation(r, scale * rng.normal(size=shape + (3,)))


def pose_error(a: DualQuaternion, b: DualQuaternion) -> float:
    s = np.where(np.einsum("...i,...i->...", a.real, b.real) < 0, -1.0, 1.0)[..., None]
    dr = np.abs(a.real - s * b.real).max(-1)
    dd = np.abs(a.dual - s * b.dual).max(-1) / np.maximum(1.0, np.abs(b.dual).max(-1))
    return float(np.max(np.maximum(dr, dd), initial=0.0))


def rel_error(v: DualVector, ref: DualVector) -> float:
    num = np.maximum(np.abs(v.real - ref.real).max(-1), np.abs(v.dual - ref.dual).max(-1))
    den = np.maximum(np.abs(ref.real).max(-1), np.abs(ref.dual).max(-1))
    return float(np.max(num / np.where(den > 0, den, 1.0), initial=0.0))


def one_plus(v: DualVector) -> DualQuaternion:
    return DualQuaternion.from_parts(DualNumber.constant(np.ones(v.batch_shape)), v)


def binomial_truth(v: DualVector, n: int) -> DualQuaternion:
    """(1 + v)ⁿ / N^{n/2} by n dual-quaternion products (Eq. 53)."""
    a = one_plus(v)
    out = DualQuaternion.identity(v.batch_shape)
    for _ in range(n):
        out = out * a
    return out * (1.0 / F.sqrt(1.0 + v.squared_norm()) ** n)


def trig_truth(v: DualVector, n: int) -> DualQuaternion:
    """cos(nβ) + u sin(nβ), β = arctan|v| (dual), u = v/|v| (foundation's DualVector.unit)."""
    mag, u = v.unit()
    beta = F.arctan(mag) * n
    return DualQuaternion.from_parts(F.cos(beta), u * F.sin(beta))


def skew(v):
    return np.cross(np.eye(3), v)  # rows e_i × v → transpose is ṽ


def matrix_cayley_power(v: DualVector, n: int) -> DualTensor:
    """((I + ṽ)(I − ṽ)⁻¹)ⁿ with the foundation's dual tensor inverse and products."""
    V = ~v
    I = DualTensor.identity(v.batch_shape)
    C = (I + V) @ (I - V).inverse()
    out = I
    for _ in range(n):
        out = out @ C
    return out


# --- forward maps --------------------------------------------------------------------------------
@pytest.mark.parametrize("n", ORDERS)
def test_forward_equals_binomial_product_and_trig_form(rng, n):
    v = dv(rng, (200,), scale=0.8)
    q = dc.cayley(v, n)
    ref = binomial_truth(v, n)
    assert np.max(np.abs(q.real - ref.real)) < EXACT
    assert np.max(np.abs(q.dual - ref.dual)) < EXACT * 10
    trig = trig_truth(v, n)
    assert pose_error(q, trig) < EXACT * 10
    # the sign is + (no ±): the same quaternion, not its negative
    assert np.max(np.abs(q.real - trig.real)) < EXACT


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 7])
def test_forward_equals_literal_fractional_power(rng, n):
    """(1 + v)^{n/2}(1 − v)^{−n/2} = (cay(v))^{n/2} through the quaternion log/exp (Eq. 46)."""
    v = dv(rng, (100,), scale=0.4)
    ratio = one_plus(v) * one_plus(-v).inverse()
    ref = ratio.power(n / 2.0)
    q = dc.cayley(v, n)
    assert np.max(np.abs(q.real - ref.real)) < 1e-12
    assert np.max(np.abs(q.dual - ref.dual)) < 1e-11


@pytest.mark.parametrize("n", ORDERS)
def test_forward_large_arguments_use_exact_reduction(rng, n):
    v = dv(rng, (300,), scale=50.0, dual_scale=30.0)
    q = dc.cayley(v, n)
    assert np.all(q.is_unit(1e-13))
    assert pose_error(q, trig_truth(v, n)) < 1e-12
    assert np.max(np.abs(q.real - trig_truth(v, n).real)) < 1e-12  # same sign


def test_forward_is_bounded_for_huge_orders_and_arguments():
    """n = 100 with |v| up to 10³, and n = 1000: no overflow, matches 60-digit truth."""
    mp.mp.dps = 60
    dirs = np.array([[1.0, 2.0, -2.0], [0.3, 0.1, -0.5], [0.0, 0.0, 1.0]])
    dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
    mags = np.array([1e3, 0.7, 3.0])
    v = DualVector(dirs * mags[:, None], np.array([[0.1, 0.2, 0.3], [1.0, -1.0, 0.5], [2.0, 0, 0]]))
    for n in (100, 1000):
        q = dc.cayley(v, n)
        assert np.all(np.isfinite(q.real)) and np.all(np.isfinite(q.dual))
        assert np.all(q.is_unit(1e-12))
        for i in range(3):
            x = mp.mpf(mags[i])
            z = (1 + 1j * x) ** n / (1 + x * x) ** (mp.mpf(n) / 2)
            assert abs(q.real[i, 0] - float(mp.re(z))) < 1e-12
            vec = float(mp.im(z)) * dirs[i]
            assert np.max(np.abs(q.real[i, 1:] - vec)) < 1e-12


def test_forward_small_and_zero_arguments(rng):
    for n in (1, 3, 8):
        for eps in (0.0, 1e-300, 1e-12, 1e-7):
            v = DualVector(eps * np.array([0.3, -0.2, 0.9]), np.array([0.5, 0.1, -0.4]))
            q = dc.cayley(v, n)
            ref = trig_truth(v, n) if eps > 0 else None
            # q = 1 + n v + O(v²)
            assert abs(q.real[0] - 1.0) < max(4 * (n * eps) ** 2, 1e-16)
            assert np.max(np.abs(q.real[1:] - n * v.real)) < max(n**3 * eps**3, 1e-300) + 1e-300
            if ref is not None:
                assert pose_error(q, ref) < EXACT


@pytest.mark.parametrize("n", ORDERS)
def test_pure_translations_are_exact(rng, n):
    """Re v = 0: cay_{n/2}(ε v⁰) = 1 + ε n v⁰ and R = I + 2n ε ṽ⁰ (docs/maths.md §3.1)."""
    v0 = rng.normal(size=(20, 3)) * 3.0
    v = DualVector(np.zeros((20, 3)), v0)
    q = dc.cayley(v, n)
    assert np.all(q.real == np.array([1.0, 0, 0, 0]))
    assert np.max(np.abs(q.dual[:, 1:] - n * v0)) < EXACT
    assert np.all(q.dual[:, 0] == 0)
    R = dc.cayley_tensor(v, n)
    assert np.all(R.real == np.eye(3))
    assert np.max(np.abs(R.dual - 2 * n * (~DualVector(v0, np.zeros_like(v0))).real)) < EXACT * n


@pytest.mark.parametrize("n", ORDERS)
def test_tensor_matches_delta_and_matrix_power(rng, n):
    v = dv(rng, (100,), scale=0.9)
    R = dc.cayley_tensor(v, n)
    D = dc.cayley(v, n).tensor()
    assert np.max(np.abs(R.real - D.real)) < EXACT
    assert np.max(np.abs(R.dual - D.dual)) < EXACT * 10
    M = matrix_cayley_power(v, n)
    assert np.max(np.abs(R.real - M.real)) < 1e-12
    assert np.max(np.abs(R.dual - M.dual)) < 1e-11
    big = dv(rng, (100,), scale=20.0)
    Rb = dc.cayley_tensor(big, n)
    assert np.all(Rb.is_orthogonal(1e-12))
    Mb = matrix_cayley_power(big, n)
    assert np.max(np.abs(Rb.real - Mb.real)) < 1e-11


def test_first_order_and_half_order_maps(rng):
    v = dv(rng, (50,))
    V = ~v
    I = DualTensor.identity((50,))
    ref = (I + V) @ (I - V).inverse()  # Eq. (27)
    R = dc.cayley_tensor_first_order(v)
    assert np.max(np.abs(R.real - ref.real)) < EXACT
    assert np.max(np.abs(R.dual - ref.dual)) < EXACT * 10
    h = dc.cayley_half(v)  # Eq. (42)/(43) with sign +
    ref_h = one_plus(v) * (1.0 / F.sqrt(1.0 + v.squared_norm()))
    assert np.max(np.abs(h.real - ref_h.real)) < EXACT
    assert np.max(np.abs(h.dual - ref_h.dual)) < EXACT
    assert pose_error(h, dc.cayley(v, 1)) < EXACT
    assert np.max(np.abs(dc.cayley_tensor(v, 1).real - R.real)) < EXACT


@pytest.mark.parametrize("n", [1, 2, 3, 6])
def test_transference_dual_part_is_a_derivative(rng, n):
    """Dual part of cayley(v, n) = d/dt Re cayley(v_r + t v⁰, n) (Richardson)."""
    for _ in range(3):
        vr = rng.normal(size=3) * 0.7
        vd = rng.normal(size=3)
        q = dc.cayley(DualVector(vr, vd), n)

        def f(t, vr=vr, vd=vd):
            return dc.cayley(DualVector(vr + t * vd, np.zeros(3)), n).real

        fd = richardson_derivative(f, 0.0, 1e-3)
        assert np.max(np.abs(q.dual - fd)) < FINITE_DIFFERENCE

        def g(t, vr=vr, vd=vd):
            return dc.cayley_tensor(DualVector(vr + t * vd, np.zeros(3)), n).real

        R = dc.cayley_tensor(DualVector(vr, vd), n)
        assert np.max(np.abs(R.dual - richardson_derivative(g, 0.0, 1e-3))) < FINITE_DIFFERENCE


def test_forward_rejects_bad_input():
    v = DualVector(np.zeros(3))
    for bad in (0, -1):
        with pytest.raises(ValueError, match="integer ≥ 1"):
            dc.cayley(v, bad)
    for bad in (1.5, 2.0, "3", None, True):
        with pytest.raises(TypeError, match="integer ≥ 1"):
            dc.cayley(v, bad)
    with pytest.raises(TypeError, match="DualVector"):
        dc.cayley(np.zeros(3), 2)


# --- inverse ---------------------------------------------------------------------------------------
def mp_branch_truth(q: DualQuaternion, n: int, k: int) -> np.ndarray:
    """tan((θ + kπ)/n) **q**/sin θ at 60 digits (complex step for the dual part), canonical sign."""
    mp.mp.dps = 60
    r = [mp.mpf(float(c)) for c in q.real]
    d = [mp.mpf(float(c)) for c in q.dual]
    if q.real[0] < 0:
        r, d = [-c for c in r], [-c for c in d]

    def f(x):
        mag = mp.sqrt(sum(c * c for c in x[1:]))
        theta = mp.atan(mag / x[0]) if mp.re(x[0]) >= mp.re(mag) else mp.pi / 2 - mp.atan(x[0] / mag)
        return [mp.tan((theta + k * mp.pi) / n) / mp.sin(theta) * c for c in x[1:]]

    h = mp.mpf("1e-40")
    fr = f(r)
    fc = f([a + 1j * h * b for a, b in zip(r, d)])
    return np.array([float(c) for c in fr] + [float(mp.im(c) / h) for c in fc])


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6, 9])
def test_inverse_every_branch_matches_60_digit_truth(rng, n):
    q = random_pose(rng, (12,))
    for k in range(n):
        v = dc.cayley_inverse(q, n, k)
        for i in range(12):
            ref = mp_branch_truth(q[i], n, k)
            got = np.concatenate([v.real[i], v.dual[i]])
            assert np.max(np.abs(got - ref)) / np.max(np.abs(ref)) < CAYLEY_COORDINATE


@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_inverse_near_singular_angles_matches_truth(n):
    """Poses within 1e-9 … 1e-12 of α = π and α = 0: every finite branch stays relatively exact."""
    u = np.array([0.3, -0.2, 0.9])
    u /= np.linalg.norm(u)
    rows = []
    for deficit in (1e-9, 1e-12):  # α = π − deficit
        rows.append(np.concatenate([[np.sin(deficit / 2)], np.cos(deficit / 2) * u]))
    for alpha in (1e-6, 1e-9):
        rows.append(np.concatenate([[np.cos(alpha / 2)], np.sin(alpha / 2) * u]))
    q = DualQuaternion.from_rotation_translation(np.array(rows), np.array([0.4, -1.2, 0.7]))
    for k in range(n):
        with warnings.catch_warnings(record=True) as rec:
            warnings.simplefilter("always")
            v = dc.cayley_inverse(q, n, k)
        # exact coordinates, but an ill-conditioned chart (docs/maths.md §3.10): the shadows
        # that stay finite at α → 0 say so for the two small-angle rows, the singular shadow
        # of odd n (with this pitch) for the two near-π rows
        flagged = ([2, 3] if k != 0 and 2 * k != n else []) + ([0, 1] if 2 * k + 1 == n > 1 else [])
        if flagged:
            (w,) = [w.message for w in rec]
            assert isinstance(w, dc.IllConditionedBranchWarning) and w.index[0] in flagged
            assert f"at {len(flagged)} of 4 poses" in str(w)
        else:
            assert not rec
        kappa = np.maximum(1.0, 1.0 / dc.cayley_margin(v, n))
        for i in range(len(rows)):
            ref = mp_branch_truth(q[i], n, k)
            got = np.concatenate([v.real[i], v.dual[i]])
            err = np.max(np.abs(got - ref)) / np.max(np.abs(ref))
            assert err / kappa[i] < CAYLEY_COORDINATE
            if i < 2:  # near α = π the chart is relatively well conditioned: no κ needed
                assert err < CAYLEY_COORDINATE


def natural_invariant_truth(q: DualQuaternion, n: int, k: int) -> DualVector:
    """tan((α + 2kπ)/2n)(u + εu⁰) from the foundation's natural invariants (Theorems 3–4)."""
    angle, axis = dk.natural_invariants(q)
    t = F.tan((angle + 2 * k * np.pi) * (1.0 / (2 * n)))
    return axis * t


@pytest.mark.parametrize("n", [1, 2, 3, 5, 8])
def test_inverse_matches_natural_invariants_for_generic_poses(rng, n):
    q = random_pose(rng, (200,))
    angle = 2 * np.arccos(np.abs(q.real[:, 0]))
    keep = (angle > 0.2) & (angle < np.pi - 0.2)
    q = q[keep]
    for k in range(n):
        assert rel_error(dc.cayley_inverse(q, n, k), natural_invariant_truth(q, n, k)) < 1e-10


@pytest.mark.parametrize("n", ORDERS)
def test_inverse_accepts_dual_tensors_and_either_sign(rng, n):
    q = random_pose(rng, (30,))
    for k in {0, n - 1, n // 2}:
        a = dc.cayley_inverse(q, n, k)
        b = dc.cayley_inverse(-q, n, k)
        c = dc.cayley_inverse(q.tensor(), n, k)
        assert a.allclose(b, 0, 0)
        assert rel_error(c, a) < 1e-9


@pytest.mark.parametrize("n", ORDERS)
def test_principal_branch_of_pure_translations_is_exact(n):
    p = np.array([[1.0, 2.0, 3.0], [0, 0, 1e-9], [1e3, -2e3, 5e2], [0, 0, 0]])
    q = DualQuaternion.from_rotation_translation(np.tile([1.0, 0, 0, 0], (4, 1)), p)
    v = dc.cayley_inverse(q, n, 0)
    assert np.all(v.real == 0)
    assert np.max(np.abs(v.dual - p / (2 * n))) <= 1e-16 * np.abs(p).max()


@pytest.mark.parametrize("n", [3, 4, 5, 6])
def test_shadows_of_pure_translations_are_the_smallest_family_member(n):
    """Re α = 0: v_k = tan(kπ/n) u + ε (d/2n) sec²(kπ/n) u, u = p/‖p‖ (u⁰ = 0); identity: e_z.

    Every member tan((εd + 2kπ)/2n)(u + εu⁰), u⁰ ⊥ u, is a valid coordinate (docs/errata.md (statements that need a qualification)).
    """
    p = np.array([[1.0, 2.0, 3.0], [0.0, 0.0, 0.0]])
    q = DualQuaternion.from_rotation_translation(np.tile([1.0, 0, 0, 0], (2, 1)), p)
    d = np.linalg.norm(p[0])
    u = p[0] / d
    for k in range(1, n):
        if 2 * k == n:
            with pytest.raises(dc.SingularBranchError, match="branch 0 works"):
                dc.cayley_inverse(q, n, k)
            continue
        v = dc.cayley_inverse(q, n, k)
        t = np.tan(k * np.pi / n)
        assert np.allclose(v.real[0], t * u, atol=1e-15)
        assert np.allclose(v.dual[0], d / (2 * n) / np.cos(k * np.pi / n) ** 2 * u, atol=1e-14)
        assert np.allclose(v.real[1], t * np.array([0, 0, 1.0]), atol=1e-15)
        assert np.all(v.dual[1] == 0)
        # every member of the family maps to the same pose
        w = np.cross(u, [0.3, -0.7, 0.2])
        member = DualVector(v.real[0], v.dual[0] + t * w)
        assert pose_error(dc.cayley(member, n), q[0]) < EXACT
        other = DualVector(t * np.array([0.6, 0.0, 0.8]), t * np.array([0.0, 1.0, 0.0]))
        assert pose_error(dc.cayley(other, n), q[1]) < EXACT


@pytest.mark.parametrize("n", range(2, 13))
def test_auto_is_finite_and_short_at_every_singularity(n):
    """Poses right at (and 1e-9 from) every branch's singular angle α ∈ {0, π}."""
    axes = np.array([[1.0, 0, 0], [0.3, -0.2, 0.9], [0, 1.0, 0]])
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    rows, trans = [], []
    for u in axes:
        for c, s in [(0.0, 1.0), (np.sin(5e-10), np.cos(5e-10)), (1.0, 0.0),
                     (np.cos(5e-10), np.sin(5e-10))]:
            for p in ([0.0, 0, 0], [0.4, -1.2, 0.7], list(3 * u)):
                rows.append(np.concatenate([[c], s * u]))
                trans.append(p)
    q = DualQuaternion.from_rotation_translation(np.array(rows), np.array(trans))
    v = dc.cayley_inverse(q, n, "auto")
    assert np.all(v.is_finite())
    assert np.all(np.linalg.norm(v.real, axis=-1) <= np.tan(np.pi / (2 * n)) * (1 + 1e-15))
    assert pose_error(dc.cayley(v, n), q) < CAYLEY_POSE
    assert np.all(dc.cayley_best_branch(q, n) == 0)
    margins = dc.cayley_branch_margins(q, n)
    assert margins.shape == (len(rows), n)
    best = dc.cayley_best_branch(q, n)
    assert np.all(margins[np.arange(len(rows)), best] >= margins.max(-1) - 1e-12)


def test_requested_singular_branch_raises_naming_a_working_branch():
    half_turn = DualQuaternion.from_rotation_translation([0.0, 1.0, 0, 0], [0.1, 0.2, 0.3])
    translation = DualQuaternion.from_rotation_translation([1.0, 0, 0, 0], [0.1, 0.2, 0.3])
    with pytest.raises(dc.SingularBranchError, match="half-turn.*n ≥ 2"):
        dc.cayley_inverse(half_turn, 1)
    with pytest.raises(dc.SingularBranchError, match=r"branch 1 of the order-3.*branch 0 works"):
        dc.cayley_inverse(half_turn, 3, 1)
    with pytest.raises(dc.SingularBranchError, match=r"branch 2 of the order-5.*branch 0 works"):
        dc.cayley_inverse(half_turn, 5, 2)
    with pytest.raises(dc.SingularBranchError, match=r"branch 2 of the order-4.*branch 0 works"):
        dc.cayley_inverse(translation, 4, 2)
    with pytest.raises(dc.SingularBranchError, match="batch index"):
        dc.cayley_inverse(DualQuaternion.stack([translation, translation, half_turn]), 3, 1)
    assert issubclass(dc.SingularBranchError, ValueError)
    # the other branches are finite there
    for n, bad in ((3, 1), (5, 2)):
        for k in set(range(n)) - {bad}:
            assert np.all(dc.cayley_inverse(half_turn, n, k).is_finite())


def test_inverse_rejects_bad_input(rng):
    q = random_pose(rng, (2,))
    with pytest.raises(ValueError, match="in 0 … 2"):
        dc.cayley_inverse(q, 3, 3)
    with pytest.raises(ValueError, match="in 0 … 2"):
        dc.cayley_inverse(q, 3, -1)
    with pytest.raises(TypeError, match="integer"):
        dc.cayley_inverse(q, 3, 1.0)
    with pytest.raises(TypeError, match="integer"):
        dc.cayley_inverse(q, 3, True)
    with pytest.raises(ValueError, match="'auto'"):
        dc.cayley_inverse(q, 3, "best")
    with pytest.raises(ValueError, match="integer ≥ 1"):
        dc.cayley_inverse(q, 0)
    with pytest.raises(TypeError, match="integer ≥ 1"):
        dc.cayley_inverse(q, 2.5)
    not_unit = DualQuaternion._new(q.real * 1.1, q.dual)
    with pytest.raises(ValueError, match="unit dual quaternion"):
        dc.cayley_inverse(not_unit, 2)
    not_unit = DualQuaternion._new(q.real, q.dual + 0.3 * q.real)
    with pytest.raises(ValueError, match="unit dual quaternion"):
        dc.cayley_inverse(not_unit, 2)
    with pytest.raises(ValueError, match="orthogonal dual tensor"):
        dc.cayley_inverse(DualTensor(np.eye(3) * 1.1), 2)
    with pytest.raises(TypeError, match="DualQuaternion or an orthogonal DualTensor"):
        dc.cayley_inverse(np.eye(4), 2)
    with pytest.raises(ValueError, match="broadcast"):
        dc.cayley_inverse(q, 3, np.array([0, 1, 2]))



# --- non-unit input: the pose functions reject what cayley_inverse rejects (issue 18) ---------
def _non_unit_cases():
    """2 + εi and 2 + ε (components (w, x, y, z)): |r|² − 1 = 3, the defect check_unit reports."""
    return [DualQuaternion(np.array([2.0, 0, 0, 0]), np.array([0.0, 1.0, 0, 0])),
            DualQuaternion(np.array([2.0, 0, 0, 0]), np.array([1.0, 0, 0, 0]))]


def _pose_functions():
    q1 = DualQuaternion.identity()
    return {
        "DualQuaternion.log": lambda q: q.log(),
        "DualQuaternion.euler_vector": lambda q: q.euler_vector(),
        "DualQuaternion.natural_invariants": lambda q: q.natural_invariants(),
        "DualQuaternion.power": lambda q: q.power(0.5),
        "natural_invariants": lambda q: dk.natural_invariants(q),
        "sclerp": lambda q: dk.sclerp(q1, q, 0.5),
    }


@pytest.mark.parametrize("q", _non_unit_cases(), ids=["2+eps*i", "2+eps"])
@pytest.mark.parametrize("name", list(_pose_functions()))
def test_pose_functions_reject_non_unit_like_cayley_inverse(q, name):
    """Before issue 18 these returned zeros (2 + ε) or a wrong screw (2 + εi) without a word."""
    with pytest.raises(ValueError) as ref:
        dc.cayley_inverse(q, 3)
    with pytest.raises(ValueError) as got:
        _pose_functions()[name](q)
    assert type(got.value) is type(ref.value)
    ref_text, got_text = str(ref.value), str(got.value)
    assert got_text.startswith(name + ": ")
    # the same check and tolerance: the same sentence after the argument's name
    assert got_text.split(" must be ", 1)[1] == ref_text.split(" must be ", 1)[1]
    assert "defect is 3 > 1e-09" in got_text


@pytest.mark.parametrize("name", list(_pose_functions()))
def test_pose_functions_name_the_first_non_unit_batch_index(rng, name):
    q = random_pose(rng, (2, 3))
    real, dual = q.real.copy(), q.dual.copy()
    real[1, 2] = [2.0, 0, 0, 0]
    dual[1, 2] = [0.0, 1.0, 0, 0]
    bad = DualQuaternion(real, dual)
    with pytest.raises(ValueError, match=r"first at batch index \(1, 2\)"):
        _pose_functions()[name](bad)
    with pytest.raises(ValueError, match=r"first at batch index \(1, 2\)"):
        dc.cayley_inverse(bad, 3)
    # within the tolerance (defect 1e-10, as rounding leaves after long products) it still works
    near = DualQuaternion._new(q.real * (1 + 5e-11), q.dual)
    for f in _pose_functions().values():
        f(near)
    dc.cayley_inverse(near, 3)

def test_branch_arrays_select_per_element(rng):
    q = random_pose(rng, (4,))
    k = np.array([0, 2, 1, 3])
    v = dc.cayley_inverse(q, 4, k)
    for i in range(4):
        assert v[i].allclose(dc.cayley_inverse(q[i], 4, int(k[i])), 0, 0)
    allb = dc.cayley_branches(q, 4)
    assert allb.batch_shape == (4, 4)
    for j in range(4):
        assert allb[:, j].allclose(dc.cayley_inverse(q, 4, j), 1e-15, 1e-15)


# --- branch geometry: domains, shadows, margins ----------------------------------------------------
@pytest.mark.parametrize("n", ORDERS)
def test_branch_domains_are_shells(rng, n):
    """inverse(cayley(v), branch_of(v)) = v; shell j = ⌊2nφ/π⌋ holds branch j/2 or n − 1 − (j−1)/2."""
    phi = rng.uniform(0, np.pi / 2, size=2000)
    phi = phi[np.abs(np.mod(2 * n * phi / np.pi + 0.5, 1.0) - 0.5) > 1e-6]  # off the boundaries
    d = rng.normal(size=(phi.size, 3))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    v = DualVector(np.tan(phi)[:, None] * d, rng.normal(size=(phi.size, 3)))
    k = dc.branch_of(v, n)
    j = np.floor(2 * n * phi / np.pi).astype(int)
    expected = np.where(j % 2 == 0, j // 2, n - 1 - (j - 1) // 2)
    assert np.array_equal(k, expected)
    assert sorted(set(k.tolist())) == list(range(n))
    back = dc.cayley_inverse(dc.cayley(v, n), n, k)
    kappa = np.maximum(1.0, 1.0 / dc.cayley_margin(v, n))
    num = np.maximum(np.abs(back.real - v.real).max(-1), np.abs(back.dual - v.dual).max(-1))
    den = np.maximum(np.abs(v.real).max(-1), np.abs(v.dual).max(-1))
    assert np.max(num / den / kappa) < CAYLEY_COORDINATE


@pytest.mark.parametrize("n", [2, 3, 4, 5, 7])
def test_shadow_relation(rng, n):
    """S_m(v) is the same pose; S_1 … S_{n−1} are the other branches; S_a∘S_b = S_{a+b}."""
    q = random_pose(rng, (50,))
    v0 = dc.cayley_inverse(q, n, 0)
    branches = dc.cayley_branches(q, n)
    seen = np.zeros((50, n), dtype=bool)
    for m in range(n):
        s = dc.shadow(v0, n, m)
        assert pose_error(dc.cayley(s, n), q) < 1e-11
        # magnitude relation of §7: |v_k| = (|v0| + tan(kπ/n))/(1 − |v0| tan(kπ/n)) (signed)
        x = np.linalg.norm(v0.real, axis=-1)
        t = np.tan(m * np.pi / n)
        signed = np.einsum("...i,...i->...", s.real, v0.real) / np.where(x > 0, x, 1)
        if 2 * m != n:
            assert np.allclose(signed, (x + t) / (1 - x * t), rtol=1e-10)
        for k in range(n):
            close = np.max(np.abs(np.concatenate([s.real - branches[:, k].real,
                                                  s.dual - branches[:, k].dual], -1)), -1)
            scale = np.maximum(1, np.abs(np.concatenate([s.real, s.dual], -1)).max(-1))
            seen[:, k] |= close / scale < 1e-9
    assert np.all(seen)
    # along a fixed direction the shifts add: S_1 applied to a shadow that kept v's direction
    s1 = dc.shadow(v0, n, 1)
    same_dir = np.einsum("...i,...i->...", s1.real, v0.real) > 0
    s2 = dc.shadow(s1, n, 1)
    assert rel_error(s2[same_dir], dc.shadow(v0, n, 2)[same_dir]) < 1e-10
    assert dc.shadow(v0, n, n).allclose(v0, 0, 0)
    with pytest.raises(TypeError, match="integer"):
        dc.shadow(v0, n, 1.0)


def test_margin_definition():
    n = 4
    phis = np.array([0.0, 0.1, np.pi / 8, np.pi / 4, 0.9, np.pi / 2 - 1e-9])
    v = DualVector(np.tan(phis)[:, None] * np.array([0, 0, 1.0]))
    m = dc.cayley_margin(v, n)
    expected = 2 * n * np.minimum(np.abs(phis - np.maximum(np.rint(phis / (np.pi / n)), 1) * np.pi / n),
                                  np.pi / 2 - phis)
    assert np.allclose(m, expected, atol=1e-12)
    assert m[3] == 0.0  # φ = π/4 = π/n: a 2π rotation, dcay_4 singular
    assert abs(m[0] - 2 * np.pi) < 1e-15  # principal chart at the identity: 2π − α
    assert dc.cayley_margin(DualVector(np.array([1e150, 0, 0])), 3) < 1e-15
    # principal branch: π − α (n = 1), 2π − α (n ≥ 2), as for exp coordinates
    for alpha in (0.1, 1.0, 3.0):
        u = np.array([0.6, 0.0, 0.8])
        q = DualQuaternion.from_rotation_translation(
            np.concatenate([[np.cos(alpha / 2)], np.sin(alpha / 2) * u]), np.zeros(3))
        assert abs(dc.cayley_margin(dc.cayley_inverse(q, 1), 1) - (np.pi - alpha)) < 1e-12
        for n in (2, 3, 7):
            assert abs(dc.cayley_margin(dc.cayley_inverse(q, n), n) - (2 * np.pi - alpha)) < 1e-12
            assert abs(dc.Euler().singularity_margin(q.euler_vector()) - (2 * np.pi - alpha)) < 1e-12


# --- composition -------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 8])
def test_composition_equals_quaternion_product(rng, n, batch_shape):
    a = random_pose(rng, batch_shape)
    b = random_pose(rng, batch_shape)
    if n == 1:
        keep = np.abs((a * b).real[..., 0]) > 1e-3
        a = DualQuaternion._new(np.where(keep[..., None], a.real, [1.0, 0, 0, 0]),
                                np.where(keep[..., None], a.dual, 0.0))
    va, vb = dc.cayley_inverse(a, n), dc.cayley_inverse(b, n)
    v = dc.cayley_compose(va, vb, n)
    assert v.batch_shape == tuple(batch_shape)
    assert pose_error(dc.cayley(v, n), a * b) < 1e-12
    assert rel_error(v, dc.cayley_inverse(a * b, n)) < 1e-10
    general = dc.cayley_compose(va, vb, n, method="eq58")
    assert rel_error(general, v) < 1e-10
    if n > 1:
        for k in range(n):
            vk = dc.cayley_compose(va, vb, n, branch=k)
            assert pose_error(dc.cayley(vk, n), a * b) < 1e-10
        # composing shadows gives the same product
        v_sh = dc.cayley_compose(dc.shadow(va, n, 1), vb, n)
        assert rel_error(v_sh, v) < 1e-9


def test_gibbs_and_mrp_formulas_as_printed(rng):
    """Eq. (45) and Eq. (41) typed literally, against the quaternion product."""
    b1, b2 = dv(rng, (40,), 0.5), dv(rng, (40,), 0.5)
    lit45 = (b1 + b2 + b2.cross(b1)) / (1.0 - b1.dot(b2))
    assert rel_error(dc.rodrigues_compose(b2, b1), lit45) < EXACT
    assert pose_error(dc.cayley(lit45, 1), dc.cayley(b2, 1) * dc.cayley(b1, 1)) < EXACT
    s1, s2 = dv(rng, (40,), 0.3), dv(rng, (40,), 0.3)
    y1, y2 = s1.squared_norm(), s2.squared_norm()
    c = s2.cross(s1)
    lit41 = (s1 * (1.0 - y2) + s2 * (1.0 - y1) + c * 2.0) / ((1.0 - s2.dot(s1)) ** 2 + c.squared_norm())
    q = dc.cayley(s2, 2) * dc.cayley(s1, 2)
    # the printed σ is the sign-exact MRP **q**/(1 + q) of the product
    assert rel_error(lit41, q.vector / (1.0 + q.scalar)) < 1e-12
    assert pose_error(dc.cayley(lit41, 2), q) < EXACT


def test_mrp_composition_switches_to_the_shadow(rng):
    """Composite angle → 2π: Eq. (41)'s denominator → 0; the result stays principal."""
    u = np.array([0.0, 0.6, 0.8])
    for eps in (1e-3, 1e-8, 0.0):
        s = DualVector(np.tan((np.pi - eps) / 4) * u, np.array([0.3, 0.1, -0.2]))
        v = dc.modified_rodrigues_compose(s, s)
        assert np.all(v.is_finite())
        assert np.linalg.norm(v.real) <= 1.0
        assert pose_error(dc.cayley(v, 2), dc.cayley(s, 2) * dc.cayley(s, 2)) < 1e-12
    half = DualVector(u, np.array([0.3, 0.1, -0.2]))  # two half-turns: N = D = 0
    v = dc.modified_rodrigues_compose(half, half)
    assert pose_error(dc.cayley(v, 2), dc.cayley(half, 2) * dc.cayley(half, 2)) < 1e-12
    with pytest.raises(dc.SingularBranchError, match="half-turn"):
        q = DualVector(np.array([0, 0, 1.0]), np.zeros(3))
        dc.rodrigues_compose(q, q)  # two quarter turns: a half-turn


def test_generic_compose_for_every_parameterization(rng):
    a, b = random_pose(rng, (10,)), random_pose(rng, (10,))
    for p in dc.standard_parameterizations(4):
        if p.name in ("cayley1", "normal_rodrigues1", "orthographic"):
            continue  # order-1 charts: no coordinates for the half-turns products may hit
        va, vb = p.from_dual_quaternion(a), p.from_dual_quaternion(b)
        v = dc.compose(p, va, vb)
        assert pose_error(p.to_dual_quaternion(v), a * b) < 1e-11
        assert rel_error(p.compose(va, vb), v) < 1e-9


# --- package surface ---------------------------------------------------------------------------------
def test_public_names_and_callable_package():
    v = DualVector(np.array([0.1, 0.2, 0.3]), np.array([1.0, 0, 0]))
    assert pose_error(dk.cayley(v, 3), dc.cayley(v, 3)) == 0.0
    assert dk.cayley.Cayley is dc.Cayley
    assert dk.cayley_tensor is dc.cayley_tensor and dk.cayley_inverse is dc.cayley_inverse
    assert isinstance(dc.Cayley(2), dk.Parameterization)


# --- bridge --------------------------------------------------------------------------------------------
def test_bridge_single_and_batched(rng):
    pin = pytest.importorskip("pinocchio")
    from dualkin.bridge import cayley_from_se3, se3_from_cayley

    for n in (1, 2, 3, 6):
        M = pin.SE3.Random()
        for k in ([0] if n == 1 else [0, n - 1, "auto"]):
            v = cayley_from_se3(M, n, k)
            assert isinstance(v, DualVector) and v.batch_shape == ()
            M2 = se3_from_cayley(v, n)
            assert isinstance(M2, pin.SE3)
            assert np.max(np.abs(M2.homogeneous - M.homogeneous)) < CAYLEY_POSE * 10
        # principal coordinates from Pinocchio's log6: v0 = tan(θ/2n)/θ · α (dual, θ² = α·α)
        m = pin.log6(M)
        alpha = DualVector(np.array(m.angular), np.array(m.linear))
        s = alpha.squared_norm()
        th = F.sqrt(s)
        ref = alpha * (F.tan(th * (1.0 / (2 * n))) / th)
        assert rel_error(cayley_from_se3(M, n), ref) < 1e-10
    T = np.stack([pin.SE3.Random().homogeneous for _ in range(6)]).reshape(3, 1, 2, 4, 4)
    v = cayley_from_se3(T, 4, "auto")
    assert v.batch_shape == (3, 1, 2)
    T2 = se3_from_cayley(v, 4)
    assert T2.shape == (3, 1, 2, 4, 4)
    assert np.max(np.abs(T2 - T)) < 1e-12
    with pytest.raises(TypeError, match="batch"):
        cayley_from_se3([pin.SE3.Random()], 2)
    with pytest.raises(TypeError, match="DualVector"):
        se3_from_cayley(np.zeros(3), 2)


def test_never_nan_or_inf_in_outputs():
    """Huge coordinates give a unit dual quaternion or a clear ValueError; shadows that would
    overflow (rotation angles near the smallest doubles) raise instead of returning inf."""
    for real, dual in (([1e200, 0, 0], [1.0, 2.0, 3.0]), ([3e300, 3e300, 0], [1.0, 0, 0]),
                       ([0.1, 0, 0], [1e300, 1e300, 0]), ([1e-310, 0, 0], [1.0, 0, 0])):
        v = DualVector(np.array(real), np.array(dual))
        for n in (1, 2, 3, 4):
            try:
                q = dc.cayley(v, n)
                R = dc.cayley_tensor(v, n)
            except ValueError as exc:
                assert "too large" in str(exc)
                continue
            assert np.all(q.is_finite()) and np.all(R.is_finite())
            assert np.all(np.abs(np.linalg.norm(q.real, axis=-1) - 1.0) < 1e-15)
    with pytest.raises(ValueError, match="too large"):
        dc.cayley(DualVector(np.full(3, 0.5), np.full(3, 1.7e308)), 3)
    tiny = DualQuaternion.from_rotation_translation([1.0, 1e-310, 0, 0], [0.0, 1.0, 0.0])
    with pytest.raises(dc.SingularBranchError, match="branch 0 works"):
        dc.cayley_inverse(tiny, 3, 1)
    assert np.all(dc.cayley_inverse(tiny, 3, 0).is_finite())
