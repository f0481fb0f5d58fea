"""The initial value problems of the dual Poisson–Darboux equation (Eq. 70, 74–76, 83, 85,
90, 91): every form, RK4 and Dormand–Prince 5(4), chart switching, constraint keeping,
Pinocchio cross-checks, bad input.

Truths: Pinocchio — exp6 for constant twists, exp6(tA)·M0·exp6(tB) with its exact WORLD /
LOCAL velocity for a time-varying twist, forward kinematics of a robot along q(t).
"""

from __future__ import annotations

import math
import os

import numpy as np
import pinocchio as pin
import pytest
from tolerances import (
    INTEGRATION_CONSTRAINT,
    INTEGRATION_CROSS_FORM,
    INTEGRATION_FINAL_POSE,
    RK4_ORDER_SLACK,
)

from dualkin import DualQuaternion, DualVector
from dualkin.bridge import dual_quaternion_from_se3
from dualkin.cayley import Cayley, Euler, lambert
from dualkin.kinematics import IntegrationResult, TwistFunctionError, integrate


# --- references --------------------------------------------------------------------------------
def pose_error(q: DualQuaternion, ref: DualQuaternion) -> float:
    """Scale-relative distance up to the double cover, maximised over the batch."""
    out = []
    for s in (1.0, -1.0):
        d = np.maximum(np.abs(q.real - s * ref.real).max(-1), np.abs(q.dual - s * ref.dual).max(-1))
        out.append(d)
    scale = max(1.0, float(np.abs(ref.dual).max()))
    return float(np.max(np.minimum(*out))) / scale


def dq(M) -> DualQuaternion:
    return dual_quaternion_from_se3(M)


A = pin.Motion(np.array([0.5, 0.2, -1.0]), np.array([0.3, -2.0, 1.0]))
B = pin.Motion(np.array([0.0, 1.0, 0.3]), np.array([1.5, 0.4, 0.3]))
M0 = pin.exp6(pin.Motion(np.array([1.0, 2.0, 3.0]), np.array([0.2, 0.1, -0.3])))


def product_motion(A, B, M0):
    """M(t) = exp6(tA) M0 exp6(tB) with its WORLD and LOCAL velocities (exact, Pinocchio)."""

    def M(t):
        return pin.exp6(t * A) * M0 * pin.exp6(t * B)

    def world(t):
        return (A + (pin.exp6(t * A) * M0).act(B)).vector

    def local(t):
        return M(t).actInv(pin.Motion(world(t))).vector

    return M, world, local


M_of_t, WORLD, LOCAL = product_motion(A, B, M0)
# every kind of minimal form (Cayley-n for all n = 1…6 is covered by the 20-turn test)
MINIMAL = ["euler", "cayley1", "cayley2", "cayley3", "cayley6", "normal_rodrigues2",
           "orthographic", "lambert", "sin3", "breusing"]  # fmt: skip
FORMS = ["dual_tensor", "dual_quaternion", *MINIMAL]


# --- constant twists: pin.exp6 --------------------------------------------------------------------
@pytest.mark.parametrize("form", ["dual_tensor", "dual_quaternion", "euler", "cayley1", "cayley3", "lambert"])
def test_constant_twist_reproduces_exp6(form):
    """Spatial ν: M(t) = exp6(tν)·M0; body ν: M(t) = M0·exp6(tν) — to the method's error."""
    nu = pin.Motion(np.array([0.4, -0.3, 0.8]), np.array([1.1, 0.7, -1.6]))
    T = 1.2
    for frame, ref in (("spatial", pin.exp6(T * nu) * M0), ("body", M0 * pin.exp6(T * nu))):
        r = integrate(lambda t: nu.vector, M0, (0.0, T), form, frame=frame, rtol=1e-12, atol=1e-12)
        assert pose_error(r.final_pose, dq(ref)) <= 1e-10
    # fixed-step RK4: error of order h⁴
    r = integrate(lambda t: nu.vector, M0, (0.0, T), form, method="rk4", step=0.01)
    assert pose_error(r.final_pose, dq(pin.exp6(T * nu) * M0)) <= 1e-8


