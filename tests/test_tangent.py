"""Tangent operators dexp, dcay_n (Eq. 81–89): identities, finite differences, closed forms
of §9 (corrected and as printed), Pinocchio's Jexp6 / Jlog6 / WORLD velocities, bad input.

Independent truths: Richardson-extrapolated central differences of poses built by
repeated dual-quaternion products ((1 + v)/√N)ⁿ (never the polynomials under test),
``pin.exp6`` / ``pin.Jexp6`` / ``pin.Jlog6`` / ``pin.log6``, and exact group identities.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import BATCH_SHAPES
from helpers import scale_relative_error
from hypothesis import given, settings
from hypothesis import strategies as st
from test_kinematics_support import cay_reference, dv, fd_jacobian, richardson, six
from tolerances import EXACT, FINITE_DIFFERENCE, PINOCCHIO, TANGENT_IDENTITY

import dualkin as dk
from dualkin import DualNumber, DualQuaternion, DualTensor, DualVector
from dualkin.kinematics import (
    dcay,
    dcay_body,
    dcay_inv,
    dcay_inv_body,
    dexp,
    dexp_body,
    dexp_inv,
    dexp_inv_body,
    tangent_coefficients,
)
from dualkin.quaternion import dual_tensor_from_dual_quaternion

seeds = st.integers(0, 2**32 - 1)
ORDERS = range(1, 9)


# --- samplers ----------------------------------------------------------------------------
def cayley_samples(rng, shape, n, *, pure_translations=True, margin=0.25):
    """Cayley-n coordinates v = tan(φ) u + ε v⁰ over the whole line, principal and shadow.

    φ ∈ (−π/2, π/2) uniformly (|φ| > π/2n are shadow-branch coordinates), kept 0.05 away
    from the blow-up φ = ±π/2 and ``margin`` from the singular points nφ = mπ (m ≠ 0) of
    dcay_n⁻¹;
    a quarter of the samples are pure translations (Re v = 0).
    """
    shape = tuple(shape)
    size = int(np.prod(shape, dtype=int))
    phi = rng.uniform(-np.pi / 2 + 0.05, np.pi / 2 - 0.05, size=8 * size + 8)
    m = np.round(n * phi / np.pi)
    phi = phi[(m == 0) | (np.abs(n * phi - m * np.pi) >= margin)][:size].reshape(shape)
    u = rng.normal(size=shape + (3,))
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    real = np.tan(phi)[..., None] * u
    if pure_translations:
        real = np.where(rng.uniform(size=shape + (1,)) < 0.25, 0.0, real)
    return dv(real, rng.normal(size=shape + (3,)))


def euler_samples(rng, shape):
    """Dual Euler vectors with |Re a| ∈ [0, 2π − 0.1], some tiny, some pure translations."""
    shape = tuple(shape)
    theta = rng.uniform(0.0, 2 * np.pi - 0.1, size=shape)
    theta = np.where(rng.uniform(size=shape) < 0.2, 10.0 ** rng.uniform(-12, -3, shape), theta)
    theta = np.where(rng.uniform(size=shape) < 0.2, 0.0, theta)
    u = rng.normal(size=shape + (3,))
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    return dv(theta[..., None] * u, rng.normal(size=shape + (3,)))


def identity_error(T: DualTensor) -> float:
    return float(
        max(np.max(np.abs(T.real - np.eye(3)), initial=0.0), np.max(np.abs(T.dual), initial=0.0))
    )


def tensor_error(A: DualTensor, B: DualTensor) -> float:
    """Scale-relative max difference over real and dual parts."""
    scale = max(1.0, float(np.max(np.abs(B.real))), float(np.max(np.abs(B.dual))))
    return float(max(np.max(np.abs(A.real - B.real)), np.max(np.abs(A.dual - B.dual)))) / scale


# --- identities ----------------------------------------------------------------------------
@pytest.mark.parametrize("shape", BATCH_SHAPES)
@settings(max_examples=30)
@given(seed=seeds, n=st.integers(1, 8))
def test_dcay_times_its_inverse_is_identity(shape, n, seed):
    v = cayley_samples(np.random.default_rng(seed), shape, n)
    assert identity_error(dcay(v, n) @ dcay_inv(v, n)) <= TANGENT_IDENTITY
    assert identity_error(dcay_inv(v, n) @ dcay(v, n)) <= TANGENT_IDENTITY
    assert identity_error(dcay_body(v, n) @ dcay_inv_body(v, n)) <= TANGENT_IDENTITY
    assert dcay(v, n).batch_shape == shape


@pytest.mark.parametrize("n", ORDERS)
def test_dcay_times_its_inverse_is_identity_on_a_large_sample(n, rng):
    """2000 samples per order: principal and shadow coordinates, a quarter pure translations."""
    v = cayley_samples(rng, (2000,), n)
    assert identity_error(dcay(v, n) @ dcay_inv(v, n)) <= TANGENT_IDENTITY


@pytest.mark.parametrize("shape", BATCH_SHAPES)
@settings(max_examples=30)
@given(seed=seeds)
def test_dexp_times_its_inverse_is_identity(shape, seed):
    a = euler_samples(np.random.default_rng(seed), shape)
    assert identity_error(dexp(a) @ dexp_inv(a)) <= TANGENT_IDENTITY
    assert identity_error(dexp_inv(a) @ dexp(a)) <= TANGENT_IDENTITY
    assert identity_error(dexp_body(a) @ dexp_inv_body(a)) <= TANGENT_IDENTITY


@pytest.mark.parametrize("n", ORDERS)
def test_body_operator_is_transpose_and_rotates_the_spatial_one(n, rng):
    """ω_B = Rᵀω for every v̇: dcay_nᵀ = Δ(q̂)ᵀ dcay_n (the body/spatial relation, Eq. 86)."""
    v = cayley_samples(rng, (20,), n)
    R = dual_tensor_from_dual_quaternion(cay_reference(v, n))
    assert tensor_error(dcay_body(v, n), R.T @ dcay(v, n)) <= TANGENT_IDENTITY
    a = euler_samples(rng, (20,))
    R = DualTensor.exp(a)
    assert tensor_error(dexp_body(a), R.T @ dexp(a)) <= TANGENT_IDENTITY
    assert tensor_error(dexp_inv_body(a), dexp_inv(a).T) <= EXACT


def test_public_names_at_the_package_root():
    v = dv([0.1, 0.2, -0.3], [1.0, 0.0, 2.0])
    assert dk.dcay(v, 3).allclose(dcay(v, 3), 0, 0)
    assert dk.dcay_inv(v, 3).allclose(dcay_inv(v, 3), 0, 0)
    assert dk.dexp(v).allclose(dexp(v), 0, 0)
    assert dk.dexp_inv(v).allclose(dexp_inv(v), 0, 0)


# --- finite differences --------------------------------------------------------------------
MAGNITUDES = (0.0, 1e-9, 1e-5, 1e-2, 0.3, 1.0, 3.0)


@pytest.mark.parametrize("n", ORDERS)
@pytest.mark.parametrize("frame", ["spatial", "body"])
def test_dcay_equals_finite_differences_of_the_cayley_map(n, frame, rng):
    """The 6×6 block of dcay_n (or its transpose) is the derivative of v ↦ twist, ≤ 1e-8."""
    worst = 0.0
    for mag in MAGNITUDES:
        u = rng.normal(size=3)
        x = mag * u / np.linalg.norm(u)
        if mag and abs(np.sin(n * np.arctan(mag))) < 0.05 and 2 * np.arctan(mag) * n > 1:
            continue  # skip a sample too near the singular set q_n = 0
        v = dv(x, rng.normal(size=3))
        J = fd_jacobian(lambda w: cay_reference(w, n), v, h=2e-3 / n, frame=frame)
        T = dcay(v, n) if frame == "spatial" else dcay_body(v, n)
        worst = max(worst, np.max(np.abs(T.block_matrix() - J)) / max(1.0, np.max(np.abs(J))))
    assert worst <= FINITE_DIFFERENCE


@pytest.mark.parametrize("frame", ["spatial", "body"])
def test_dexp_equals_finite_differences_of_the_exponential(frame, rng):
    worst = 0.0
    for mag in (*MAGNITUDES, 5.0, 6.0):
        u = rng.normal(size=3)
        a = dv(mag * u / np.linalg.norm(u), rng.normal(size=3))
        J = fd_jacobian(lambda w: DualQuaternion.exp(w * 0.5), a, h=2e-3, frame=frame)
        T = dexp(a) if frame == "spatial" else dexp_body(a)
        worst = max(worst, np.max(np.abs(T.block_matrix() - J)) / max(1.0, np.max(np.abs(J))))
    assert worst <= FINITE_DIFFERENCE


def test_pure_translation_limits_are_exact():
    """Re = 0: dexp = I + ½α̃ (coefficient 1/6 of α̃²/|α|², Eq. 82), dexp⁻¹ = I − ½α̃ (1/12),
    dcay_n = 2n I + 2n² ε ṽ⁰ (Eq. 88 with r_n, p_n, q_n at Y = 0)."""
    a0 = np.array([0.3, -1.0, 2.0])
    a = dv(np.zeros(3), a0)
    A = (~a).dual
    np.testing.assert_array_equal(dexp(a).real, np.eye(3))
    np.testing.assert_allclose(dexp(a).dual, 0.5 * A, rtol=0, atol=EXACT)
    np.testing.assert_allclose(dexp_inv(a).dual, -0.5 * A, rtol=0, atol=EXACT)
    for n in ORDERS:
        T = dcay(a, n)
        np.testing.assert_allclose(T.real, 2 * n * np.eye(3), rtol=0, atol=EXACT)
        np.testing.assert_allclose(T.dual, 2 * n * n * A, rtol=0, atol=EXACT * n * n)
        Ti = dcay_inv(a, n)
        np.testing.assert_allclose(Ti.real, np.eye(3) / (2 * n), rtol=0, atol=EXACT)
    assert np.isfinite(dcay(dv(np.zeros((4, 3)), np.zeros((4, 3))), 5).real).all()


def test_small_angles_are_stable_in_the_dual_part():
    """θ = 1e-12 … 1e-4: the dual parts (derivatives of cancelled quantities) stay exact.

    Truth: c₂ = (θ − sin θ)/θ³ and c₃ by their Taylor series to O(θ⁶), from which the
    dual part of dexp along the radial direction follows; and the FD Jacobian above.
    """
    for theta in (1e-12, 1e-8, 1e-6, 1e-4):
        u = np.array([0.6, 0.0, 0.8])
        a = dv(theta * u, [0.0, 0.0, 0.0])
        # c1, c2 series: c1 = 1/2 − θ²/24 + θ⁴/720, c2 = 1/6 − θ²/120 + θ⁴/5040
        s = theta * theta
        c1 = 0.5 - s / 24 + s * s / 720
        c2 = 1 / 6 - s / 120 + s * s / 5040
        K = (~a).real
        np.testing.assert_allclose(dexp(a).real, np.eye(3) + c1 * K + c2 * K @ K, atol=1e-16)
        # radial dual perturbation a⁰ = a: d/dλ dexp((1+λ)a) at λ = 0 (series derivative)
        b = dv(theta * u, theta * u)
        dc1 = 2 * s * (-1 / 24 + s / 360)
        dc2 = 2 * s * (-1 / 120 + s / 2520)
        ref = c1 * K + dc1 * K + 2 * c2 * K @ K + dc2 * K @ K
        np.testing.assert_allclose(dexp(b).dual, ref, rtol=0, atol=1e-15 * max(1.0, theta))


def test_no_overflow_for_large_order_and_large_coordinates():
    v = dv([[60.0, -80.0, 0.0], [1e3, 2e3, -1e3]], [[1.0, 2.0, 3.0], [0.5, -0.5, 1.0]])
    for n in (12, 40):
        T = dcay(v, n)
        assert np.isfinite(T.real).all() and np.isfinite(T.dual).all()
    # the identity holds where the coordinates are well inside a chart (large n, moderate v)
    w = dv([0.02, 0.01, -0.03], [0.4, -1.0, 0.3])
    for n in (12, 20):
        assert identity_error(dcay(w, n) @ dcay_inv(w, n)) <= TANGENT_IDENTITY


# --- the polynomials r_n, s_n (docs/maths.md §1.8 table) ------------------------------------------
def test_polynomials_r_s_satisfy_their_definitions():
    """r_n Y = nNⁿ⁻¹ − p_n q_n and s_n Y = N q_n − n p_n, checked at random Y in 50-digit
    rational arithmetic via p_n, q_n from (1 + iX)ⁿ (Eq. 51–52)."""
    from fractions import Fraction

    for n in range(1, 13):
        c = tangent_coefficients(n)
        for Y in (Fraction(3, 7), Fraction(11, 2), Fraction(1, 1000)):
            a, b = Fraction(1), Fraction(0)  # (1 + iX)ⁿ with X² = Y as a + b X i
            for _ in range(n):
                a, b = a - b * Y, a + b  # (a + b X i)(1 + X i) = a − bY + (a + b) X i
            p, q = a, b
            ev = lambda cs, Y=Y: sum(Fraction(k) * Y**i for i, k in enumerate(cs))  # noqa: E731
            N = 1 + Y
            assert ev(c.r) * Y == n * N ** (n - 1) - p * q
            assert ev(c.s) * Y == N * q - n * p
            assert ev(c.q2n) == 2 * p * q and ev(c.q_squared) == q * q


def test_polynomial_table_of_math_md():
    table_r = {1: [0], 2: [4], 3: [16], 4: [40, -16, 8], 5: [80, -96, 80],
               6: [140, -336, 456, -80, 12], 7: [224, -896, 1856, -896, 224],
               8: [336, -2016, 6000, -5440, 2352, -224, 16]}  # fmt: skip
    table_s = {1: [1], 2: [4], 3: [11, -1], 4: [24, -8], 5: [45, -34, 1], 6: [76, -104, 12],
               7: [119, -259, 69, -1], 8: [176, -560, 272, -16]}  # fmt: skip
    for n in ORDERS:
        assert tangent_coefficients(n).r == table_r[n]
        assert tangent_coefficients(n).s == table_s[n]


# --- the closed forms of §9, corrected and as printed --------------------------------------
def _axial(v: DualVector, a, b, c) -> DualTensor:
    I = DualTensor.identity(v.batch_shape)
    return I * a + (~v) * b + v.outer(v) * c


def corrected_closed_form(n, v):
    """(dcay_n, dcay_n⁻¹) of Eq. 97–125 as corrected in docs/maths.md §1.8, in Y = v·v (dual)."""
    Y = v.squared_norm()
    N = 1.0 + Y
    h = -0.5
    if n == 1:
        return _axial(v, 2 / N, 2 / N, 0.0 * Y), _axial(v, 0.5 + 0 * Y, h, 0.5 + 0 * Y)
    if n == 2:
        k = 4 / N**2
        return _axial(v, k * (1 - Y), k * 2, k * 2), _axial(v, (1 - Y) / 4, h, 0.5 + 0 * Y)
    if n == 3:
        k = 2 / N**3
        d = _axial(v, k * (1 - 3 * Y) * (3 - Y), k * (3 - Y) ** 2, k * 16)
        return d, _axial(v, (1 - 3 * Y) / (2 * (3 - Y)), h, (11 - Y) / (6 * (3 - Y)))
    if n == 4:
        k = 8 / N**4
        P = 1 - 6 * Y + Y * Y
        d = _axial(v, k * P * (1 - Y), k * 4 * (1 - Y) ** 2, k * (2 * Y * Y - 4 * Y + 10))
        return d, _axial(v, P / (8 * (1 - Y)), h, (3 - Y) / (4 * (1 - Y)))
    if n == 5:
        k = 2 / N**5
        P = 1 - 10 * Y + 5 * Y * Y
        Q = 5 - 10 * Y + Y * Y
        d = _axial(v, k * P * Q, k * Q * Q, k * (80 - 96 * Y + 80 * Y * Y))
        return d, _axial(v, P / (2 * Q), h, (45 - 34 * Y + Y * Y) / (10 * Q))
    raise ValueError(n)


def printed(eq, v):
    """The misprinted closed forms exactly as the paper's dump prints them (§9)."""
    Y = v.squared_norm()
    N = 1.0 + Y
    h = -0.5
    one = 1.0 + 0 * Y
    if eq == "105":
        return _axial(v, (1 - Y) / 2, h, 0.5 * one)
    if eq == "111":
        k = 2 / N**3
        return _axial(v, k * (1 - 3 * Y) * (3 - Y), k * (3 - Y) ** 2, k * (16 + 9 * Y))
    if eq == "112":
        return _axial(v, (1 - 3 * Y) / (3 - Y), h, (11 - Y) / (6 * (3 - Y)))
    if eq == "118":
        k = 8 / N**4
        P = 1 - 6 * Y + Y * Y
        return _axial(v, k * P * (1 - Y), k * 4 * (1 - Y), k * (Y * Y - 3 * Y + 10))
    if eq == "119a":  # "− (8|v|² + 3) / (8(1 − |v|²))"
        return _axial(v, (1 - 6 * Y + Y * Y) / (8 * (1 - Y)), h, -(8 * Y + 3) / (8 * (1 - Y)))
    if eq == "119b":  # "(−8|v|² + 3) / (8(1 − |v|²))"
        return _axial(v, (1 - 6 * Y + Y * Y) / (8 * (1 - Y)), h, (3 - 8 * Y) / (8 * (1 - Y)))
    if eq == "124":
        k = 2 / N**5
        P = 1 - 10 * Y + Y * Y
        Q = 5 - 10 * Y + Y * Y
        return _axial(v, k * P * Q, k * Q, k * (40 - 48 * Y + 40 * Y * Y))
    if eq == "125":
        Q = 5 - 10 * Y + Y * Y
        return _axial(v, (1 - 10 * Y + Y * Y) / (2 * Q), h, (45 - 16 * Y + Y * Y) / (10 * Q))
    raise ValueError(eq)


