"""dualkin.ik.solve (issue 17): judged by Pinocchio's FK, finite differences and pin.integrate."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
from helpers import richardson_derivative, scale_relative_error
from tolerances import (
    IK_ERROR_AGREEMENT,
    IK_FLIP_ROTATION,
    IK_INTEGRATE,
    IK_JACOBIAN_FD,
    IK_POSE,
    IK_STEP_KERNEL,
    IK_TEST_SUCCESS,
)

import dualkin.robots
from dualkin.bridge import DualModel
from dualkin.ik import IKResult, solve
from dualkin.ik import residual as ikres
from dualkin.ik.configuration import ConfigurationSpace
from dualkin.quaternion import DualQuaternion

ROBOTS = {"panda": "panda_hand_tcp", "ur5": "tool0", "talos_arm": None}
_CACHE: dict = {}


def setup(name):
    """(robot, dm, frame name) of a robot, loaded once per session."""
    if name not in _CACHE:
        robot = dualkin.robots.load(name, geometry=False)
        frame = ROBOTS.get(name) or robot.end_effector
        _CACHE[name] = (robot, DualModel(robot.model, name), frame)
    return _CACHE[name]


def targets_of(dm, frame, q):
    """Homogeneous matrices (N, 4, 4) of the frame at q, by the dual FK."""
    return dm.forward_kinematics(q).frame_placement(frame).homogeneous().copy()


def pinocchio_errors(model, frame, H, q):
    """(position error, rotation angle) (N,) of q against targets H by Pinocchio's FK."""
    data = model.createData()
    fid = model.getFrameId(frame)
    pos, ang = np.empty(len(q)), np.empty(len(q))
    for i in range(len(q)):
        pin.framesForwardKinematics(model, data, q[i])
        M, T = data.oMf[fid], pin.SE3(H[i])
        pos[i] = np.linalg.norm(M.translation - T.translation)
        ang[i] = np.linalg.norm(pin.log3(T.rotation.T @ M.rotation))
    return pos, ang


def within_limits(model, q):
    lo, hi = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    return np.all((q >= lo) & (q <= hi), axis=1)


# --- configuration space ------------------------------------------------------------------------
def test_integrate_matches_pin_integrate_on_every_joint_kind(rng):
    robot = dualkin.robots.load("all_joints", geometry=False)
    model = robot.model
    cs = ConfigurationSpace(DualModel(model))
    q = dualkin.robots.random_configurations(model, 12, rng=rng)
    dq = rng.normal(size=(12, model.nv))
    out = cs.integrate(q, dq)
    data, ref_data = model.createData(), model.createData()
    worst = 0.0
    for i in range(12):
        ref = pin.integrate(model, q[i], dq[i])
        worst = max(worst, float(np.abs(pin.difference(model, ref, out[i])).max()))
        pin.forwardKinematics(model, data, out[i])
        pin.forwardKinematics(model, ref_data, ref)
        for j in range(model.njoints):
            worst = max(worst, float(np.abs(data.oMi[j].homogeneous
                                            - ref_data.oMi[j].homogeneous).max()))
    assert worst <= IK_INTEGRATE


def test_restart_seeds_are_within_limits():
    robot, dm, _ = setup("talos_arm")
    cs = ConfigurationSpace(dm)
    failed = dualkin.robots.random_configurations(robot.model, 500, rng=3)
    new = cs.restart(failed, np.random.default_rng(4))
    assert within_limits(robot.model, new).all() and not np.array_equal(new, failed)
    span = cs.upper_q - cs.lower_q  # they cover the ranges, not a part of them
    assert np.all(new.max(axis=0) - new.min(axis=0) >= 0.9 * span)