def test_constant_twist_batched_over_initial_poses():
    rng = np.random.default_rng(5)
    starts = [pin.SE3.Random() for _ in range(6)]
    T0 = np.stack([m.homogeneous for m in starts]).reshape(3, 1, 2, 4, 4)
    nu = pin.Motion(np.array([0.1, 0.2, -0.5]), np.array([-0.6, 1.3, 0.9]))
    expect = dq(np.stack([(pin.exp6(1.5 * nu) * m).homogeneous for m in starts]).reshape(3, 1, 2, 4, 4))
    for form in ("dual_quaternion", "cayley2", "euler"):
        r = integrate(lambda t: nu.vector, T0, (0.0, 1.5), form, rtol=1e-11, atol=1e-11)
        assert r.poses.batch_shape == (len(r.times), 3, 1, 2)
        assert pose_error(r.final_pose, expect) <= 1e-10
    # per-element twists: a (3, 1, 2, 6) array
    nus = rng.normal(size=(3, 1, 2, 6))
    r = integrate(lambda t: nus, T0, (0.0, 1.0), "cayley3", method="rk4", step=0.01)
    flat = [pin.exp6(pin.Motion(n)) * m for n, m in zip(nus.reshape(6, 6), starts)]
    assert pose_error(r.final_pose, dq(np.stack([m.homogeneous for m in flat]).reshape(3, 1, 2, 4, 4))) <= 1e-8
    # RK4 on a batch equals RK4 element by element (one shared grid)
    single = integrate(lambda t: nus[2, 0, 1], starts[5], (0.0, 1.0), "cayley3", method="rk4", step=0.01)
    assert pose_error(r.final_pose[2, 0, 1], single.final_pose) <= 1e-14


# --- RK4 order -------------------------------------------------------------------------------------
@pytest.mark.parametrize("form", ["dual_quaternion", "dual_tensor", "euler", "cayley3", "lambert"])
def test_rk4_converges_with_order_four(form):
    T = 1.0
    ref = dq(M_of_t(T))
    errors = []
    steps = (12, 24, 48)
    for n in steps:
        r = integrate(WORLD, M0, (0.0, T), form, method="rk4", step=T / n, project=False)
        assert r.n_steps == n
        errors.append(pose_error(r.final_pose, ref))
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(len(steps) - 1)]
    assert abs(orders[-1] - 4.0) <= RK4_ORDER_SLACK, (errors, orders)


# --- every form agrees ---------------------------------------------------------------------------
AX = pin.Motion(np.array([0.5, 0.2, -1.0]), 3.0 * np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8]))
BX = pin.Motion(np.array([0.0, 1.0, 0.3]), np.array([0.1, -0.6, 0.9]))


@pytest.mark.parametrize("frame", ["spatial", "body"])
def test_all_forms_agree_on_a_time_varying_twist(frame):
    """One time-varying twist (over 1.2 turns, so every minimal form switches chart) in every
    form: final poses agree with each other and with the exact solution to ≤ 1e-9."""
    T = 2.5
    MX, WX, LX = product_motion(AX, BX, M0)
    fn = WX if frame == "spatial" else LX
    finals = {}
    forms = FORMS if frame == "spatial" else ["dual_quaternion", "dual_tensor", "euler", "cayley1",
                                              "cayley4", "lambert"]  # fmt: skip
    for form in forms:
        r = integrate(fn, M0, (0.0, T), form, frame=frame, rtol=3e-11, atol=3e-11)
        finals[form] = r.final_pose
        if r.coordinates is not None:
            assert len(r.switches) >= 1, form
    ref = dq(MX(T))
    worst_pair = max(pose_error(finals[a], finals[b]) for a in forms for b in forms)
    worst_exact = max(pose_error(q, ref) for q in finals.values())
    assert worst_pair <= INTEGRATION_CROSS_FORM
    assert worst_exact <= INTEGRATION_CROSS_FORM


# --- twenty revolutions ---------------------------------------------------------------------------
AXIS = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
A20 = pin.Motion(np.array([0.5, 0.2, -1.0]), 4 * np.pi * AXIS)  # 20 turns in 10 s, translating
B20 = pin.Motion(np.array([0.3, 0.0, 0.1]), np.array([0.2, 0.1, -0.1]))


M0B = pin.exp6(pin.Motion(np.array([-2.0, 0.5, 1.0]), np.array([2.0, -1.0, 0.5])))