PRINTED_CORRECT = {"97": (1, 0), "98": (1, 1), "104": (2, 0)}
PRINTED_WRONG = {"105": (2, 1), "111": (3, 0), "112": (3, 1), "118": (4, 0), "119a": (4, 1),
                 "119b": (4, 1), "124": (5, 0), "125": (5, 1)}  # fmt: skip


@pytest.mark.parametrize("n", range(1, 6))
def test_corrected_closed_forms_equal_the_general_formula(n, rng):
    v = cayley_samples(rng, (50,), n)
    d, di = corrected_closed_form(n, v)
    assert tensor_error(d, dcay(v, n)) <= EXACT * 100
    assert tensor_error(di, dcay_inv(v, n)) <= EXACT * 100


@pytest.mark.parametrize("n", range(1, 6))
def test_corrected_closed_forms_equal_finite_differences(n, rng):
    for _ in range(3):
        v = dv(0.35 * rng.normal(size=3) / np.sqrt(3), rng.normal(size=3))
        J = fd_jacobian(lambda w: cay_reference(w, n), v, h=2e-3 / n)
        d, di = corrected_closed_form(n, v)
        assert np.max(np.abs(d.block_matrix() - J)) / max(1, np.max(np.abs(J))) <= FINITE_DIFFERENCE
        assert np.max(np.abs(di.block_matrix() @ J - np.eye(6))) <= FINITE_DIFFERENCE


