"""Joint and frame Jacobians in dual form and the Jacobian of Cayley-n coordinates (issue 5).

Truths: Pinocchio 4.1 (``computeJointJacobians``, ``getJointJacobian``, ``getFrameJacobian``),
the twists of the FK recursion (J q̇ = twist) and central finite differences along
``pin.integrate``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from tolerances import FK_BATCH, FK_FINITE_DIFFERENCE, FK_VELOCITY

from dualkin.bridge import cayley_jacobian, frame_jacobian, joint_jacobian, joint_jacobians
from dualkin.bridge.model import DualModel
from dualkin.bridge.result import Twists, array_from_dual, dual_from_array
from dualkin.robots import load, random_configurations, random_velocities

#: the Pinocchio cross-checks run on both backends (the compiled kernels and the numpy judge)
BACKENDS = ("numba", "numpy")

REFS = (
    (pin.LOCAL, "local"),
    (pin.WORLD, "world"),
    (pin.LOCAL_WORLD_ALIGNED, "local_world_aligned"),
)


def rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


@pytest.fixture(scope="module")
def models():
    out = {n: load(n, geometry=False).model for n in ("panda", "solo12", "all_joints", "spherical")}
    out["mimic+mimic"] = load("mimic", mimic=True, geometry=False).model
    out["talos_arm+mimic"] = load("talos_arm", mimic=True, geometry=False).model
    return out


@pytest.mark.parametrize(
    "name", ["panda", "solo12", "all_joints", "spherical", "mimic+mimic", "talos_arm+mimic"]
)
@pytest.mark.parametrize("backend", BACKENDS)
def test_jacobians_match_pinocchio(models, name, backend):
    model = models[name]
    dm = DualModel(model, name)
    Q = np.concatenate(
        [
            random_configurations(model, 3, rng=1),
            random_configurations(model, 3, rng=2, outside_limits=True),
        ]
    )
    res = dm.forward_kinematics(Q, backend=backend)
    assert res.backend == backend
    J_all = res.joint_jacobians(extended=True)
    assert J_all.shape == (len(Q), 6, dm.nv_extended)
    J_red = res.joint_jacobians()
    assert J_red.shape == (len(Q), 6, dm.nv)
    data = model.createData()
    for s, q in enumerate(Q):
        Jp = pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        assert rel(J_all[s], Jp) <= FK_VELOCITY
        for rf, r in REFS:
            for j in range(model.njoints):
                assert (
                    rel(res.joint_jacobian(j, rf)[s], pin.getJointJacobian(model, data, j, rf))
                    <= FK_VELOCITY
                )
            for f in range(model.nframes):
                assert (
                    rel(res.frame_jacobian(f, r)[s], pin.getFrameJacobian(model, data, f, rf))
                    <= FK_VELOCITY
                )


@pytest.mark.parametrize("backend", BACKENDS)
def test_reduced_jacobian_sums_mimic_columns(models, backend):
    model = models["all_joints"]
    dm = DualModel(model)
    res = dm.forward_kinematics(random_configurations(model, 2, rng=3), backend=backend)
    ext, red = res.joint_jacobians(extended=True), res.joint_jacobians()
    summed = np.zeros_like(red)
    for k in range(1, dm.n_nodes):
        for m in range(int(dm.nodes_nv[k])):
            summed[..., dm.nodes_idx_v[k] + m] += ext[..., dm.nodes_ext_v[k] + m]
    assert rel(red, summed) <= FK_BATCH
    assert dm.nv_extended == dm.nv + 2  # two mimic joints


@pytest.mark.parametrize("name", ["all_joints", "mimic+mimic"])
@pytest.mark.parametrize("backend", BACKENDS)
def test_jacobian_times_velocity_is_the_twist(models, name, backend):
    model = models[name]
    dm = DualModel(model)
    Q = random_configurations(model, 4, rng=5, outside_limits=True)
    V = random_velocities(model, 4, rng=6)
    res = dm.forward_kinematics(Q, V, backend=backend)
    for rf, r in REFS:
        tw = res.joint_twists(rf).vector6()
        ftw = res.frame_twists(r).vector6()
        for j in range(model.njoints):
            Jv = np.einsum("sij,sj->si", res.joint_jacobian(j, rf), V)
            assert rel(Jv, tw[:, j]) <= FK_VELOCITY
        for f in range(0, model.nframes, 4):
            Jv = np.einsum("sij,sj->si", res.frame_jacobian(f, rf), V)
            assert rel(Jv, ftw[:, f]) <= FK_VELOCITY


def _helical_mimic_model():
    m = pin.Model()
    j1 = m.addJoint(
        0,
        pin.JointModelRY(),
        pin.SE3(pin.exp3(np.array([0.2, -0.3, 0.5])), np.array([0.1, 0.2, 0.3])),
        "base",
    )
    m.addJoint(
        j1,
        pin.JointModelHX(0.3),
        pin.SE3(pin.exp3(np.array([0.4, 0.1, -0.2])), np.array([0.0, 0.3, 0.1])),
        "h",
    )
    m.addJoint(
        j1,
        pin.JointModelHX(0.3),
        pin.SE3(pin.exp3(np.array([-0.3, 0.2, 0.1])), np.array([0.2, 0.0, 0.1])),
        "hm",
    )
    return pin.transformJointIntoMimic(m, 2, 3, -1.3, 0.1)


@pytest.mark.parametrize("which", ["all_joints", "helical_mimic"])
@pytest.mark.parametrize("backend", BACKENDS)
def test_jacobian_columns_are_derivatives_of_placements(models, which, backend):
    """Column k of the LOCAL Jacobian = vee(M⁻¹ dM/dt) along pin.integrate(q, t e_k)."""
    model = models["all_joints"] if which == "all_joints" else _helical_mimic_model()
    dm = DualModel(model)
    q = random_configurations(model, 1, rng=9)[0]
    res = dm.forward_kinematics(q, backend=backend)
    h = 1e-6
    M0 = res.placements.homogeneous()
    for k in range(model.nv):
        e = np.zeros(model.nv)
        e[k] = h
        Hp = dm.forward_kinematics(pin.integrate(model, q, e)).placements.homogeneous()
        Hm = dm.forward_kinematics(pin.integrate(model, q, -e)).placements.homogeneous()
        for j in range(1, model.njoints):
            inv = np.linalg.inv(M0[j])
            d = (inv @ Hp[j] - inv @ Hm[j]) / (2 * h)
            fd = np.array([d[0, 3], d[1, 3], d[2, 3], d[2, 1], d[0, 2], d[1, 0]])
            col = res.joint_jacobian(j, "local")[:, k]
            assert rel(col, fd) <= FK_FINITE_DIFFERENCE, (model.names[j], k)


@pytest.mark.parametrize("backend", BACKENDS)
def test_pinocchio_mimic_helical_jacobian_lacks_the_pitch(backend):
    """A Pinocchio 4.1 inconsistency found here: the mimic helical joint's S (hence its
    Jacobians) has no pitch term, although its placement and data.v do. dualkin keeps the
    pitch (the previous test checks it by finite differences)."""
    model = _helical_mimic_model()
    dm = DualModel(model)
    q = np.array([0.3, 0.7])
    res = dm.forward_kinematics(q, backend=backend)
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    J_pin = pin.getJointJacobian(model, data, 3, pin.LOCAL)
    ours = res.joint_jacobian(3, "local")
    assert rel(ours[:, 0], J_pin[:, 0]) <= FK_VELOCITY  # the RY column agrees
    screw = np.array([-1.3 * 0.3, 0.0, 0.0, -1.3, 0.0, 0.0])  # scaling·(h u, u), [v, ω]
    assert rel(ours[:, 1], screw) <= FK_VELOCITY
    assert abs(J_pin[0, 1]) < 1e-15  # Pinocchio drops h


def test_dual_and_array_forms(models):
    model = models["solo12"]
    dm = DualModel(model)
    res = dm.forward_kinematics(random_configurations(model, 3, rng=4))
    for rf, _ in REFS:
        J = res.frame_jacobian("FL_FOOT", rf)
        Jd = res.frame_jacobian("FL_FOOT", rf, form="dual")
        assert isinstance(Jd, Twists) and Jd.batch_shape == (3, model.nv)
        assert np.array_equal(array_from_dual(Jd), J)
        back = dual_from_array(J)
        assert np.array_equal(back.real, Jd.real) and np.array_equal(back.dual, Jd.dual)
    Jd = res.joint_jacobians(form="dual")
    assert Jd.batch_shape == (3, model.nv)
    with pytest.raises(ValueError, match="form must be"):
        res.joint_jacobian(3, form="matrix")
    with pytest.raises(ValueError, match=r"\(\*batch, 6, ncols\)"):
        dual_from_array(np.zeros((5, 4)))


def test_bridge_functions_are_the_result_methods(models):
    """dualkin.bridge.joint_jacobians & co. give exactly what the result's methods give."""
    model = models["all_joints"]
    dm = DualModel(model)
    res = dm.forward_kinematics(random_configurations(model, 3, rng=4))
    assert np.array_equal(joint_jacobians(res), res.joint_jacobians())
    assert np.array_equal(joint_jacobians(res, True), res.joint_jacobians(extended=True))
    assert np.array_equal(joint_jacobian(res, 3, "world"), res.joint_jacobian(3, "world"))
    assert np.array_equal(frame_jacobian(res, "ee", "lwa"), res.frame_jacobian("ee", "lwa"))
    d = frame_jacobian(res, "ee", pin.LOCAL, form="dual")
    assert isinstance(d, Twists)
    assert np.array_equal(d.dual, res.frame_jacobian("ee", "local", form="dual").dual)
    coords, J = cayley_jacobian(res, "ee", 2)
    coords_m, J_m = res.cayley_jacobian("ee", 2)
    assert np.array_equal(coords.real, coords_m.real) and np.array_equal(J.dual, J_m.dual)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("with_data", [False, True], ids=["fresh", "data"])
