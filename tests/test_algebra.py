"""Layer 0: dual numbers, vectors and tensors against independent truths."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import BATCH_SHAPES
from helpers import richardson_derivative
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from tolerances import EXACT, FINITE_DIFFERENCE, GROUP_LAW

from dualkin import DualNumber, DualTensor, DualVector
from dualkin.algebra import even
from dualkin.algebra import functions as F

finite = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)


def dual_numbers(shape):
    return st.tuples(arrays(np.float64, shape, elements=finite), arrays(np.float64, shape, elements=finite)).map(
        lambda rd: DualNumber(*rd)
    )


def dual_vectors(shape):
    s = tuple(shape) + (3,)
    return st.tuples(arrays(np.float64, s, elements=finite), arrays(np.float64, s, elements=finite)).map(
        lambda rd: DualVector(*rd)
    )


def dual_tensors(shape):
    s = tuple(shape) + (3, 3)
    return st.tuples(arrays(np.float64, s, elements=finite), arrays(np.float64, s, elements=finite)).map(
        lambda rd: DualTensor(*rd)
    )


def close(a, b, tol=GROUP_LAW):
    assert type(a) is type(b)
    np.testing.assert_allclose(a.real, b.real, atol=tol, rtol=tol)
    np.testing.assert_allclose(a.dual, b.dual, atol=tol, rtol=tol)


# --- ring laws (hypothesis, every batch shape) ----------------------------------------------
@pytest.mark.parametrize("shape", BATCH_SHAPES)
@given(data=st.data())
def test_dual_number_ring_laws(shape, data):
    a, b, c = (data.draw(dual_numbers(shape)) for _ in range(3))
    close((a + b) * c, a * c + b * c)
    close(a * (b * c), (a * b) * c)
    close(a * b, b * a)
    close(a - a, DualNumber(np.zeros(shape)))
    # ε² = 0: the product's dual part is the product rule
    np.testing.assert_allclose((a * b).dual, a.real * b.dual + a.dual * b.real, atol=EXACT)


@pytest.mark.parametrize("shape", BATCH_SHAPES)
@given(data=st.data())
def test_dual_number_inverse_and_powers(shape, data):
    a = data.draw(dual_numbers(shape))
    a = DualNumber(np.where(np.abs(a.real) < 0.1, 0.5, a.real), a.dual)
    close(a * a.inverse(), DualNumber(np.ones(shape)), 1e-10)
    close(a**3, a * a * a)
    close(a**-2, (a * a).inverse(), 1e-9)
    pos = DualNumber(np.abs(a.real) + 0.1, a.dual)
    close(pos**0.5 * pos**0.5, pos, 1e-10)


@pytest.mark.parametrize("shape", BATCH_SHAPES)
@given(data=st.data())
def test_dual_vector_identities(shape, data):
    a, b, c = (data.draw(dual_vectors(shape)) for _ in range(3))
    # Lagrange: a × (b × c) = b(a·c) − c(a·b), in dual arithmetic
    close(a.cross(b.cross(c)), b * a.dot(c) - c * a.dot(b), 1e-10)
    # skew: ã b = a × b (Eq. 10); vect ã = a
    close((~a) @ b, a.cross(b))
    close((~a).vect(), a)
    # dyadic: (a ⊗ b) c = (c·b) a (Eq. 12)
    close(a.outer(b) @ c, a * c.dot(b), 1e-10)
    # triple product = det [a b c] (real part) and its directional derivative
    M = np.stack([a.real, b.real, c.real], -1)
    with np.errstate(all="ignore"):  # numpy's LU warns on exactly singular draws
        det = np.linalg.det(M)
    np.testing.assert_allclose(a.triple(b, c).real, det, atol=1e-10)


@pytest.mark.parametrize("shape", BATCH_SHAPES)
@given(data=st.data())
def test_dual_tensor_block_matrix_is_an_algebra_isomorphism(shape, data):
    """The 6×6 real image [[A, A⁰],[0, A]] turns dual products into real matrix products."""
    A, B = data.draw(dual_tensors(shape)), data.draw(dual_tensors(shape))
    x = data.draw(dual_vectors(shape))
    np.testing.assert_allclose((A @ B).block_matrix(), A.block_matrix() @ B.block_matrix(), atol=1e-10)
    y = A @ x
    stacked = np.concatenate([x.dual, x.real], -1)
    image = np.einsum("...ij,...j->...i", A.block_matrix(), stacked)
    np.testing.assert_allclose(np.concatenate([y.dual, y.real], -1), image, atol=1e-10)
    np.testing.assert_allclose(A.T.block_matrix()[..., :3, 3:], np.swapaxes(A.dual, -1, -2))


def test_dual_tensor_det_trace_inverse_against_differences(rng):
    A = DualTensor(rng.normal(size=(5, 3, 3)), rng.normal(size=(5, 3, 3)))
    # det(A + tA⁰) = det A + t d/dt det: dual part is the derivative (Eq. 9)
    for k in range(5):
        d = richardson_derivative(lambda t, k=k: np.linalg.det(A.real[k] + t * A.dual[k]), 0.0)
        assert abs(A.det().dual[k] - d) <= FINITE_DIFFERENCE * max(1, abs(d))
    np.testing.assert_allclose(A.det().real, np.linalg.det(A.real), atol=EXACT)
    np.testing.assert_allclose(A.trace().real, np.trace(A.real, axis1=-2, axis2=-1))
    close(A @ A.inverse(), DualTensor.identity((5,)), 1e-10)
    with pytest.raises(ValueError, match="singular"):
        DualTensor(np.zeros((3, 3))).inverse()


def test_identity_orthogonality_check():
    assert DualTensor.identity((2, 3)).is_orthogonal().all()
    assert not DualTensor(2 * np.eye(3)).is_orthogonal()


# --- transference: the dual part of a lifted function is a derivative -------------------------
LIFTED = [
    ("sin", F.sin, np.sin, 0.7),
    ("cos", F.cos, np.cos, 0.7),
    ("tan", F.tan, np.tan, 0.7),
    ("arctan", F.arctan, np.arctan, 0.7),
    ("sqrt", F.sqrt, np.sqrt, 1.7),
    ("root5", lambda a: F.root(a, 5), lambda x: x ** (1 / 5), 1.7),
    ("root3-negative", lambda a: F.root(a, 3), np.cbrt, -1.7),
    ("exp", F.exp, np.exp, 0.7),
    ("log", F.log, np.log, 1.7),
    ("abs", F.absolute, np.abs, -0.7),
    ("pow2.5", lambda a: a**2.5, lambda x: x**2.5, 1.7),
    ("inverse", lambda a: 1.0 / a, lambda x: 1.0 / x, 1.7),
]


@pytest.mark.parametrize("name,lifted,real,x0", LIFTED, ids=[t[0] for t in LIFTED])
def test_transference(name, lifted, real, x0):
    a0 = 0.37
    out = lifted(DualNumber(np.array(x0), np.array(a0)))
    np.testing.assert_allclose(out.real, real(x0), rtol=EXACT)
    assert abs(out.dual - a0 * richardson_derivative(real, x0)) <= FINITE_DIFFERENCE


def test_transference_atan2():
    y, x = 0.3, -1.1
    out = F.arctan2(DualNumber(y, 0.2), DualNumber(x, -0.5))
    d = richardson_derivative(lambda t: np.arctan2(y + 0.2 * t, x - 0.5 * t), 0.0)
    assert abs(out.dual - d) <= FINITE_DIFFERENCE
    assert out.real == pytest.approx(np.arctan2(y, x))


EVEN = [
    (even.cos_sqrt, lambda t: np.cos(t)),
    (even.sinc_sqrt, lambda t: np.sin(t) / t),
    (even.one_minus_cos_over_s, lambda t: (1 - np.cos(t)) / t**2),
    (even.theta_minus_sin_over_theta3, lambda t: (t - np.sin(t)) / t**3),
    (even.half_cot_coefficient, lambda t: (1 - t / 2 / np.tan(t / 2)) / t**2),
    (even.arcsin_sqrt_over_sqrt, lambda t: np.arcsin(t) / t),
]


@pytest.mark.parametrize("f,closed", EVEN, ids=[f.__name__ for f, _ in EVEN])
def test_even_functions_closed_form_and_derivative(f, closed):
    """Away from 0 the value equals the literal closed form; the dual part is d/ds."""
    thetas = np.array([0.3, 0.8, 0.99, 1.01, 1.7, 2.5]) * (0.35 if f is even.arcsin_sqrt_over_sqrt else 1)
    s = thetas**2
    np.testing.assert_allclose(f.value(s), closed(thetas), rtol=1e-12)
    for sk in s:
        d = richardson_derivative(lambda x, sk=sk: closed(np.sqrt(x)), sk, h=1e-4 * sk)
        assert abs(f.derivative(sk) - d) <= FINITE_DIFFERENCE * max(1.0, abs(d))
    out = f(DualNumber(s, np.full_like(s, 2.0)))
    np.testing.assert_allclose(out.dual, 2.0 * f.derivative(s))


def test_even_functions_small_angles_match_series_limits():
    s = np.array([0.0, 1e-24, 1e-12, 1e-6])
    np.testing.assert_allclose(even.one_minus_cos_over_s.value(s), 0.5 - s / 24, rtol=1e-12)
    np.testing.assert_allclose(even.theta_minus_sin_over_theta3.value(s), 1 / 6 - s / 120, rtol=1e-12)
    np.testing.assert_allclose(even.half_cot_coefficient.value(s), 1 / 12 + s / 720, rtol=1e-12)
    np.testing.assert_allclose(even.half_cot_coefficient.derivative(s), 1 / 720 + s / 15120, rtol=1e-9)
    # no warnings or NaN from the branch not taken
    with np.errstate(all="raise"):
        even.sinc_sqrt(DualNumber(np.array([0.0, 4.0]), np.array([1.0, 1.0])))


# --- magnitude and unit decomposition (Eq. 4–6) ---------------------------------------------
def test_magnitude_and_unit(rng):
    a = DualVector(rng.normal(size=(50, 3)), rng.normal(size=(50, 3)))
    m = a.magnitude()
    close(m * m, a.dot(a), 1e-12)
    alpha, u = a.unit()
    close(u * alpha, a, 1e-12)
    assert u.is_unit(1e-12).all()
    # pure dual vectors: |a| = ε‖a⁰‖ and u = a⁰/‖a⁰‖
    p = DualVector(np.zeros(3), np.array([0.0, 3.0, 4.0]))
    mp, up = p.unit()
    assert mp.real == 0 and mp.dual == pytest.approx(5.0)
    np.testing.assert_allclose(up.real, [0, 0.6, 0.8])
    close(up * mp, p)
    with pytest.raises(ValueError, match="zero dual vector"):
        DualVector.zeros().unit()


def test_plucker_line_helpers(rng):
    point = rng.normal(size=(10, 3))
    direction = rng.normal(size=(10, 3))
    line = DualVector.line_through(point, direction)
    u = direction / np.linalg.norm(direction, axis=-1, keepdims=True)
    np.testing.assert_allclose(line.direction(), u, atol=EXACT)
    np.testing.assert_allclose(line.moment(), np.cross(point, u), atol=EXACT)
    foot = line.foot_point()
    # the foot is on the line and perpendicular to it (the nearest point to the origin)
    np.testing.assert_allclose(np.einsum("...i,...i", foot, u), 0, atol=1e-12)
    np.testing.assert_allclose(np.cross(foot - point, u), 0, atol=1e-12)
    # any multiple of the line is the same line
    np.testing.assert_allclose((line * DualNumber(np.full(10, 2.0), np.full(10, 0.3))).foot_point(), foot, atol=1e-12)


# --- batch structure and bad input --------------------------------------------------------------
def test_batched_equals_loop(rng):
    a = DualVector(rng.normal(size=(4, 3)), rng.normal(size=(4, 3)))
    b = DualVector(rng.normal(size=(4, 3)), rng.normal(size=(4, 3)))
    batched = a.cross(b)
    for k in range(4):
        close(batched[k], a[k].cross(b[k]), 0)
    T = DualTensor(rng.normal(size=(4, 3, 3)), rng.normal(size=(4, 3, 3)))
    for k in range(4):
        close((T @ a)[k], T[k] @ a[k], 0)


def test_indexing_reshape_stack_broadcast(rng):
    a = DualVector(rng.normal(size=(3, 1, 2, 3)), rng.normal(size=(3, 1, 2, 3)))
    assert a.batch_shape == (3, 1, 2)
    assert a[0].batch_shape == (1, 2)
    assert a[..., 1].batch_shape == (3, 1)
    assert a.reshape(6).batch_shape == (6,)
    assert a.broadcast_to((3, 4, 2)).batch_shape == (3, 4, 2)
    assert DualVector.stack([a, a], axis=1).batch_shape == (3, 2, 1, 2)
    assert DualVector.concatenate([a, a], axis=0).batch_shape == (6, 1, 2)
    with pytest.raises(IndexError, match="components"):
        a[0, 0, 0, 0]


def test_bad_input_messages():
    with pytest.raises(ValueError, match=r"DualVector.real must have shape \(\*batch, 3\)"):
        DualVector(np.zeros(4))
    with pytest.raises(ValueError, match="same shape"):
        DualVector(np.zeros((2, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="finite"):
        DualNumber(np.array([1.0, np.nan]))
    with pytest.raises(ZeroDivisionError, match="real part 0"):
        DualNumber(2.0) / DualNumber(0.0, 1.0)
    with pytest.raises(ZeroDivisionError, match="real part 0"):
        DualVector(np.ones(3)) / DualNumber(np.array(0.0), np.array(1.0))
    with pytest.raises(TypeError, match="ambiguous"):
        bool(DualNumber(1.0))


def test_reflected_operators_with_arrays_and_scalars():
    a = DualNumber(np.array([1.0, 2.0]), np.array([3.0, 4.0]))
    out = np.array([2.0, 3.0]) * a
    assert isinstance(out, DualNumber)
    np.testing.assert_allclose(out.dual, [6.0, 12.0])
    assert isinstance(1.0 - a, DualNumber)
    assert isinstance(2.0 / a, DualNumber)
    assert (a < 1.5).tolist() == [True, False]
    v = DualVector(np.ones((2, 3)))
    assert isinstance(np.array([1.0, 2.0]) * v, DualVector)