@pytest.mark.parametrize("n", range(1, 7))
def test_twenty_revolutions_in_cayley_coordinates(n):
    """20 full turns while translating, for a batch of two initial poses that switch chart at
    different times: bounded coordinates, branch history, final pose ≤ 1e-8."""
    motions = [product_motion(A20, B20, M) for M in (M0, M0B)]

    def twist(t):
        return np.stack([m[1](t) for m in motions])

    T = 10.0
    start = np.stack([M0.homogeneous, M0B.homogeneous])
    r = integrate(twist, start, (0.0, T), Cayley(n), rtol=1e-10, atol=1e-10)
    final = dq(np.stack([m[0](T).homogeneous for m in motions]))
    assert pose_error(r.final_pose, final) <= INTEGRATION_FINAL_POSE
    member = Cayley(n)
    margins = member.singularity_margin(r.coordinates)
    assert margins.min() >= 0.75 * np.pi  # the switch margin: never near the singular set
    bound = np.tan(np.pi / 8) if n == 1 else np.tan(5 * np.pi / (8 * n))
    assert np.linalg.norm(r.coordinates.real, axis=-1).max() <= bound + 1e-12
    translation = np.linalg.norm(r.poses.translation(), axis=-1)
    assert np.all(np.linalg.norm(r.coordinates.dual, axis=-1) <= 2.0 * (1.0 + translation))
    kinds = {e.kind for e in r.switches}
    assert kinds == ({"recenter"} if n == 1 else {"branch"})
    # each element switches on its own. The pose's rotation angle grows at α̇ = ω·u (Eq. 77):
    # fast while the axis u is near ω, then the body-side rotation tilts u and α oscillates, so
    # the first element needs ≈ one switch per turn for 10 turns (n = 1: one per ¼ turn) and
    # the second, started turned by 2.3 rad about an oblique axis, only a few
    first = [e.time for e in r.switches if e.index == (0,)]
    second = [e.time for e in r.switches if e.index == (1,)]
    assert len(first) >= (100 if n == 1 else 8) and len(second) >= 1
    assert set(first) != set(second)
    if n > 1:
        # labels: the coordinates are the pose's branch `label` (cayley_inverse of the pose)
        idx = np.arange(0, len(r.times), 7)
        v = member.from_dual_quaternion(r.poses[idx], r.branches[idx])
        assert np.abs(v.real - r.coordinates.real[idx]).max() <= 1e-9
        assert set(np.unique(r.branches)) >= {0, n - 1}
        assert all(e.branch_to == 0 and e.branch_from == n - 1 for e in r.switches)
    else:
        assert r.references is not None and r.references.batch_shape == r.poses.batch_shape


def test_euler_switches_to_the_equivalent_vector():
    """Past |α| = 1.25π (margin 3π/4) the Euler vector is replaced by the vector of norm 2π − |α|
    (the principal log, pin.log6), and the integration carries on through many turns."""
    nu = pin.Motion(np.array([0.3, -0.1, 0.2]), 3.0 * AXIS)
    T = 6.0
    r = integrate(lambda t: nu.vector, pin.SE3.Identity(), (0.0, T), Euler(), rtol=1e-11, atol=1e-11)
    assert len(r.switches) >= 2 and all(e.kind == "reflect" for e in r.switches)
    for e in r.switches:
        k = int(np.searchsorted(r.times, e.time))
        after = r.coordinates[k]
        log = pin.log6(pin.SE3(r.poses[k].matrix())).vector
        assert np.abs(np.concatenate([after.dual, after.real]) - log).max() <= 1e-9
        assert e.margin_from < 0.75 * np.pi and e.margin_to >= np.pi - 1e-9
    assert pose_error(r.final_pose, dq(pin.exp6(T * nu))) <= INTEGRATION_FINAL_POSE


# --- constraints ---------------------------------------------------------------------------------
@pytest.mark.parametrize("form", ["dual_quaternion", "dual_tensor"])
def test_nonminimal_forms_keep_their_constraint(form):
    """A long RK4 run (600 steps, ~11 turns): the projected state stays a pose to ≤ 1e-12,
    while without projection the drift is visible."""
    nu = pin.Motion(np.array([0.3, -0.1, 0.2]), 4.0 * AXIS)
    T = 18.0
    r = integrate(lambda t: nu.vector, M0, (0.0, T), form, method="rk4", step=0.03)
    assert r.constraint_defect().max() <= INTEGRATION_CONSTRAINT
    assert r.max_drift > 0
    raw = integrate(lambda t: nu.vector, M0, (0.0, T), form, method="rk4", step=0.03, project=False)
    assert raw.constraint_defect().max() > 10 * INTEGRATION_CONSTRAINT
    assert pose_error(r.final_pose, dq(pin.exp6(T * nu) * M0)) <= 1e-3  # RK4's own error, hω = 0.12


# --- the robot --------------------------------------------------------------------------------------
def _panda():
    try:
        from example_robot_data.robots_loader import PandaLoader, getModelPath

        sub = os.path.join(PandaLoader.path, PandaLoader.urdf_subpath, PandaLoader.urdf_filename)
        return pin.buildModelFromUrdf(os.path.join(getModelPath(sub), sub))
    except Exception:  # pragma: no cover - a different example-robot-data layout
        import example_robot_data

        return example_robot_data.load("panda").model


