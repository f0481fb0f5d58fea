"""Bridge conversions against Pinocchio on 10⁴ random poses and twists plus edge cases."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import edge_case_homogeneous, random_homogeneous, scale_relative_error
from tolerances import EXACT, PINOCCHIO

from dualkin import DualQuaternion, DualTensor
from dualkin.bridge import (
    action_from_dual_tensor,
    dual_action_from_dual_tensor,
    dual_quaternion_from_se3,
    dual_quaternion_from_xyzquat,
    dual_tensor_from_action,
    dual_tensor_from_se3,
    dual_vector_from_force,
    dual_vector_from_motion,
    force_from_dual_vector,
    motion_from_dual_vector,
    se3_from_dual_quaternion,
    se3_from_dual_tensor,
    xyzquat_from_dual_quaternion,
)

N = 10_000


@pytest.fixture(scope="module")
def cases():
    """10⁴ random poses + the curated edge cases, as arrays and as pin.SE3 (first 300)."""
    rng = np.random.default_rng(7)
    T = np.concatenate([random_homogeneous(rng, (N,)), edge_case_homogeneous(rng)])
    T2 = np.concatenate([random_homogeneous(rng, (N,)), edge_case_homogeneous(rng)[::-1]])
    motions = rng.normal(size=(len(T), 6)) * 3
    return T, T2, motions


def pin_list(T):
    return [pin.SE3(t) for t in T]


def test_composition_and_inverse_match_pinocchio(cases):
    T, T2, _ = cases
    q1, q2 = dual_quaternion_from_se3(T), dual_quaternion_from_se3(T2)
    ref = np.stack([(a * b).homogeneous for a, b in zip(pin_list(T), pin_list(T2))])
    assert scale_relative_error((q1 * q2).matrix(), ref) <= PINOCCHIO
    ref_inv = np.stack([a.inverse().homogeneous for a in pin_list(T)])
    assert scale_relative_error(q1.inverse().matrix(), ref_inv) <= PINOCCHIO
    R1, R2 = dual_tensor_from_se3(T), dual_tensor_from_se3(T2)
    assert scale_relative_error(se3_from_dual_tensor(R1 @ R2), ref) <= PINOCCHIO
    assert scale_relative_error(se3_from_dual_tensor(R1.T), ref_inv) <= PINOCCHIO


def test_quaternion_convention_matches_pinocchio(cases):
    T, _, _ = cases
    q = dual_quaternion_from_se3(T)
    ref = np.stack([pin.Quaternion(t[:3, :3]).coeffs() for t in T])  # x, y, z, w
    ref_wxyz = np.concatenate([ref[:, 3:], ref[:, :3]], 1)
    sign = np.where(np.sum(ref_wxyz * q.real, 1) < 0, -1.0, 1.0)[:, None]
    assert np.max(np.abs(q.real - sign * ref_wxyz)) <= PINOCCHIO
    assert (q.real[:, 0] >= 0).all()
    # XYZQUAT
    xyzquat = np.stack([pin.SE3ToXYZQUAT(pin.SE3(t)) for t in T[:500]])
    back = dual_quaternion_from_xyzquat(xyzquat)
    assert scale_relative_error(back.matrix(), T[:500]) <= PINOCCHIO
    mine = xyzquat_from_dual_quaternion(q[:500])
    assert scale_relative_error(pin_xyzquat_to_h(mine), T[:500]) <= PINOCCHIO


def pin_xyzquat_to_h(x):
    return np.stack([pin.XYZQUATToSE3(v).homogeneous for v in x])


def test_delta_is_action_matrix(cases):
    T, _, _ = cases
    R = dual_tensor_from_dual_quaternion_of(T)
    ref = np.stack([M.action for M in pin_list(T)])
    assert scale_relative_error(action_from_dual_tensor(R), ref) <= PINOCCHIO
    ref_dual = np.stack([M.dualAction for M in pin_list(T[:500])])
    assert scale_relative_error(dual_action_from_dual_tensor(R[:500]), ref_dual) <= PINOCCHIO
    back = dual_tensor_from_action(ref[:500])
    assert scale_relative_error(back.dual, R.dual[:500]) <= PINOCCHIO


def dual_tensor_from_dual_quaternion_of(T):
    return dual_quaternion_from_se3(T).tensor()


def test_act_on_motions_and_forces(cases):
    T, _, m = cases
    q = dual_quaternion_from_se3(T)
    R = q.tensor()
    x = dual_vector_from_motion(m)
    f = dual_vector_from_force(m)
    Ms = pin_list(T)
    ref_m = np.stack([M.act(pin.Motion(v)).vector for M, v in zip(Ms, m)])
    ref_mi = np.stack([M.actInv(pin.Motion(v)).vector for M, v in zip(Ms, m)])
    ref_f = np.stack([M.act(pin.Force(v)).vector for M, v in zip(Ms, m)])
    ref_fi = np.stack([M.actInv(pin.Force(v)).vector for M, v in zip(Ms, m)])
    assert scale_relative_error(motion_from_dual_vector(R @ x), ref_m) <= PINOCCHIO
    assert scale_relative_error(motion_from_dual_vector(q.act_line(x)), ref_m) <= PINOCCHIO
    assert scale_relative_error(motion_from_dual_vector(R.T @ x), ref_mi) <= PINOCCHIO
    assert scale_relative_error(force_from_dual_vector(R @ f), ref_f) <= PINOCCHIO
    assert scale_relative_error(force_from_dual_vector(q.act_inverse_line(f)), ref_fi) <= PINOCCHIO


def test_exp6_log6(cases):
    T, _, m = cases
    # exp: dual Euler vector ω + εv ↔ Motion(v, ω)
    alpha = dual_vector_from_motion(m)
    ref = np.stack([pin.exp6(pin.Motion(v)).homogeneous for v in m])
    assert scale_relative_error(DualQuaternion.from_euler_vector(alpha).matrix(), ref) <= PINOCCHIO
    assert scale_relative_error(se3_from_dual_tensor(DualTensor.exp(alpha)), ref) <= PINOCCHIO
    # log: direct comparison where pin.log6 itself is accurate. Near the half-turn its own
    # round trip exp6(log6(M)) misses M by up to ~1e-11 (measured 7.8e-12 at π − 0.004),
    # and the axis sign is ambiguous at π, so there Pinocchio's exp6 is the judge.
    q = dual_quaternion_from_se3(T)
    mine = motion_from_dual_vector(q.euler_vector())
    ref_log = np.stack([pin.log6(M).vector for M in pin_list(T)])
    angle = np.linalg.norm(ref_log[:, 3:], axis=1)
    ok = angle < np.pi - 0.03
    assert scale_relative_error(mine[ok], ref_log[ok]) <= PINOCCHIO
    back = np.stack([pin.exp6(pin.Motion(v)).homogeneous for v in mine])
    assert scale_relative_error(back, T) <= EXACT
    near_pi = ~ok
    pin_back = np.stack([pin.exp6(pin.Motion(v)).homogeneous for v in ref_log[near_pi]])
    assert scale_relative_error(back[near_pi], T[near_pi]) <= scale_relative_error(
        pin_back, T[near_pi]
    )


def test_single_objects_round_trip():
    M = pin.SE3.Random()
    q = dual_quaternion_from_se3(M)
    assert q.batch_shape == ()
    back = se3_from_dual_quaternion(q)
    assert isinstance(back, pin.SE3)
    assert np.max(np.abs(back.homogeneous - M.homogeneous)) <= EXACT
    back_t = se3_from_dual_tensor(dual_tensor_from_se3(M))
    assert isinstance(back_t, pin.SE3) and back_t.isApprox(M, 1e-14)
    mo = pin.Motion.Random()
    x = dual_vector_from_motion(mo)
    np.testing.assert_array_equal(x.real, mo.angular)
    np.testing.assert_array_equal(x.dual, mo.linear)
    assert isinstance(motion_from_dual_vector(x), pin.Motion)
    fo = pin.Force.Random()
    assert isinstance(force_from_dual_vector(dual_vector_from_force(fo)), pin.Force)


def test_batched_equals_loop(rng):
    T = random_homogeneous(rng, (3, 1, 2))
    q = dual_quaternion_from_se3(T)
    assert q.batch_shape == (3, 1, 2)
    for idx in np.ndindex(3, 1, 2):
        single = dual_quaternion_from_se3(pin.SE3(T[idx]))
        np.testing.assert_array_equal(q[idx].real, single.real)
        np.testing.assert_array_equal(q[idx].dual, single.dual)
    out = se3_from_dual_quaternion(q)
    assert out.shape == (3, 1, 2, 4, 4)


def test_bad_input():
    with pytest.raises(ValueError, match=r"M must have shape \(\*batch, 4, 4\), got shape \(3, 3\)"):
        dual_quaternion_from_se3(np.eye(3))
    T = np.eye(4)
    T[0, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        dual_quaternion_from_se3(T)
    T = np.eye(4)
    T[:3, :3] *= 1.01
    with pytest.raises(ValueError, match="rotation matrix"):
        dual_tensor_from_se3(T)
    q = DualQuaternion(np.array([1.0, 0.1, 0, 0]), np.zeros(4))
    with pytest.raises(ValueError, match=r"unit dual quaternion.*normalize\(\)"):
        se3_from_dual_quaternion(q)
    with pytest.raises(ValueError, match=r"motion must have shape \(\*batch, 6\)"):
        dual_vector_from_motion(np.zeros(5))
    with pytest.raises(TypeError, match="batch"):
        dual_quaternion_from_se3([pin.SE3.Identity()])
    with pytest.raises(ValueError, match="block"):
        dual_tensor_from_action(np.ones((6, 6)))