def test_bounce_moves_only_the_coordinates_at_their_limits():
    robot, dm, _ = setup("panda")
    cs = ConfigurationSpace(dm)
    q = dualkin.robots.random_configurations(robot.model, 4, rng=5)
    q[0, 3], q[1, 5] = cs.lower_q[3], cs.upper_q[5]
    assert np.array_equal(np.flatnonzero(cs.at_bounds(q).any(axis=1)), [0, 1])
    out = cs.bounce(q, 0.75)
    span = cs.upper_q - cs.lower_q
    assert out[0, 3] == pytest.approx(cs.lower_q[3] + 0.75 * span[3])
    assert out[1, 5] == pytest.approx(cs.upper_q[5] - 0.75 * span[5])
    moved = out != q
    assert moved.sum() == 2 and within_limits(robot.model, out).all()


def test_flips_keep_the_orientation_by_pinocchio():
    from dualkin.ik.flips import apply_move, flipped, orientation_moves

    robot, dm, frame = setup("ur5")
    model = robot.model
    moves = orientation_moves(dm, dm.frame_id(frame),
                              dualkin.robots.random_configurations(model, 8, rng=1))
    # the wrist flip (q₄ + π, −q₅, q₆ + π) and the shoulder flip (q₁ + π, −q₂, −q₃, −q₄,
    # q₅ + π) are among them (op codes: 1 −q, 2 q + π)
    ops = [m[1] for m in moves]
    assert (0, 0, 0, 2, 1, 2) in ops and (2, 1, 1, 1, 2, 0) in ops
    q = dualkin.robots.random_configurations(model, 10, rng=2)
    data, fid = model.createData(), model.getFrameId(frame)
    for move in moves:  # every move keeps the rotation, by Pinocchio
        qf = apply_move(q, move)
        for i in range(10):
            pin.framesForwardKinematics(model, data, q[i])
            R0 = data.oMf[fid].rotation.copy()
            pin.framesForwardKinematics(model, data, qf[i])
            assert np.abs(data.oMf[fid].rotation - R0).max() <= IK_FLIP_ROTATION
    # and a pattern that is not a flip is not listed: −q₁ alone turns the tool
    assert (1, 0, 0, 0, 0, 0) not in ops
    panda, dm_p, frame_p = setup("panda")
    pq = dualkin.robots.random_configurations(panda.model, 50, rng=3)
    mp = orientation_moves(dm_p, dm_p.frame_id(frame_p), pq)
    assert len(mp) >= 5  # panda's wrist, elbow and shoulder triples at least
    out, done = flipped(ConfigurationSpace(dm_p), pq, mp, np.zeros(50, dtype=np.int64))
    assert within_limits(panda.model, out).all()  # a flip is taken only within the limits
    assert np.array_equal(out[~done], pq[~done]) and done.any() and not done.all()


def test_step_kernel_matches_the_numpy_step(rng):
    from dualkin.ik.step import bounded_step

    N, m, nv = 400, 6, 7
    A = rng.normal(size=(N, m, nv))
    r = rng.normal(size=(N, m))
    lam = 10.0 ** rng.uniform(-4, -2, N)
    low = np.where(rng.random((N, nv)) < 0.2, 0.0, -rng.uniform(0.0, 1.0, (N, nv)))
    high = np.where(rng.random((N, nv)) < 0.2, 0.0, rng.uniform(0.0, 1.0, (N, nv)))
    high[:, 0] = np.inf  # unbounded coordinates too
    a = bounded_step(A, r, lam, low, high, compiled=False)
    b = bounded_step(A, r, lam, low, high, compiled=True)
    assert scale_relative_error(b, a) <= IK_STEP_KERNEL
    assert np.all((b >= low) & (b <= high))
    # the unconstrained step is the damped least-squares solution itself
    free = bounded_step(A, r, lam, np.full((N, nv), -np.inf), np.full((N, nv), np.inf))
    M = A @ np.swapaxes(A, 1, 2) + lam[:, None, None] * np.eye(m)
    ref = -(np.swapaxes(A, 1, 2) @ np.linalg.solve(M, r[:, :, None]))[:, :, 0]
    assert scale_relative_error(free, ref) <= IK_STEP_KERNEL


