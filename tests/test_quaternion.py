"""Layer 1: dual quaternions, Δ, exp/log, invariants — group laws and independent truths."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import BATCH_SHAPES
from helpers import (
    axis_angle_matrix,
    edge_case_homogeneous,
    random_homogeneous,
    rotation_matrices_from_wxyz,
    scale_relative_error,
)
from hypothesis import given
from hypothesis import strategies as st
from tolerances import EXACT, GROUP_LAW, PINOCCHIO

from dualkin import DualQuaternion, DualTensor, DualVector
from dualkin.quaternion import (
    dual_quaternion_from_dual_tensor,
    dual_tensor_from_dual_quaternion,
    dual_tensor_from_natural_invariants,
    matrix_from_dual_tensor,
    natural_invariants,
    sclerp,
)


def poses(shape, seed):
    rng = np.random.default_rng(seed)
    return DualQuaternion.from_matrix(random_homogeneous(rng, shape))


seeds = st.integers(0, 2**32 - 1)


def assert_same_pose(q1, q2, tol=GROUP_LAW):
    """Equality up to the double cover: q̂ and −q̂ are the same pose."""
    err = np.minimum(
        np.max(np.abs(q1.real - q2.real), -1) + np.max(np.abs(q1.dual - q2.dual), -1),
        np.max(np.abs(q1.real + q2.real), -1) + np.max(np.abs(q1.dual + q2.dual), -1),
    )
    assert np.max(err, initial=0) <= tol


@pytest.mark.parametrize("shape", BATCH_SHAPES)
@given(seed=seeds)
def test_group_laws(shape, seed):
    a, b, c = poses(shape, seed), poses(shape, seed + 1), poses(shape, seed + 2)
    I = DualQuaternion.identity(shape)
    assert_same_pose((a * b) * c, a * (b * c))
    assert_same_pose(a * I, a, 0)
    assert_same_pose(a * a.inverse(), I)
    assert_same_pose(a.inverse(), a.quaternion_conjugate())
    assert a.is_unit().all() and (a * b).is_unit(1e-12).all()
    # Δ is a homomorphism and forgets the sign (Theorem 6)
    D = dual_tensor_from_dual_quaternion
    np.testing.assert_allclose(D(b * a).real, (D(b) @ D(a)).real, atol=GROUP_LAW)
    np.testing.assert_allclose(D(b * a).dual, (D(b) @ D(a)).dual, atol=GROUP_LAW)
    np.testing.assert_array_equal(D(-a).real, D(a).real)
    np.testing.assert_array_equal(D(-a).dual, D(a).dual)
    assert D(a).is_orthogonal(1e-12).all()
    # exp ∘ log = id, Δ⁻¹ ∘ Δ = ± id
    assert_same_pose(DualQuaternion.exp(a.log()), a)
    assert_same_pose(dual_quaternion_from_dual_tensor(D(a)), a)


@pytest.mark.parametrize("shape", BATCH_SHAPES)
@given(seed=seeds)
def test_matrix_round_trip_and_action_on_points(shape, seed):
    rng = np.random.default_rng(seed)
    T = random_homogeneous(rng, shape)
    q = DualQuaternion.from_matrix(T)
    np.testing.assert_allclose(q.matrix(), T, atol=EXACT)
    np.testing.assert_allclose(matrix_from_dual_tensor(q.tensor()), T, atol=EXACT)
    x = rng.normal(size=shape + (3,))
    ref = np.einsum("...ij,...j->...i", T[..., :3, :3], x) + T[..., :3, 3]
    np.testing.assert_allclose(q.act_point(x), ref, atol=1e-12)


def test_product_with_negative_scalar_part(rng):
    """spatialmath's bug (STYLE.md): wrong products whenever the real product has w < 0."""
    T1 = np.eye(4)
    T1[:3, :3] = axis_angle_matrix(np.array([0, 0, 1.0]), np.array(2.5))
    T1[:3, 3] = [1, 2, 3]
    T2 = np.eye(4)
    T2[:3, :3] = axis_angle_matrix(np.array([0.1, 0, 1.0]), np.array(2.0))
    T2[:3, 3] = [-1, 0.5, 2]
    q = DualQuaternion.from_matrix(T1) * DualQuaternion.from_matrix(T2)
    assert q.real[0] < 0
    np.testing.assert_allclose(q.matrix(), T1 @ T2, atol=EXACT)