@pytest.mark.parametrize("batch", [(), (1,), (3, 1, 2)], ids=str)
def test_batched_jacobians_equal_loop(models, batch, with_data, backend):
    model = models["all_joints"]
    dm = DualModel(model)
    n = int(np.prod(batch, dtype=int))
    Q = random_configurations(model, n, rng=8).reshape(batch + (model.nq,))
    data = dm.create_data(n + 3, velocities=False) if with_data else None
    res = dm.forward_kinematics(Q, data=data, backend=backend)
    J = res.frame_jacobian("ee", "lwa")
    assert J.shape == batch + (6, model.nv)
    composite = int(dm.frames_parent_joint[dm.frame_id("ee")])  # the composite joint
    Jw = res.joint_jacobian(composite, "world")
    for idx in np.ndindex(*batch):
        one = dm.forward_kinematics(Q[idx], backend=backend)
        assert rel(J[idx], one.frame_jacobian("ee", "lwa")) <= FK_BATCH
        assert rel(Jw[idx], one.joint_jacobian(composite, "world")) <= FK_BATCH


@pytest.mark.parametrize("n", [1, 2, 3])
def test_cayley_jacobian_is_the_derivative_of_the_coordinates(models, n):
    model = models["all_joints"]
    dm = DualModel(model)
    q = random_configurations(model, 1, rng=13)[0]
    res = dm.forward_kinematics(q)
    coords, J = res.cayley_jacobian("ee", n, branch=0)
    assert J.batch_shape == (model.nv,)
    h = 1e-6
    for k in range(model.nv):
        e = np.zeros(model.nv)
        e[k] = h
        cp = dm.forward_kinematics(pin.integrate(model, q, e)).frame_placement("ee").cayley(n, 0)
        cm = dm.forward_kinematics(pin.integrate(model, q, -e)).frame_placement("ee").cayley(n, 0)
        assert rel(J.real[k], (cp.real - cm.real) / (2 * h)) <= FK_FINITE_DIFFERENCE
        assert rel(J.dual[k], (cp.dual - cm.dual) / (2 * h)) <= FK_FINITE_DIFFERENCE
    coords_a, Ja = res.cayley_jacobian("ee", n, branch="auto", form="array")
    assert Ja.shape == (6, model.nv)


def test_cayley_jacobian_batched(models):
    model = models["panda"]
    dm = DualModel(model)
    Q = random_configurations(model, 6, rng=2).reshape(3, 2, model.nq)
    res = dm.forward_kinematics(Q)
    coords, J = res.cayley_jacobian("panda_hand_tcp", 3)
    assert coords.batch_shape == (3, 2) and J.batch_shape == (3, 2, model.nv)
    one_c, one_J = dm.forward_kinematics(Q[2, 1]).cayley_jacobian("panda_hand_tcp", 3)
    assert rel(J.dual[2, 1], one_J.dual) <= FK_BATCH