@pytest.mark.parametrize(("n", "frame"), [(3, "body"), (2, "spatial"), (1, "body")])
def test_robot_end_effector_twist_integrates_to_pinocchio_placement(n, frame):
    """Drive the Panda along q(t), take the end-effector twist Pinocchio reports (LOCAL or
    WORLD), integrate it in Cayley-n coordinates: land on Pinocchio's final placement. The
    flange joint swings by ±5.5 rad (Pinocchio's kinematics ignore the joint limits), so the
    hand turns far enough for the chart to switch."""
    model = _panda()
    data = model.createData()
    fid = model.getFrameId("panda_hand_tcp")
    rng = np.random.default_rng(3)
    q0 = pin.neutral(model) + 0.3 * rng.normal(size=model.nq)
    amp = 0.6 * rng.normal(size=model.nq)
    amp[6] = 5.5
    omega = rng.uniform(1.0, 2.5, size=model.nq)
    ref = pin.LOCAL if frame == "body" else pin.WORLD

    def q(t):
        return q0 + amp * np.sin(omega * t)

    def twist(t):
        pin.forwardKinematics(model, data, q(t), amp * omega * np.cos(omega * t))
        return pin.getFrameVelocity(model, data, fid, ref).vector

    def placement(t):
        pin.framesForwardKinematics(model, data, q(t))
        return data.oMf[fid].copy()

    T = 3.0
    r = integrate(twist, placement(0.0), (0.0, T), Cayley(n), frame=frame, rtol=1e-11, atol=1e-11)
    assert pose_error(r.final_pose, dq(placement(T))) <= INTEGRATION_FINAL_POSE
    mid = len(r.times) // 2
    assert pose_error(r.poses[mid], dq(placement(float(r.times[mid])))) <= INTEGRATION_FINAL_POSE
    assert len(r.switches) >= 1
    assert {e.kind for e in r.switches} == ({"recenter"} if n == 1 else {"branch"})


# --- misc ---------------------------------------------------------------------------------------------
def test_result_object_and_backward_integration():
    r = integrate(WORLD, M0, (0.0, 1.0), "cayley2", rtol=1e-12, atol=1e-12)
    assert isinstance(r, IntegrationResult) and r.form == "cayley2" and r.method == "dopri5"
    assert r.times[0] == 0.0 and r.times[-1] == 1.0 and np.all(np.diff(r.times) > 0)
    assert r.n_evaluations >= 6 * r.n_steps and r.n_rejected >= 0
    assert r.coordinates.batch_shape == (len(r.times),) and r.branches.shape == (len(r.times),)
    assert r.states is r.coordinates or np.array_equal(r.states.real, r.coordinates.real)
    assert "cayley2" in repr(r)
    # the poses are sign-continuous
    assert np.all(np.einsum("ti,ti->t", r.poses.real[1:], r.poses.real[:-1]) > 0)
    back = integrate(WORLD, r.final_pose, (1.0, 0.0), "dual_quaternion", rtol=1e-12, atol=1e-12)
    assert back.times[-1] == 0.0
    assert pose_error(back.final_pose, dq(M0)) <= 1e-10
    # a DualVector twist and a pin.Motion twist are accepted too
    w = DualVector(np.array([0.3, -0.2, 0.1]), np.array([1.0, 0.0, 0.0]))
    a = integrate(lambda t: w, M0, (0.0, 1.0), "euler", method="rk4", step=0.1)
    b = integrate(lambda t: pin.Motion(w.dual, w.real), M0, (0.0, 1.0), "euler", method="rk4", step=0.1)
    assert pose_error(a.final_pose, b.final_pose) == 0.0


def test_switching_none_refuses_to_reach_the_singularity():
    nu = pin.Motion(np.zeros(3), 2.0 * AXIS)
    I = pin.SE3.Identity()
    with pytest.raises(ValueError, match="switching='none'"):
        integrate(lambda t: nu.vector, I, (0.0, 5.0), "cayley3", switching="none")
    # RK4 steps that could turn the pose past the singular set are refused (|ω|h = 3 rad here)
    with pytest.raises(ValueError, match="too large to stay clear"):
        integrate(lambda t: nu.vector, I, (0.0, 4.5), "cayley1", method="rk4", step=1.5)
    # a DOPRI5 first step of 10 s is cut down to the margin instead of jumping over |α| = 2π
    r = integrate(lambda t: nu.vector, I, (0.0, 10.0), "euler", step=10.0, rtol=1e-11, atol=1e-11)
    assert pose_error(r.final_pose, dq(pin.exp6(10.0 * nu))) <= 1e-9
    assert np.abs(r.coordinates.real).max() <= 2 * np.pi - 3 * np.pi / 16
    # recentering can be chosen for any member, and branch switching only with shadows
    r = integrate(lambda t: nu.vector, I, (0.0, 5.0), lambert(), switching="recenter")
    assert r.switches and {e.kind for e in r.switches} == {"recenter"}
    with pytest.raises(ValueError, match="several branches"):
        integrate(lambda t: nu.vector, I, (0.0, 1.0), "cayley1", switching="branch")
    with pytest.raises(ValueError, match="Euler vector only"):
        integrate(lambda t: nu.vector, I, (0.0, 1.0), "cayley2", switching="reflect")