# --- the residual's Jacobian ----------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["pose", "position", "orientation"])
@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_residual_jacobian_equals_finite_differences(name, mode, rng):
    robot, dm, frame = setup(name)
    cs = ConfigurationSpace(dm)
    q = dualkin.robots.random_configurations(robot.model, 6, rng=rng)
    H = targets_of(dm, frame, dualkin.robots.random_configurations(robot.model, 6, rng=rng))
    T = DualQuaternion.from_matrix(H)
    n = 3

    def e_at(qq):
        X = dm.forward_kinematics(qq).frame_placement(frame)
        dr, ds = ikres.relative_pose(T.real, T.dual, np.asarray(X.real), np.asarray(X.dual))
        return ikres.mode_residual(ikres.residual(dr, ds, n), dr, ds, n, mode), dr

    res = dm.forward_kinematics(q)
    e, dr = e_at(q)
    full = ikres.residual(*ikres.relative_pose(T.real, T.dual, np.asarray(
        res.frame_placement(frame).real), np.asarray(res.frame_placement(frame).dual)), n)
    J = ikres.residual_jacobian(full, res.frame_jacobian(frame, "local"), n, mode, dr)
    for _ in range(3):
        delta = rng.normal(size=(6, dm.nv))
        fd = richardson_derivative(lambda t, d=delta: e_at(cs.integrate(q, t * d))[0], 0.0, 1e-3)
        assert scale_relative_error(np.einsum("kij,kj->ki", J, delta), fd) <= IK_JACOBIAN_FD