def _truth_error(eq, v, J):
    n, inverse = {**PRINTED_CORRECT, **PRINTED_WRONG}[eq]
    T = printed(eq, v) if eq in PRINTED_WRONG else corrected_closed_form(n, v)[inverse]
    if inverse:
        return float(np.max(np.abs(T.block_matrix() @ J - np.eye(6))))
    return float(np.max(np.abs(T.block_matrix() - J)) / max(1.0, np.max(np.abs(J))))


@pytest.mark.parametrize("eq", sorted(PRINTED_CORRECT))
def test_printed_closed_forms_that_are_right(eq):
    """(97), (98), (104) as printed equal the finite-difference truth."""
    n = PRINTED_CORRECT[eq][0]
    v = dv([0.3, -0.2, 0.25], [0.7, 0.1, -0.4])
    J = fd_jacobian(lambda w: cay_reference(w, n), v, h=2e-3 / n)
    assert _truth_error(eq, v, J) <= FINITE_DIFFERENCE


@pytest.mark.parametrize("eq", sorted(PRINTED_WRONG))
def test_printed_closed_forms_that_are_wrong(eq):
    """The misprints of (105), (111), (112), (118), (119), (124), (125) (docs/errata.md):
    as printed they miss the finite-difference truth by far more than its error."""
    n = PRINTED_WRONG[eq][0]
    v = dv([0.3, -0.2, 0.25], [0.7, 0.1, -0.4])
    J = fd_jacobian(lambda w: cay_reference(w, n), v, h=2e-3 / n)
    assert _truth_error(eq, v, J) > 1e-2