def test_line_action_is_delta(rng):
    q = poses((20,), 3)
    line = DualVector.line_through(rng.normal(size=(20, 3)), rng.normal(size=(20, 3)))
    out = q.act_line(line)
    ref = q.tensor() @ line
    np.testing.assert_allclose(out.real, ref.real, atol=EXACT)
    np.testing.assert_allclose(out.dual, ref.dual, atol=EXACT)
    # the image of a line through x with direction d is the line through T x with direction R d
    T = q.matrix()
    p = line.foot_point()
    p2 = np.einsum("...ij,...j->...i", T[..., :3, :3], p) + T[..., :3, 3]
    d2 = np.einsum("...ij,...j->...i", T[..., :3, :3], line.direction())
    expect = DualVector.line_through(p2, d2)
    np.testing.assert_allclose(out.real, expect.real, atol=1e-12)
    np.testing.assert_allclose(out.dual, expect.dual, atol=1e-12)
    back = q.act_inverse_line(out)
    np.testing.assert_allclose(back.dual, line.dual, atol=1e-12)


def test_log_exp_edge_cases(rng):
    T = edge_case_homogeneous(rng)
    q = DualQuaternion.from_matrix(T)
    alpha = q.euler_vector()
    assert np.isfinite(alpha.real).all() and np.isfinite(alpha.dual).all()
    assert (np.linalg.norm(alpha.real, axis=-1) <= np.pi + 1e-15).all()
    back = DualQuaternion.from_euler_vector(alpha)
    assert scale_relative_error(back.matrix(), T) <= PINOCCHIO
    R = DualTensor.exp(alpha)
    assert scale_relative_error(matrix_from_dual_tensor(R), T) <= PINOCCHIO


def test_exp_small_angles_keep_full_translation():
    """jaxlie's bug (STYLE.md): SE3.exp misses ½θ|ρ| of translation below its Taylor switch."""
    for theta in (1e-12, 1e-9, 1e-6, 1e-4):
        w = np.array([theta, 0.0, 0.0])
        rho = np.array([0.0, 1.0, 0.0])
        q = DualQuaternion.from_euler_vector(DualVector(w, rho))
        # exact: p = J_l(w) rho, J_l = I + (1-cos)/θ² w~ + (θ - sin)/θ³ w~²
        c1 = 0.5 - theta**2 / 24
        p_ref = rho + c1 * np.cross(w, rho) + (1 / 6 - theta**2 / 120) * np.cross(w, np.cross(w, rho))
        np.testing.assert_allclose(q.translation(), p_ref, rtol=0, atol=1e-16)


def test_log_keeps_tiny_rotations():
    """DQ Robotics' bug (STYLE.md): its log drops rotations below 1e-8 rad."""
    for theta in (1e-15, 1e-12, 1e-9):
        T = np.eye(4)
        T[:3, :3] = axis_angle_matrix(np.array([0.0, 0.0, 1.0]), np.array(theta))
        alpha = DualQuaternion.from_matrix(T).euler_vector()
        assert alpha.real[2] == pytest.approx(theta, rel=1e-12)


def test_pure_translation_is_exact():
    q = DualQuaternion.from_rotation_translation([1.0, 0, 0, 0], [1.0, -2.0, 3.0])
    alpha = q.euler_vector()
    np.testing.assert_array_equal(alpha.real, 0)
    np.testing.assert_allclose(alpha.dual, [1.0, -2.0, 3.0], rtol=0, atol=0)
    angle, axis = q.natural_invariants()
    assert angle.real == 0 and angle.dual == pytest.approx(np.sqrt(14))
    np.testing.assert_allclose(axis.real, np.array([1.0, -2.0, 3.0]) / np.sqrt(14))