def test_other_half_turn_reads_the_same_pose(rng):
    """At θ = π exactly both axis senses are the pose: cay_{n/2} of either reading gives ±D."""
    from dualkin.cayley.fast import cayley_arrays

    k = 50
    u = rng.normal(size=(k, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    D = DualQuaternion.from_rotation_translation(
        np.concatenate([np.zeros((k, 1)), u], axis=1), rng.normal(size=(k, 3)))
    for n in (2, 3, 5):
        e = ikres.residual(D.real, D.dual, n)
        e2 = ikres.other_half_turn(e)
        assert np.abs(e2[:, 3:] + e[:, 3:]).max() == 0.0  # the opposite axis
        for v in (e, e2):
            r, s = cayley_arrays(v[:, 3:], v[:, :3], n)
            sign = np.sign(np.sum(r * D.real, axis=1))[:, None]
            assert np.abs(r * sign - D.real).max() <= IK_INTEGRATE
            assert np.abs(s * sign - D.dual).max() <= IK_INTEGRATE


# --- convergence --------------------------------------------------------------------------------
@pytest.mark.parametrize("name", list(ROBOTS))
def test_solves_random_targets_judged_by_pinocchio(name):
    robot, dm, frame = setup(name)
    model = robot.model
    N = 40
    H = targets_of(dm, frame, dualkin.robots.random_configurations(model, N, rng=11))
    res = solve(dm, frame, H, seed=12)
    assert isinstance(res, IKResult) and res.q.shape == (N, model.nq)
    pos, ang = pinocchio_errors(model, frame, H, res.q)
    solved = (np.maximum(pos, ang) <= IK_POSE) & within_limits(model, res.q)
    assert np.mean(solved) >= IK_TEST_SUCCESS
    assert np.all(solved[res.success])  # what it calls a success is one by Pinocchio
    assert np.abs(res.error - np.maximum(pos, ang)).max() <= IK_ERROR_AGREEMENT
    assert np.abs(res.position_error - pos).max() <= IK_ERROR_AGREEMENT
    assert np.abs(res.rotation_error - ang).max() <= IK_ERROR_AGREEMENT
    assert within_limits(model, res.q).all()
    assert np.all((res.attempts >= 1) & (res.attempts <= 6))
    assert np.all(res.iterations <= 100 * res.attempts)
    assert np.abs(res.residual[res.success]).max() <= IK_POSE  # |e| ≈ error / 2n at the solution


@pytest.mark.parametrize("mode", ["position", "orientation"])
def test_position_and_orientation_modes(mode):
    robot, dm, frame = setup("panda")
    H = targets_of(dm, frame, dualkin.robots.random_configurations(robot.model, 20, rng=5))
    res = solve(dm, frame, H, mode=mode, seed=6)
    pos, ang = pinocchio_errors(robot.model, frame, H, res.q)
    judged = pos if mode == "position" else ang
    assert np.mean(judged <= IK_POSE) >= IK_TEST_SUCCESS
    assert np.all(judged[res.success] <= IK_POSE)
    assert np.abs(res.error - judged).max() <= IK_ERROR_AGREEMENT


def _half_turn(dm, frame, q0, axis_world, angle):
    """Target = rotation by ``angle`` about a world axis through the origin, times X(q0)."""
    X = dm.forward_kinematics(q0).frame_placement(frame)
    half = 0.5 * angle
    w = 0.0 if angle == np.pi else np.cos(half)  # θ = π exactly: w = 0 exactly
    rot = DualQuaternion(np.array([w, *(np.sin(half) * axis_world)]), np.zeros(4))
    return rot * DualQuaternion(np.asarray(X.real), np.asarray(X.dual))


@pytest.mark.parametrize("angle", [np.pi, np.pi - 1e-9], ids=["pi", "pi-1e-9"])
def test_half_turn_from_the_seed_converges(angle):
    """A target at a relative half-turn from the seed: panda turned about its base axis
    (joint 1, reachable since q₁ + π is within its limits). Exactly at π both senses of the
    axis are tried on the first step."""
    robot, dm, frame = setup("panda")
    model = robot.model
    q0 = dualkin.robots.random_configurations(model, 8, rng=21)
    q0[:, 0] = np.linspace(-2.6, -0.5, 8)  # q₁ + π ∈ [lower, upper]
    T = _half_turn(dm, frame, q0, np.array([0.0, 0.0, 1.0]), angle)
    X0 = dm.forward_kinematics(q0).frame_placement(frame)
    dr, ds = ikres.relative_pose(T.real, T.dual, np.asarray(X0.real), np.asarray(X0.dual))
    _, start = ikres.pose_errors(dr, ds)
    assert np.allclose(start, angle, atol=1e-12, rtol=0)  # the seed is at a half-turn
    assert np.isfinite(ikres.residual(dr, ds, 3)).all()
    res = solve(dm, frame, T, q0, seed=0)
    H = T.matrix()
    pos, ang = pinocchio_errors(model, frame, H, res.q)
    assert res.success.all() and np.all(np.maximum(pos, ang) <= IK_POSE)
    assert within_limits(model, res.q).all()


def test_half_turn_about_the_tool_axis_ur5():
    """ur5: a half-turn about tool0's own z axis (wrist 3, range ±2π) from the seed."""
    robot, dm, frame = setup("ur5")
    q0 = dualkin.robots.random_configurations(robot.model, 8, rng=22)
    q0[:, 5] = np.clip(q0[:, 5], -np.pi, np.pi)
    X = dm.forward_kinematics(q0).frame_placement(frame)
    X = DualQuaternion(np.asarray(X.real), np.asarray(X.dual))
    J = dm.forward_kinematics(q0).frame_jacobian(frame, "local")
    axis = J[:, 3:, 5] / np.linalg.norm(J[:, 3:, 5], axis=1, keepdims=True)
    turn = DualQuaternion(np.concatenate([np.zeros((8, 1)), axis], 1), np.zeros((8, 4)))
    T = X * turn  # angle π exactly relative to the seed
    res = solve(dm, frame, T, q0, restarts=0, seed=0)
    pos, ang = pinocchio_errors(robot.model, frame, T.matrix(), res.q)
    assert res.success.all() and np.all(np.maximum(pos, ang) <= IK_POSE)


def test_unreachable_targets_fail_cleanly():
    robot, dm, frame = setup("panda")
    model = robot.model
    H = targets_of(dm, frame, dualkin.robots.random_configurations(model, 6, rng=31))
    H[:, :3, 3] += np.array([3.0, 0.0, 0.0])  # 3 m beyond a 0.9 m reach
    q0 = dualkin.robots.random_configurations(model, 6, rng=32)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = solve(dm, frame, H, q0, seed=33)
    assert not res.success.any()
    assert np.isfinite(res.q).all() and within_limits(model, res.q).all()
    assert np.isfinite(res.error).all() and np.isfinite(res.residual).all()
    pos, ang = pinocchio_errors(model, frame, H, res.q)
    assert np.abs(res.error - np.maximum(pos, ang)).max() <= IK_ERROR_AGREEMENT
    start_pos, start_ang = pinocchio_errors(model, frame, H, q0)
    assert np.all(pos <= start_pos)  # the best error found, never worse than the seed's
    assert np.all(res.attempts == 6)


def test_continuous_joints_wrap():
    """A chain of unbounded revolute joints (q = (cos θ, sin θ)): solved, q unit pairs."""
    model = pin.Model()
    parent = 0
    for k in range(6):
        joint = pin.JointModelRUBZ() if k % 2 == 0 else pin.JointModelRUBY()
        place = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.3 if k else 0.0]))
        parent = model.addJoint(parent, joint, place, f"j{k}")
    model.addFrame(pin.Frame("tip", parent, pin.SE3(np.eye(3), np.array([0.1, 0.0, 0.2])),
                             pin.FrameType.OP_FRAME))
    dm = DualModel(model, "rub_chain")
    H = targets_of(dm, "tip", dualkin.robots.random_configurations(model, 20, rng=41))
    res = solve(dm, "tip", H, seed=42)
    pos, ang = pinocchio_errors(model, "tip", H, res.q)
    assert np.mean(np.maximum(pos, ang) <= IK_POSE) >= IK_TEST_SUCCESS
    pairs = res.q.reshape(20, 6, 2)
    assert np.abs(np.linalg.norm(pairs, axis=-1) - 1.0).max() <= 1e-14