def _literal_88_89(v: DualVector, n: int):
    """Eq. (88)/(89) exactly as printed, with the division by |v|² (dual, needs Re v ≠ 0)."""
    Y = v.squared_norm()
    p, q = dk.cayley.polynomials.pq(Y, n) if hasattr(dk, "cayley") else (None, None)
    N = 1.0 + Y
    d = _axial(v, 2 * q * p / N**n, 2 * q * q / N**n, 2 * (n * N ** (n - 1) - q * p) / (Y * N**n))
    di = _axial(v, p / (2 * q), -0.5 + 0 * Y, (N * q - n * p) / (2 * n * Y * q))
    return d, di


@pytest.mark.parametrize("n", ORDERS)
def test_general_formulas_88_89_as_printed_are_right_but_not_at_pure_translations(n, rng):
    """(88)/(89) are correct (errata: only the specialisations are wrong) where |v|² is
    invertible; at a pure translation |v|² = 0 is a zero divisor — the polynomial form
    r_n, s_n is needed there."""
    import dualkin.cayley.polynomials  # noqa: F401

    v = cayley_samples(rng, (30,), n, pure_translations=False)
    d, di = _literal_88_89(v, n)
    assert tensor_error(d, dcay(v, n)) <= 1e-9
    assert tensor_error(di, dcay_inv(v, n)) <= 1e-9
    with pytest.raises(ZeroDivisionError):
        _literal_88_89(dv(np.zeros(3), [1.0, 2.0, 3.0]), n)


