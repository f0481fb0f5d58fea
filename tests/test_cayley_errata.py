"""docs/errata.md, Cayley part: each test tells the printed form from the corrected one
against an independent truth (exact integer arithmetic, complex numbers, repeated
dual-quaternion products, Δ(q̂), the Gibbs vector q/q, natural invariants, exp).
"""

from __future__ import annotations

from math import comb

import numpy as np
import pytest
from tolerances import CAYLEY_CLOSED_FORM, EXACT

import dualkin.cayley as dc
from dualkin.algebra import DualNumber, DualTensor, DualVector
from dualkin.algebra import functions as F
from dualkin.quaternion import DualQuaternion, natural_invariants


def pose_error(a: DualQuaternion, b: DualQuaternion) -> float:
    s = np.where(np.einsum("...i,...i->...", a.real, b.real) < 0, -1.0, 1.0)[..., None]
    dr = np.abs(a.real - s * b.real).max(-1)
    dd = np.abs(a.dual - s * b.dual).max(-1) / np.maximum(1.0, np.abs(b.dual).max(-1))
    return float(np.max(np.maximum(dr, dd)))


def random_pose(rng, shape, scale=1.0):
    shape = tuple(shape)
    r = rng.normal(size=shape + (4,))
    r /= np.linalg.norm(r, axis=-1, keepdims=True)
    return DualQuaternion.from_rotation_translation(r, scale * rng.normal(size=shape + (3,)))


def power_by_products(base: DualQuaternion, n: int) -> DualQuaternion:
    out = DualQuaternion.identity(base.batch_shape)
    for _ in range(n):
        out = out * base
    return out


def one_plus(v: DualVector, a=1.0) -> DualQuaternion:
    a = a if isinstance(a, DualNumber) else DualNumber.constant(np.full(v.batch_shape, a))
    return DualQuaternion.from_parts(a, v)


def ball(rng, count, radius=0.9):
    d = rng.normal(size=(count, 3))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    return DualVector(rng.uniform(0, radius, size=(count, 1)) * d, rng.normal(size=(count, 3)))