def test_every_joint_kind_and_a_free_flyer_base():
    """all_joints chains every Pinocchio joint kind (free-flyer, spherical, planar, helical,
    unbounded, mimic, …): solved by the same loop, unit blocks of q unit."""
    robot = dualkin.robots.load("all_joints", geometry=False)
    model = robot.model
    dm = DualModel(model, "all_joints")
    H = targets_of(dm, robot.end_effector, dualkin.robots.random_configurations(model, 20, rng=91))
    res = solve(dm, robot.end_effector, H, seed=92)
    pos, ang = pinocchio_errors(model, robot.end_effector, H, res.q)
    assert np.mean(np.maximum(pos, ang) <= IK_POSE) >= IK_TEST_SUCCESS
    assert within_limits(model, res.q).all()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # unit blocks unit: no NonUnitConfigurationWarning
        dm.forward_kinematics(res.q)


def test_free_flyer_base_fixed_or_free():
    """solo12's foot: with the base fixed the base coordinates stay those of q0 (targets made
    with that base); left free, the base moves."""
    robot = dualkin.robots.load("solo12", geometry=False)
    model = robot.model
    dm = DualModel(model, "solo12")
    frame = robot.end_effector
    qt = dualkin.robots.random_configurations(model, 20, rng=93)
    base = dualkin.robots.random_configurations(model, 1, rng=94)[0, :7]
    qt[:, :7] = base
    H = targets_of(dm, frame, qt)
    q0 = dualkin.robots.random_configurations(model, 20, rng=95)
    q0[:, :7] = base
    fixed = solve(dm, frame, H, q0, free_flyer="fixed", seed=96)
    # the base of q0 (its quaternion normalised, as every q the solver takes), bit for bit
    assert np.array_equal(fixed.q[:, :7], dm.check_configuration(q0)[:, :7])
    pos, ang = pinocchio_errors(model, frame, H, fixed.q)
    assert np.mean(np.maximum(pos, ang) <= IK_POSE) >= IK_TEST_SUCCESS
    assert np.all(np.maximum(pos, ang)[fixed.success] <= IK_POSE)
    free = solve(dm, frame, H, q0, seed=96)
    assert np.abs(free.q[:, :3] - q0[:, :3]).max() > 1e-6
    with pytest.raises(ValueError, match="free_flyer must be"):
        solve(dm, frame, H, free_flyer="locked")