# --- Pinocchio -------------------------------------------------------------------------------
def test_pinocchio_jexp6_jlog6(rng):
    """Jexp6 = blk(dexpᵀ), M.action·Jexp6 = blk(dexp), Jlog6(M) = blk(dexp⁻ᵀ) (docs/maths.md §2)."""
    worst = [0.0, 0.0, 0.0]
    for k in range(200):
        # Pinocchio 4.1's own closed forms cancel for 1e-4 < θ < 0.07: see the next test
        theta = rng.uniform(0.07, np.pi - 1e-3) if k % 10 else 10.0 ** rng.uniform(-9, -4)
        u = rng.normal(size=3)
        w = theta * u / np.linalg.norm(u)
        nu = pin.Motion(rng.normal(size=3) * 2, w)
        a = dv(nu.angular, nu.linear)
        M = pin.exp6(nu)
        worst[0] = max(worst[0], scale_relative_error(dexp_body(a).block_matrix(), pin.Jexp6(nu)))
        worst[1] = max(
            worst[1], scale_relative_error(dexp(a).block_matrix(), M.action @ pin.Jexp6(nu))
        )
        worst[2] = max(worst[2], scale_relative_error(dexp_inv_body(a).block_matrix(), pin.Jlog6(M)))
    assert max(worst) <= PINOCCHIO
    # the other conventions are not Pinocchio's
    a = dv([0.4, -0.9, 0.3], [1.0, 2.0, -1.0])
    nu = pin.Motion(a.dual, a.real)
    assert np.max(np.abs(pin.Jexp6(nu) - dexp(a).block_matrix())) > 0.1


