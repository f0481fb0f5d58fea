"""Dual twists (Eq. 66–76), their Pinocchio correspondence (WORLD, LOCAL,
LOCAL_WORLD_ALIGNED) and the natural-invariant rates (Eq. 77–80).

Truths: Pinocchio placements and velocities (forward kinematics of exp6 products and of a
robot), Richardson differences of poses, and exact pose-rate identities.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import BATCH_SHAPES
from helpers import random_homogeneous
from test_kinematics_support import dv, fd_spatial_twist, richardson, six
from tolerances import EXACT, FINITE_DIFFERENCE, PINOCCHIO

from dualkin import DualNumber, DualQuaternion, DualTensor, DualVector
from dualkin.bridge import dual_quaternion_from_se3, dual_tensor_from_se3
from dualkin.bridge.twists import (
    body_twist_from_motion,
    motion_from_body_twist,
    motion_from_spatial_twist,
    motion_from_twist,
    reference_frame,
    spatial_twist_from_motion,
    twist_from_motion,
)
from dualkin.kinematics import (
    body_from_spatial,
    body_twist,
    natural_invariant_rates,
    pose_rate,
    spatial_from_body,
    spatial_twist,
    twist,
    twist_from_natural_invariant_rates,
)
from dualkin.quaternion import (
    dual_tensor_from_dual_quaternion,
    dual_tensor_from_natural_invariants,
    natural_invariants,
)


def _motions(rng, k):
    return [pin.Motion(rng.normal(size=3), rng.normal(size=3)) for _ in range(k)]


def _trajectory(A, B, M0):
    """M(t) = exp6(tA) M0 exp6(tB) with WORLD velocity A + (exp6(tA) M0).act(B) (Pinocchio)."""

    def M(t):
        return pin.exp6(t * A) * M0 * pin.exp6(t * B)

    def world(t):
        return A + (pin.exp6(t * A) * M0).act(B)

    return M, world


def test_twists_of_a_pose_and_its_rate_match_pinocchio(rng):
    """vect(Ṙ Rᵀ) and 2 q̂̇ q̂* are the WORLD velocity; vect(RᵀṘ) and 2 q̂* q̂̇ the LOCAL one
    (rates by Richardson differences of Pinocchio placements)."""
    for _ in range(5):
        A, B = _motions(rng, 2)
        M0 = pin.SE3.Random()
        M, world = _trajectory(A, B, M0)
        t = rng.uniform(-1, 1)
        Mt = M(t)
        local = Mt.actInv(world(t))
        q = dual_quaternion_from_se3(Mt)

        def dq(s, t=t, q=q, M=M):
            p = dual_quaternion_from_se3(M(t + s))
            sgn = np.sign(np.dot(p.real, q.real))  # same sheet of the double cover
            return np.concatenate([p.real, p.dual]) * sgn

        d = richardson(dq, 1e-3)
        qd = DualQuaternion(d[:4], d[4:])
        R = dual_tensor_from_se3(Mt)
        Rd_arr = richardson(
            lambda s, t=t, M=M: np.concatenate(
                [dual_tensor_from_se3(M(t + s)).real.ravel(), dual_tensor_from_se3(M(t + s)).dual.ravel()]
            ),
            1e-3,
        )
        Rd = DualTensor(Rd_arr[:9].reshape(3, 3), Rd_arr[9:].reshape(3, 3))
        for pose, rate in ((q, qd), (R, Rd)):
            assert np.max(np.abs(six(spatial_twist(pose, rate)) - world(t).vector)) <= FINITE_DIFFERENCE
            assert np.max(np.abs(six(body_twist(pose, rate)) - local.vector)) <= FINITE_DIFFERENCE
            assert np.max(np.abs(six(twist(pose, rate, "body")) - local.vector)) <= FINITE_DIFFERENCE


@pytest.mark.parametrize("shape", BATCH_SHAPES)
def test_pose_rate_and_twist_are_inverse(shape, rng):
    q = DualQuaternion.from_matrix(random_homogeneous(rng, shape))
    R = dual_tensor_from_dual_quaternion(q)
    w = dv(rng.normal(size=shape + (3,)), rng.normal(size=shape + (3,)))
    for frame in ("spatial", "body"):
        for pose in (q, R):
            back = twist(pose, pose_rate(pose, w, frame), frame)
            assert np.max(np.abs(back.real - w.real), initial=0) <= EXACT * 10
            assert np.max(np.abs(back.dual - w.dual), initial=0) <= EXACT * 100
    body = body_from_spatial(q, w)
    back = spatial_from_body(R, body)
    assert np.max(np.abs(back.dual - w.dual), initial=0) <= EXACT * 100


def test_bridge_conversions_match_pinocchio_act(rng):
    """WORLD = M.act(LOCAL); LOCAL_WORLD_ALIGNED = (ṗ, ω) = (Q v_l, Q ω_l); single and batched."""
    for _ in range(20):
        M = pin.SE3.Random()
        local = pin.Motion.Random()
        world = M.act(local)
        lwa = pin.Motion(M.rotation @ local.linear, M.rotation @ local.angular)
        expect_s = world.vector
        expect_b = local.vector
        for ref, m in ((pin.WORLD, world), (pin.LOCAL, local), (pin.LOCAL_WORLD_ALIGNED, lwa)):
            s = spatial_twist_from_motion(m, ref, M)
            b = body_twist_from_motion(m, ref, M)
            assert np.max(np.abs(six(s) - expect_s)) <= PINOCCHIO
            assert np.max(np.abs(six(b) - expect_b)) <= PINOCCHIO
            out = motion_from_spatial_twist(s, ref, M)
            assert isinstance(out, pin.Motion) and np.max(np.abs(out.vector - m.vector)) <= PINOCCHIO
            out = motion_from_body_twist(b, ref, M)
            assert np.max(np.abs(out.vector - m.vector)) <= PINOCCHIO
    # batched arrays, placements as (…, 4, 4), DualQuaternion and DualTensor
    T = random_homogeneous(rng, (3, 1, 2))
    local = rng.normal(size=(3, 1, 2, 6))
    world = np.stack([pin.SE3(T[i, 0, j]).act(pin.Motion(local[i, 0, j])).vector
                      for i in range(3) for j in range(2)]).reshape(3, 1, 2, 6)  # fmt: skip
    for placement in (T, DualQuaternion.from_matrix(T), dual_tensor_from_dual_quaternion(DualQuaternion.from_matrix(T))):
        s = spatial_twist_from_motion(local, "local", placement)
        assert np.max(np.abs(six(s) - world)) <= PINOCCHIO
        back = motion_from_twist(s, "local", "spatial", placement)
        assert isinstance(back, np.ndarray) and np.max(np.abs(back - local)) <= PINOCCHIO
    assert np.max(np.abs(six(twist_from_motion(world, "world", "body", T)) - local)) <= PINOCCHIO


def test_local_world_aligned_is_not_a_dual_twist():
    """Reading (ṗ, ω) as a dual twist misses ω×p in the linear part (docs/maths.md §2)."""
    M = pin.SE3(pin.exp3(np.array([0.3, -0.2, 0.5])), np.array([1.0, 2.0, -1.0]))
    local = pin.Motion(np.array([0.1, 0.2, 0.3]), np.array([0.0, 0.0, 1.0]))
    lwa = pin.Motion(M.rotation @ local.linear, M.rotation @ local.angular)
    naive = spatial_twist_from_motion(lwa, pin.WORLD)
    right = spatial_twist_from_motion(lwa, pin.LOCAL_WORLD_ALIGNED, M)
    gap = np.cross(M.translation, lwa.angular)  # ṗ − (ṗ − ω×p) = ω×p = −p×ω
    np.testing.assert_allclose(naive.dual - right.dual, -gap, atol=PINOCCHIO)
    assert np.linalg.norm(gap) > 0.5


def test_bridge_bad_input():
    M = pin.SE3.Random()
    m = pin.Motion.Random()
    with pytest.raises(ValueError, match="placement is required"):
        spatial_twist_from_motion(m, pin.LOCAL)
    with pytest.raises(ValueError, match="reference must be"):
        reference_frame("global")
    with pytest.raises(ValueError, match="must have shape"):
        spatial_twist_from_motion(np.zeros(5), pin.WORLD)
    with pytest.raises(TypeError, match="must be a DualVector"):
        motion_from_spatial_twist(np.zeros(6), pin.WORLD)
    with pytest.raises(ValueError, match="frame must be"):
        twist_from_motion(m, pin.WORLD, "inertial", M)
    assert reference_frame("LOCAL_WORLD_ALIGNED") == pin.LOCAL_WORLD_ALIGNED


def test_twists_bad_input():
    q = DualQuaternion.identity()
    with pytest.raises(TypeError, match="rate must be a DualQuaternion"):
        spatial_twist(q, DualTensor.identity())
    with pytest.raises(TypeError, match="pose must be"):
        body_twist(np.eye(4), np.eye(4))
    with pytest.raises(ValueError, match="frame must be"):
        pose_rate(q, DualVector.zeros(), "world")
    with pytest.raises(TypeError, match="twist must be a DualVector"):
        pose_rate(q, np.zeros(6))


# --- natural invariants (Eq. 77–80) -------------------------------------------------------------
def _invariant_path(t):
    """A smooth path of dual angles α(t) + εd(t) and unit dual axes u(t) + εu⁰(t)."""
    angle = DualNumber(0.7 + 1.3 * t, 0.4 - 0.8 * t)
    w = DualVector(np.array([1.0, 0.5 * t, t * t - 0.2]), np.array([0.2 * t, -1.0, 0.5 + t]))
    return angle, w.unit()[1]


def _path_derivatives(t):
    """(spatial twist, body twist, [α̇, ḋ], [u̇; u̇⁰]) of the path at t, by differences."""

    def pose(s):
        return dual_tensor_from_natural_invariants(*_invariant_path(t + s))

    def angle(s):
        a = _invariant_path(t + s)[0]
        return np.array([a.real, a.dual])

    def axis(s):
        u = _invariant_path(t + s)[1]
        return np.concatenate([u.real, u.dual])

    return (
        fd_spatial_twist(pose, 1e-3, "spatial"),
        fd_spatial_twist(pose, 1e-3, "body"),
        richardson(angle, 1e-3),
        richardson(axis, 1e-3),
    )


def test_natural_invariant_rates_against_differences():
    """(79)/(80) from finite-difference α̇, u̇ give the twists of R(t) = exp(α ũ); (77)/(78)
    recover α̇, u̇ from those twists."""
    for t in (-0.3, 0.1, 0.6):
        angle, axis = _invariant_path(t)
        spatial, body, a_rate, u_rate = _path_derivatives(t)
        ad = DualNumber(a_rate[0], a_rate[1])
        ud = DualVector(u_rate[:3], u_rate[3:])
        w = twist_from_natural_invariant_rates(angle, axis, ad, ud, "spatial")
        wb = twist_from_natural_invariant_rates(angle, axis, ad, ud, "body")
        assert np.max(np.abs(six(w) - spatial)) <= FINITE_DIFFERENCE
        assert np.max(np.abs(six(wb) - body)) <= FINITE_DIFFERENCE
        for frame, tw in (("spatial", spatial), ("body", body)):
            r, ur = natural_invariant_rates(angle, axis, DualVector(tw[3:], tw[:3]), frame)
            assert abs(r.real - ad.real) + abs(r.dual - ad.dual) <= FINITE_DIFFERENCE
            assert np.max(np.abs(np.concatenate([ur.real, ur.dual]) - u_rate)) <= FINITE_DIFFERENCE


def test_natural_invariant_rates_of_a_pose(rng):
    """With the invariants of a pose (Theorems 3–4) the round trip (77)/(78) ∘ (79)/(80) is exact."""
    q = DualQuaternion.from_matrix(random_homogeneous(rng, (10,)))
    angle, axis = natural_invariants(q)
    w = dv(rng.normal(size=(10, 3)), rng.normal(size=(10, 3)))
    for frame in ("spatial", "body"):
        r, ur = natural_invariant_rates(angle, axis, w, frame)
        back = twist_from_natural_invariant_rates(angle, axis, r, ur, frame)
        assert np.max(np.abs(back.real - w.real)) <= 1e-10
        assert np.max(np.abs(back.dual - w.dual)) <= 1e-9


def test_natural_invariant_rates_are_singular_without_an_axis():
    axis = DualVector(np.array([0.0, 0.0, 1.0]), np.zeros(3))
    with pytest.raises(ValueError, match="singular at Re α = 2kπ"):
        natural_invariant_rates(DualNumber(0.0, 1.0), axis, DualVector.zeros())
    with pytest.raises(ValueError, match="singular at Re α = 2kπ"):
        natural_invariant_rates(DualNumber(2 * np.pi, 0.0), axis, DualVector.zeros())
    with pytest.raises(TypeError, match="angle must be a DualNumber"):
        natural_invariant_rates(1.0, axis, DualVector.zeros())