def test_without_joint_limits():
    robot, dm, frame = setup("talos_arm")
    H = targets_of(dm, frame, dualkin.robots.random_configurations(robot.model, 20, rng=95))
    res = solve(dm, frame, H, joint_limits=False, seed=96)
    pos, ang = pinocchio_errors(robot.model, frame, H, res.q)
    assert np.mean(np.maximum(pos, ang) <= IK_POSE) >= IK_TEST_SUCCESS
    assert np.all(np.maximum(pos, ang)[res.success] <= IK_POSE)


def test_two_frames_at_once():
    """panda's hand and elbow (link 4) together: both frames' poses judged by Pinocchio."""
    robot, dm, frame = setup("panda")
    model = robot.model
    frames = [frame, "panda_link4"]
    qt = dualkin.robots.random_configurations(model, 20, rng=97)
    res_fk = dm.forward_kinematics(qt)
    H = np.stack([res_fk.frame_placement(f).homogeneous() for f in frames], axis=1)
    res = solve(dm, frames, H, seed=98, weights=[[3, 3, 3, 1, 1, 1], [1, 1, 1, 1, 1, 1]])
    assert res.residual.shape == (20, 2, 6) and res.position_error.shape == (20, 2)
    assert res.frame == tuple(dm.frame_id(f) for f in frames)
    worst = np.zeros(20)
    for k, f in enumerate(frames):
        pos, ang = pinocchio_errors(model, f, H[:, k], res.q)
        worst = np.maximum(worst, np.maximum(pos, ang))
        assert np.abs(np.maximum(pos, ang) - np.maximum(res.position_error[:, k],
                                                          res.rotation_error[:, k])).max() \
            <= IK_ERROR_AGREEMENT
    assert np.abs(res.error - worst).max() <= IK_ERROR_AGREEMENT
    assert np.mean(worst <= IK_POSE) >= IK_TEST_SUCCESS
    assert np.all(worst[res.success] <= IK_POSE) and within_limits(model, res.q).all()
    one = solve(dm, [frame], H[:, :1], seed=98)  # a list of one frame: the single-frame solve
    ref = solve(dm, frame, H[:, 0], seed=98)
    assert np.array_equal(one.q, ref.q) and one.residual.shape == (20, 1, 6)


# --- inputs -------------------------------------------------------------------------------------
def test_target_forms_agree():
    robot, dm, frame = setup("ur5")
    H = targets_of(dm, frame, dualkin.robots.random_configurations(robot.model, 5, rng=51))
    q0 = dualkin.robots.random_configurations(robot.model, 5, rng=52)
    a = solve(dm, frame, H, q0, seed=1)
    b = solve(dm, frame, [pin.SE3(h) for h in H], q0, seed=1)
    c = solve(dm, frame, DualQuaternion.from_matrix(H), q0, seed=1)
    for other in (b, c):
        assert np.array_equal(a.q, other.q) and np.array_equal(a.success, other.success)
    one = solve(dm, frame, pin.SE3(H[0]), q0[0], seed=1)
    assert one.q.shape == (1, robot.model.nq) and np.array_equal(one.q[0], a.q[0])