def test_pinocchio_jexp6_jlog6_lose_accuracy_at_small_angles(rng):
    """A peer bug found here: in Pinocchio 4.1, Jexp6 and Jlog6 lose up to ~1e-4 in the
    linear-angular block for rotation angles 1e-4 < θ < 0.07 (cancellation below its Taylor
    switch). dexp stays on the finite-difference truth there."""
    from test_kinematics_support import fd_jacobian

    theta = 1.5e-4
    u = rng.normal(size=3)
    nu = pin.Motion(rng.normal(size=3) * 2, theta * u / np.linalg.norm(u))
    a = dv(nu.angular, nu.linear)
    J = fd_jacobian(lambda w: DualQuaternion.exp(w * 0.5), a, h=1e-4, frame="body")
    assert np.max(np.abs(dexp_body(a).block_matrix() - J)) <= FINITE_DIFFERENCE
    assert np.max(np.abs(pin.Jexp6(nu) - J)) > 1e-7
    Jlog = np.linalg.inv(J)
    assert np.max(np.abs(dexp_inv_body(a).block_matrix() - Jlog)) <= FINITE_DIFFERENCE
    assert np.max(np.abs(pin.Jlog6(pin.exp6(nu)) - Jlog)) > 1e-7


@pytest.mark.parametrize("n", range(1, 7))
def test_dcay_block_maps_rates_to_pinocchio_world_velocity(n, rng):
    """blk(dcay_n)[v̇⁰; v̇] = WORLD velocity of M(s) = se3(cay_n(v + s v̇)), measured by
    differences of pin.log6(M(±h) M(0)⁻¹); the transpose gives the LOCAL velocity."""
    for _ in range(3):
        x = rng.normal(size=6) * 0.3
        xd = rng.normal(size=6)
        v = dv(x[3:], x[:3])

        def se3(s, x=x, xd=xd):
            y = x + s * xd
            return pin.SE3(cay_reference(dv(y[3:], y[:3]), n).matrix())

        Mi = se3(0.0).inverse()
        h = 2e-3 / n
        world = richardson(lambda s, Mi=Mi, se3=se3: pin.log6(se3(s) * Mi).vector, h)
        local = richardson(lambda s, Mi=Mi, se3=se3: pin.log6(Mi * se3(s)).vector, h)
        assert np.max(np.abs(dcay(v, n).block_matrix() @ xd - world)) <= FINITE_DIFFERENCE
        assert np.max(np.abs(dcay_body(v, n).block_matrix() @ xd - local)) <= FINITE_DIFFERENCE