def test_natural_invariants_reconstruct_and_match_definitions(rng):
    T = np.concatenate([random_homogeneous(rng, (200,)), edge_case_homogeneous(rng)])
    q = DualQuaternion.from_matrix(T)
    angle, axis = natural_invariants(q)
    # Eq. (17) rebuilt in dual trigonometry gives back the tensor
    R = dual_tensor_from_natural_invariants(angle, axis)
    assert scale_relative_error(matrix_from_dual_tensor(R), T) <= 1e-9  # u⁰ ~ 1/α near 0
    big = angle.real > 1e-3
    assert scale_relative_error(matrix_from_dual_tensor(R[big]), T[big]) <= PINOCCHIO
    # the axis is a unit line, the angle in [0, π], the pitch distance d = p·u
    np.testing.assert_allclose(np.linalg.norm(axis.real, axis=-1), 1.0, atol=EXACT)
    u_dot_u0 = np.einsum("...i,...i", axis.real, axis.dual)
    assert (np.abs(u_dot_u0) <= EXACT * np.maximum(1, np.linalg.norm(axis.dual, axis=-1))).all()
    assert ((angle.real >= 0) & (angle.real <= np.pi)).all()
    np.testing.assert_allclose(angle.dual, np.einsum("...i,...i", T[:, :3, 3], axis.real), atol=1e-9)
    # trace Q = 1 + 2 cos α (Theorem 3)
    np.testing.assert_allclose(np.trace(T[:, :3, :3], axis1=1, axis2=2), 1 + 2 * np.cos(angle.real), atol=1e-12)


def test_half_turn_and_identity_invariants():
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])  # trace Q = −1
    T[:3, 3] = [2.0, 1.0, 0.0]
    angle, axis = natural_invariants(DualQuaternion.from_matrix(T))
    assert angle.real == pytest.approx(np.pi)
    np.testing.assert_allclose(np.abs(axis.real), [1.0, 0, 0])
    assert abs(angle.dual) == pytest.approx(2.0)
    angle0, axis0 = natural_invariants(DualQuaternion.identity())
    assert angle0.real == 0 and angle0.dual == 0
    np.testing.assert_allclose(axis0.real, [0, 0, 1.0])


def test_sclerp_is_a_screw_motion(rng):
    q0, q1 = poses((30,), 7), poses((30,), 8)
    assert_same_pose(sclerp(q0, q1, 0.0), q0, EXACT)
    assert_same_pose(sclerp(q0, q1, 1.0), q1, 1e-12)
    # half way twice is all the way: (q0* q(½))² = q0* q1
    half = sclerp(q0, q1, 0.5)
    d = q0.quaternion_conjugate() * half
    assert_same_pose(q0 * d * d, q1, 1e-12)


def test_unit_checks_and_normalize(rng):
    q = poses((5,), 1)
    bad = DualQuaternion(q.real * 1.1, q.dual + 0.3 * q.real)
    assert not bad.is_unit().any()
    fixed = bad.normalize()
    assert (fixed.unit_defect() <= 1e-15).all()
    with pytest.raises(ValueError, match=r"unit dual quaternion.*defect.*normalize"):
        bad.require_unit("q")
    with pytest.raises(ValueError, match="rotation matrix"):
        DualQuaternion.from_rotation_translation(np.diag([1.0, 1.0, 2.0]), np.zeros(3))
    with pytest.raises(ValueError, match="unit quaternion"):
        DualQuaternion.from_rotation_translation([2.0, 0, 0, 0], np.zeros(3))
    with pytest.raises(ValueError, match="orthogonal dual tensor"):
        dual_quaternion_from_dual_tensor(DualTensor(np.eye(3) * 2))
    with pytest.raises(ValueError, match="homogeneous"):
        DualQuaternion.from_matrix(np.ones((4, 4)))
    with pytest.raises(ZeroDivisionError):
        DualQuaternion(np.zeros(4), np.ones(4)).inverse()


def test_conjugates():
    q = DualQuaternion(np.array([1.0, 2, 3, 4]), np.array([5.0, 6, 7, 8]))
    np.testing.assert_array_equal(q.quaternion_conjugate().dual, [5, -6, -7, -8])
    np.testing.assert_array_equal(q.dual_conjugate().dual, [-5, -6, -7, -8])
    np.testing.assert_array_equal(q.combined_conjugate().dual, [-5, 6, 7, 8])
    n2 = q.squared_norm()
    prod = q * q.quaternion_conjugate()
    np.testing.assert_allclose(prod.real, [n2.real, 0, 0, 0])
    np.testing.assert_allclose(prod.dual, [n2.dual, 0, 0, 0])


def test_shepperd_rotation_recovery_near_half_turns(rng):
    for delta in (0.0, 1e-12, 1e-8, 1e-4):
        axes = rng.normal(size=(50, 3))
        R = axis_angle_matrix(axes, np.full(50, np.pi - delta))
        q = DualQuaternion.from_rotation_translation(R, np.zeros((50, 3)))
        np.testing.assert_allclose(rotation_matrices_from_wxyz(q.real), R, atol=2e-15 * 8)