def test_q0_one_or_one_per_target():
    robot, dm, frame = setup("panda")
    qt = dualkin.robots.random_configurations(robot.model, 4, rng=61)
    H = targets_of(dm, frame, qt)
    res = solve(dm, frame, H, qt)  # started at the solutions: nothing to do
    assert res.success.all() and np.all(res.iterations == 0) and np.array_equal(res.q, qt)
    res = solve(dm, frame, H, qt[2])  # one seed for all: target 2 is solved from the start
    assert res.iterations[2] == 0 and np.array_equal(res.q[2], qt[2])
    assert res.success.mean() >= 0.5


def test_numpy_backend_solves_the_same_targets():
    robot, dm, frame = setup("ur5")
    H = targets_of(dm, frame, dualkin.robots.random_configurations(robot.model, 10, rng=65))
    a = solve(dm, frame, H, backend="numpy", seed=3)
    pos, ang = pinocchio_errors(robot.model, frame, H, a.q)
    assert np.mean(np.maximum(pos, ang) <= IK_POSE) >= IK_TEST_SUCCESS
    assert np.all(np.maximum(pos, ang)[a.success] <= IK_POSE)
    assert "solved=" in repr(a) and 0.0 <= a.success_rate <= 1.0


def test_deterministic_under_the_seed():
    robot, dm, frame = setup("talos_arm")
    H = targets_of(dm, frame, dualkin.robots.random_configurations(robot.model, 12, rng=71))
    a, b = solve(dm, frame, H, seed=5), solve(dm, frame, H, seed=5)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.iterations, b.iterations)
    c = solve(dm, frame, H, seed=6)
    assert not np.array_equal(a.q, c.q)


def test_bad_input_errors():
    robot, dm, frame = setup("panda")
    H = targets_of(dm, frame, dualkin.robots.random_configurations(robot.model, 3, rng=81))
    with pytest.raises(KeyError, match="panda_hand_tcpp"):
        solve(dm, "panda_hand_tcpp", H)
    with pytest.raises(ValueError, match="non-empty list"):
        solve(dm, [], H)
    with pytest.raises(ValueError, match="same frame twice"):
        solve(dm, [frame, frame], H[:, None].repeat(2, axis=1))
    with pytest.raises(KeyError, match="panda_handd"):
        solve(dm, [frame, "panda_handd"], H[:, None].repeat(2, axis=1))
    with pytest.raises(ValueError, match=r"targets for 2 frames must have shape \(N, 2, 4, 4\)"):
        solve(dm, [frame, "panda_link4"], H)
    with pytest.raises(ValueError, match=r"\(2, 6\)"):
        solve(dm, [frame, "panda_link4"], H[:, None].repeat(2, axis=1), weights=np.ones((3, 6)))
    with pytest.raises(ValueError, match=r"targets must have shape \(N, 4, 4\).*\(3, 3, 4\)"):
        solve(dm, frame, H[:, :3, :])
    bad = H.copy()
    bad[1, 0, 3] = np.nan
    with pytest.raises(ValueError, match="targets must be finite.*target 1"):
        solve(dm, frame, bad)
    bad = H.copy()
    bad[2, :3, :3] *= 1.01
    with pytest.raises(ValueError, match="rotation.*target 2"):
        solve(dm, frame, bad)
    T = DualQuaternion.from_matrix(H)
    with pytest.raises(ValueError, match="unit dual quaternions.*target 0"):
        solve(dm, frame, DualQuaternion(T.real * 1.1, T.dual))
    with pytest.raises(ValueError, match="q0 must be"):
        solve(dm, frame, H, np.zeros((2, dm.nq)))
    with pytest.raises(ValueError, match="mode must be one of"):
        solve(dm, frame, H, mode="posture")
    with pytest.raises(ValueError, match="n must be an integer ≥ 2"):
        solve(dm, frame, H, n=1)
    with pytest.raises(ValueError, match="weights"):
        solve(dm, frame, H, weights=[1.0, 1.0, -1.0, 1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="restarts"):
        solve(dm, frame, H, restarts=-1)
    with pytest.raises(ValueError, match="backend must be one of"):
        solve(dm, frame, H, backend="fortran")