# --- bad input -------------------------------------------------------------------------------
def test_bad_input():
    v = dv([0.1, 0.2, 0.3], [0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="n must be an integer ≥ 1"):
        dcay(v, 0)
    with pytest.raises(TypeError, match="n must be an integer"):
        dcay(v, 2.0)
    with pytest.raises(TypeError, match="v must be a DualVector"):
        dcay(np.zeros(3), 2)
    with pytest.raises(TypeError, match="a must be a DualVector"):
        dexp(np.zeros(3))
    for n in (3, 4, 5, 6):
        s = dv([np.tan(np.pi / n), 0.0, 0.0], [0.0, 1.0, 0.0])
        with pytest.raises(ValueError, match=f"dcay_{n}\\^-1 is singular"):
            dcay_inv(s, n)
        T = dcay(s, n)  # dcay itself exists there, but collapses to its axial part
        assert np.linalg.matrix_rank(T.real, 1e-10) == 1
        assert np.linalg.matrix_rank(T.block_matrix(), 1e-10) == 2
    with pytest.raises(ValueError, match="dexp\\^-1 is singular"):
        dexp_inv(dv([2 * np.pi, 0.0, 0.0], [0.0, 0.0, 0.0]))
    assert np.isfinite(dexp_inv(dv([3 * np.pi, 0.0, 0.0], [0.0, 1.0, 0.0])).real).all()


def test_shapes_and_types():
    v = DualVector(np.zeros((3, 1, 2, 3)), np.ones((3, 1, 2, 3)))
    for op in (dexp, dexp_inv, dexp_body, dexp_inv_body):
        assert op(v).batch_shape == (3, 1, 2)
    for op in (dcay, dcay_inv, dcay_body, dcay_inv_body):
        assert isinstance(op(v, 3), DualTensor) and op(v, 3).batch_shape == (3, 1, 2)
    assert isinstance(DualNumber(1.0), DualNumber)
    assert six(v).shape == (3, 1, 2, 6)