# --- 4.1: formulas wrong as printed -------------------------------------------------------------
def test_errata_eq56_lemma2_recursion():
    """q_{n+1} = p_n + q_n, not q_n + q_n: truth is Re/Im (1 + iX)ⁿ (Eq. 51–52) in exact integers."""
    for n in range(1, 16):
        p_true, q_true = dc.polynomials.binomial_coefficients(n)
        # independent: the coefficients of (1 + iX)^n, split into even/odd powers of X
        z = [comb(n, j) * (1j) ** j for j in range(n + 1)]
        assert p_true == [int(z[2 * k].real) for k in range(n // 2 + 1)]
        assert q_true == [int(z[2 * k + 1].imag) for k in range((n - 1) // 2 + 1)]
        X2 = 0.37
        p_c, q_c = dc.polynomials.pq(DualNumber(np.array(X2)), n)
        assert abs(p_c.real - np.polyval(p_true[::-1], X2)) < 1e-9 * 2**n
        assert abs(q_c.real - np.polyval(q_true[::-1], X2)) < 1e-9 * 2**n
        # the printed recursion q_{n+1} = 2 q_n gives q_n = 2^{n-1}: wrong from n = 3 on
        p, q = 1.0, 1.0
        for _ in range(n - 1):
            p, q = p - X2 * q, q + q
        if n >= 3:
            assert abs(q - np.polyval(q_true[::-1], X2)) > 0.1


def test_errata_eq53_exponent_sign(rng):
    """±q̂ = (1 + v)^{n/2}(1 − v)^{−n/2}; the printed (1 + v)^{n/2}(1 − v)^{+n/2} = N^{n/2}."""
    v = ball(rng, 50, 2.0)
    N = 1.0 + v.squared_norm()
    for n in (1, 2, 3, 5):
        truth = power_by_products(one_plus(v), n) * (1.0 / F.sqrt(N) ** n)  # Eq. (53), middle
        product = one_plus(v) * one_plus(-v)  # (1 + v)(1 − v) = 1 − v² = N, a dual scalar
        assert np.max(np.abs(product.real[:, 1:])) < 1e-12
        assert np.allclose(product.real[:, 0], N.real) and np.allclose(product.dual[:, 0], N.dual)
        printed = (N ** (n / 2.0)).real  # the printed form: N^{n/2} > 1, no vector part
        assert np.all(printed > 1.0) and np.max(np.abs(truth.real[:, 1:])) > 0.1
        corrected = (one_plus(v) * one_plus(-v).inverse()).power(n / 2.0)
        assert pose_error(corrected, truth) < 1e-10
        assert pose_error(dc.cayley(v, n), truth) < 1e-12


def caym_truth(v: DualVector, a: DualNumber, n: int) -> DualQuaternion:
    """(a + v)ⁿ/(a² + Y)^{n/2} by products (Theorem 15–16, Eq. 59/61)."""
    return power_by_products(one_plus(v, a), n) * (1.0 / F.sqrt(a * a + v.squared_norm()) ** n)


@pytest.mark.parametrize("member", ["lambert", "breusing", "sin3", "normal_rodrigues3"])
def test_errata_eq62_eq65_missing_scale(rng, member):
    """Thm 17 / Cor 5: v/a in (62) and ṽ/a, ṽ²/a² in (65); the printed forms drop the scale."""
    p = {"lambert": dc.lambert(), "breusing": dc.Breusing(), "sin3": dc.SinFamily(3),
         "normal_rodrigues3": dc.NormalRodrigues(3)}[member]
    v = ball(rng, 60, 0.9)
    Y = v.squared_norm()
    a = p.a(Y)
    W = Y / (a * a)
    P, Q = dc.polynomials.pq(W, p.n)
    norm = 1.0 / F.sqrt(1.0 + W) ** p.n
    truth = caym_truth(v, a, p.n)
    printed = DualQuaternion.from_parts(P * norm, v * (Q * norm))
    corrected = DualQuaternion.from_parts(P * norm, v * (Q * norm / a))
    assert pose_error(corrected, truth) < 1e-12
    assert pose_error(p.to_dual_quaternion(v), truth) < 1e-12
    assert not np.all(printed.is_unit(1e-6))  # the printed (62) is not even a pose
    V = ~v
    I = DualTensor.identity((60,))
    k = 1.0 / (1.0 + W) ** p.n
    R_printed = I + V * (2.0 * P * Q * k) + (V @ V) * (2.0 * Q * Q * k)
    R_corrected = I + V * (2.0 * P * Q * k / a) + (V @ V) * (2.0 * Q * Q * k / (a * a))
    D = truth.tensor()
    assert np.max(np.abs(R_corrected.real - D.real)) < 1e-12
    assert np.max(np.abs(R_corrected.dual - D.dual)) < 1e-10
    assert np.max(np.abs(R_printed.real - D.real)) > 1e-3
    assert not np.all(R_printed.is_orthogonal(1e-6))


def test_errata_item1_normal_rodrigues_and_its_limit(rng):
    """§7 item 1: q̂ = [p_n(w) + q_n(w) v/2n]/(1 + w²)^{n/2} = exp(½α) for v = 2n tan(α/2n)u,
    and lim R = exp(α̃) holds for the corrected R only (the printed R grows like n²)."""
    pose = random_pose(rng, (30,))
    angle, axis = natural_invariants(pose)
    for n in (2, 5, 9):
        v = axis * (F.tan(angle * (1.0 / (2 * n))) * (2.0 * n))
        Y = v.squared_norm()
        W = Y * (1.0 / (4 * n * n))
        P, Q = dc.polynomials.pq(W, n)
        norm = 1.0 / F.sqrt(1.0 + W) ** n
        corrected = DualQuaternion.from_parts(P * norm, v * (Q * norm * (1.0 / (2 * n))))
        printed = DualQuaternion.from_parts(P * norm, v * (Q * norm))
        assert pose_error(corrected, pose) < 1e-12
        assert pose_error(printed, pose) > 1e-2
    v = DualVector(rng.normal(size=(10, 3)), rng.normal(size=(10, 3)))
    ref = DualTensor.exp(v)
    sizes_printed, errs_corrected = [], []
    for n in (10, 100):
        W = v.squared_norm() * (1.0 / (4 * n * n))
        P, Q = dc.polynomials.pq_normalized(W, n)  # p_n/(1+w²)^{n/2}, q_n/(1+w²)^{n/2}
        V = ~v
        I = DualTensor.identity((10,))
        printed = I + V * (2.0 * P * Q) + (V @ V) * (2.0 * Q * Q)
        corrected = I + V * (2.0 * P * Q * (1.0 / (2 * n))) + (V @ V) * (2.0 * Q * Q * (1.0 / (4 * n * n)))
        sizes_printed.append(np.max(np.abs(printed.real)))
        errs_corrected.append(np.max(np.abs(corrected.real - ref.real)))
    assert sizes_printed[1] / sizes_printed[0] > 50  # ≈ n²: 100× for 10× n
    assert errs_corrected[1] < 1e-3 and errs_corrected[1] < errs_corrected[0] / 50


def test_errata_item3_lambert_tensor(rng):
    """§7 item 3: R = I + 4(1 − 2Y)√(1 − Y) ṽ + 8(1 − Y) ṽ²; printed (1 − Y) in the first term."""
    v = ball(rng, 80, 0.95)
    Y = v.squared_norm()
    a = F.sqrt(1.0 - Y)
    q = DualQuaternion.from_parts(1.0 - 2.0 * Y, v * (2.0 * a))  # the printed q̂ (correct)
    assert pose_error(q, caym_truth(v, a, 2)) < 1e-12
    D = q.tensor()
    V = ~v
    I = DualTensor.identity((80,))
    corrected = I + V * (4.0 * (1.0 - 2.0 * Y) * a) + (V @ V) * (8.0 * (1.0 - Y))
    printed = I + V * (4.0 * (1.0 - Y) * a) + (V @ V) * (8.0 * (1.0 - Y))
    assert np.max(np.abs(corrected.real - D.real)) < CAYLEY_CLOSED_FORM * 10
    assert np.max(np.abs(corrected.dual - D.dual)) < 1e-10
    assert np.max(np.abs(printed.real - D.real)) > 1e-2


def test_errata_item4_breusing_parameter(rng):
    """§7 item 4: v = tan(α/4)√(cos(α/4)) u = √(sin(α/4) tan(α/4)) u; the printed
    tan(α/4)√(cot(α/4)) u is not consistent with the printed a(v)."""
    pose = random_pose(rng, (40,))
    angle, axis = natural_invariants(pose)
    keep = angle.real > 0.1
    t = F.tan(angle * 0.25)
    corrected = axis * (t * F.sqrt(F.cos(angle * 0.25)))
    printed = axis * (t * F.sqrt(1.0 / t))

    def breusing_quaternion(v):  # as printed in item 4 (correct)
        Y = v.squared_norm()
        a = F.sqrt((F.sqrt(4.0 + Y * Y) - Y) * 0.5)
        s = a * a + Y
        return DualQuaternion.from_parts((a * a - Y) / s, v * (2.0 * a / s))

    assert pose_error(breusing_quaternion(corrected)[keep], pose[keep]) < 1e-12
    assert pose_error(breusing_quaternion(printed)[keep], pose[keep]) > 1e-2
    assert pose_error(dc.Breusing().to_dual_quaternion(corrected)[keep], pose[keep]) < 1e-12


def test_errata_eq129_131_rodrigues_dual_part(rng):
    """b⁰ = tan(α/2) u⁰ + (d/2) sec²(α/2) u (dual part of Eq. 92); printed d[1 + tan²(α/2)] u⁰.
    Truth: the Gibbs vector **q**/q of the unit dual quaternion (Eq. 44)."""
    pose = random_pose(rng, (50,))
    angle, axis = natural_invariants(pose)
    keep = (angle.real > 0.1) & (angle.real < 3.0)
    gibbs = pose.vector / pose.scalar
    al, d = angle.real, angle.dual
    u, u0 = axis.real, axis.dual
    corrected = np.tan(al / 2)[:, None] * u0 + (d / 2 / np.cos(al / 2) ** 2)[:, None] * u
    printed = (d * (1 + np.tan(al / 2) ** 2))[:, None] * u0
    assert np.max(np.abs(corrected - gibbs.dual)[keep]) < 1e-10
    assert np.max(np.abs(printed - gibbs.dual)[keep]) > 1e-2
    assert np.max(np.abs(dc.cayley_inverse(pose, 1).dual - gibbs.dual)[keep]) < 1e-10


# --- 4.2: statements that need a qualification ------------------------------------------------------
def half_turn(p=(0.3, -0.1, 0.2)):
    u = np.array([0.6, 0.0, 0.8])
    return DualQuaternion.from_rotation_translation(np.concatenate([[0.0], u]), np.asarray(p))


def test_errata_thm8_tensor_cayley_not_onto():
    """cay(ṽ) = (I + ṽ)(I − ṽ)⁻¹ misses the half-turns: there I + R is singular, so
    ṽ = (R − I)(R + I)⁻¹ has no solution; every other pose is reached."""
    R = half_turn().tensor()
    I = DualTensor.identity()
    with pytest.raises(ValueError, match="singular"):
        (R + I).inverse()
    with pytest.raises(dc.SingularBranchError, match="half-turn"):
        dc.cayley_inverse(R, 1)
    near = DualQuaternion.from_rotation_translation(
        [np.sin(5e-7), 0.6 * np.cos(5e-7), 0, 0.8 * np.cos(5e-7)], [0.3, -0.1, 0.2])
    v = dc.cayley_inverse(near, 1)
    T = dc.cayley_tensor_first_order(v)
    assert np.max(np.abs(T.real - near.tensor().real)) < 1e-9


def test_errata_sec5_rodrigues_condition_allows_translations():
    """b = tan(α/2)u needs Re α ≠ (2k+1)π, not Re α ≠ kπ: Re α = 0 (translation) gives ε d/2 u."""
    p = np.array([0.4, -1.0, 2.0])
    q = DualQuaternion.from_rotation_translation([1.0, 0, 0, 0], p)
    b = dc.cayley_inverse(q, 1)
    assert np.all(b.real == 0) and np.allclose(b.dual, p / 2, rtol=0, atol=1e-16)
    gibbs = q.vector / q.scalar
    assert b.allclose(gibbs, 0, 1e-16)


def test_errata_thm9_cay_misses_minus_one(rng):
    """cay(v) = (1 + v)²/N (the n = 2 map) never has real scalar part −1: it misses
    q̂ = −1 + ε…, though −q̂ (the same pose) is reached."""
    v = DualVector(rng.normal(size=(1000, 3)) * 10.0 ** rng.uniform(-3, 3, size=(1000, 1)))
    assert np.all(dc.cayley(v, 2).real[:, 0] > -1.0)  # → −1 only as |v| → ∞
    q = DualQuaternion.from_rotation_translation([-1.0, 0, 0, 0], [0.2, 0.3, 0.4])
    s = dc.cayley_inverse(q, 2)
    assert np.allclose(dc.cayley(s, 2).real, -q.real)  # the image is −q̂
    assert pose_error(dc.cayley(s, 2), q) < EXACT
    with pytest.raises(ZeroDivisionError):
        q.vector / (1.0 + q.scalar)  # σ = (q̂ − 1)/(q̂ + 1): q̂ + 1 is a zero divisor


def test_errata_thm10_half_cayley_misses_half_turns(rng):
    """cay_{1/2}(v) = (1 + v)/√N has scalar 1/√N > 0: half-turns (scalar 0) are never hit."""
    v = DualVector(rng.normal(size=(1000, 3)) * 10.0 ** rng.uniform(-3, 12, size=(1000, 1)))
    assert np.all(dc.cayley_half(v).real[:, 0] > 0)
    with pytest.raises(dc.SingularBranchError):
        dc.cayley_inverse(half_turn(), 1)


def test_errata_thm11_onto_for_n_at_least_2():
    """cay_{n/2} is onto the poses for n ≥ 2 (finite coordinates everywhere); not for n = 1."""
    poses = DualQuaternion.stack([half_turn(), DualQuaternion.identity(),
                                  DualQuaternion.from_rotation_translation([1.0, 0, 0, 0], [1, 2, 3.0]),
                                  DualQuaternion.from_rotation_translation([-1.0, 0, 0, 0], [1, 0, 0.0])])
    for n in range(2, 9):
        v = dc.cayley_inverse(poses, n)
        assert np.all(v.is_finite())
        assert pose_error(dc.cayley(v, n), poses) < EXACT
    with pytest.raises(dc.SingularBranchError):
        dc.cayley_inverse(poses, 1)


def test_errata_thm12_shadow_families_at_pure_translations():
    """At Re α = 0 each shadow k ≥ 1 is a family: the moment u⁰ ⊥ u does not enter the pose."""
    p = np.array([0.0, 0.0, 2.0])
    q = DualQuaternion.from_rotation_translation([1.0, 0, 0, 0], p)
    n, k = 3, 1
    t = np.tan(k * np.pi / n)
    base = dc.cayley_inverse(q, n, k)
    for w in ([1.0, 0, 0], [0, -3.0, 0], [0.5, 0.5, 0]):
        member = DualVector(base.real, base.dual + t * np.array(w))
        assert pose_error(dc.cayley(member, n), q) < EXACT
    # generic poses (Re α ≢ 0) have exactly n distinct branches
    g = DualQuaternion.from_rotation_translation([np.cos(0.4), np.sin(0.4), 0, 0], p)
    vs = dc.cayley_branches(g, n)
    assert len({tuple(np.round(np.concatenate([vs.real[j], vs.dual[j]]), 9)) for j in range(n)}) == n


def test_errata_sign_is_always_plus(rng):
    """(43), (50), (61): with principal powers the sign is +; only (62)/(65) with Re a < 0 and
    odd n give −, because aⁿ/|a|ⁿ = −1."""
    v = DualVector(rng.normal(size=(200, 3)) * 10.0 ** rng.uniform(-2, 3, size=(200, 1)),
                   rng.normal(size=(200, 3)))
    for n in range(1, 9):
        truth = power_by_products(one_plus(v), n) * (1.0 / F.sqrt(1.0 + v.squared_norm()) ** n)
        q = dc.cayley(v, n)
        scale = np.maximum(1.0, np.abs(truth.dual).max(-1))
        assert np.max(np.abs(q.real - truth.real)) < 1e-12  # +, not ±
        assert np.max(np.abs(q.dual - truth.dual).max(-1) / scale) < 1e-10
    small = ball(rng, 50, 0.5)
    for n, expected in ((3, -1.0), (4, 1.0)):
        a = DualNumber.constant(np.full(50, -2.0))
        caym = dc.cayley(small / a, n)  # cay_{n/2}(v/a), Eq. (59)
        assert np.allclose(caym.real, expected * caym_truth(small, a, n).real, atol=1e-13)


def test_errata_branch_ranges_eq106_113_120():
    """(106), (113), (120) print "k = 0, 2", "k = 0, 3", "k = 0, 4": every k = 0 … n − 1 works."""
    q = DualQuaternion.from_rotation_translation([np.cos(0.7), 0, np.sin(0.7), 0], [0.1, 0.2, 0.3])
    angle, axis = natural_invariants(q)
    for n in (3, 4, 5):
        for k in range(n):
            v = axis * F.tan((angle + 2 * k * np.pi) * (1.0 / (2 * n)))  # Eq. (49)
            assert pose_error(dc.cayley(v, n), q) < 1e-12
            assert dc.cayley_inverse(q, n, k).allclose(v, 1e-12, 1e-12)