def test_start_at_a_half_turn_in_gibbs_coordinates():
    """The Gibbs vector has no coordinates for a half-turn: the chart starts centred on it."""
    M = pin.SE3(pin.exp3(np.pi * AXIS), np.array([1.0, 0.0, 0.0]))
    nu = pin.Motion(np.array([0.1, 0.0, 0.0]), np.array([0.0, 0.5, 0.0]))
    r = integrate(lambda t: nu.vector, M, (0.0, 1.0), "cayley1", rtol=1e-12, atol=1e-12)
    assert pose_error(r.final_pose, dq(pin.exp6(nu) * M)) <= 1e-10


def test_bad_input():
    good = lambda t: A.vector  # noqa: E731
    for step in (0.0, -0.1, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="step must be a positive finite number"):
            integrate(good, M0, (0, 1), method="rk4", step=step)
    with pytest.raises(ValueError, match="needs a step size"):
        integrate(good, M0, (0, 1), method="rk4")
    for name in ("rtol", "atol"):
        for bad in (0.0, -1e-9, float("nan"), float("inf")):
            with pytest.raises(ValueError, match=f"{name} must be a positive finite number"):
                integrate(good, M0, (0, 1), **{name: bad})
        with pytest.raises(TypeError, match=f"{name} must be a positive finite number"):
            integrate(good, M0, (0, 1), **{name: "1e-9"})
    with pytest.raises(TwistFunctionError, match=r"twist\(0.0\) returned an array of shape \(5,\)"):
        integrate(lambda t: np.zeros(5), M0, (0, 1))
    with pytest.raises(TwistFunctionError, match=r"twist\(0.5\) returned a non-finite value"):
        integrate(lambda t: A.vector * (np.nan if t >= 0.5 else 1.0), M0, (0, 1), method="rk4", step=0.25)
    with pytest.raises(TwistFunctionError, match=r"twist\(0.125\) has batch shape \(4,\)"):
        integrate(lambda t: np.zeros((3 if t == 0 else 4, 6)), M0, (0, 1), method="rk4", step=0.25)
    with pytest.raises(TwistFunctionError, match="returned str"):
        integrate(lambda t: "fast", M0, (0, 1))
    with pytest.raises(ValueError, match="unknown form 'quaternions'"):
        integrate(good, M0, (0, 1), "quaternions")
    with pytest.raises(ValueError, match="method must be one of"):
        integrate(good, M0, (0, 1), method="euler")
    with pytest.raises(ValueError, match="frame must be 'spatial' or 'body'"):
        integrate(good, M0, (0, 1), frame="world")
    with pytest.raises(ValueError, match="t1 ≠ t0"):
        integrate(good, M0, (1.0, 1.0))
    with pytest.raises(ValueError, match="t1 must be a finite real time"):
        integrate(good, M0, (0.0, float("inf")))
    with pytest.raises(TypeError, match="t_span must be a pair"):
        integrate(good, M0, 1.0)
    with pytest.raises(ValueError, match="pose0 must be a unit dual quaternion"):
        integrate(good, DualQuaternion(np.array([2.0, 0, 0, 0]), np.zeros(4)), (0, 1))
    with pytest.raises(TypeError, match="twist must be a callable"):
        integrate(A.vector, M0, (0, 1))
    with pytest.raises(ValueError, match="switch_margin must be in"):
        integrate(good, M0, (0, 1), "cayley2", switch_margin=4.0)
    with pytest.raises(ValueError, match="switching must be one of"):
        integrate(good, M0, (0, 1), "cayley2", switching="sometimes")
    with pytest.raises(RuntimeError, match="max_steps = 5 reached"):
        integrate(good, M0, (0, 1), rtol=1e-13, atol=1e-13, max_steps=5)
    with pytest.raises(ValueError, match="does not broadcast with the pose batch"):
        integrate(lambda t: np.zeros((4, 6)), np.stack([np.eye(4)] * 3), (0, 1))
