"""Batched forward kinematics and twist propagation in dual form (issue 5).

Truths: Pinocchio 4.1 (``data.oMi``, ``data.liMi``, ``data.oMf``, ``data.joints[i].M/.S/.v``,
``data.v``, ``getVelocity``, ``getFrameVelocity``) and central finite differences of
placements along ``pin.integrate``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
from tolerances import FK_BATCH, FK_FINITE_DIFFERENCE, FK_PLACEMENT, FK_VELOCITY

import dualkin as dk
from dualkin.bridge import joints
from dualkin.bridge.model import (
    DualModel,
    JointKind,
    NonUnitConfigurationError,
    NonUnitConfigurationWarning,
)
from dualkin.bridge.result import KinematicsResult, Placements, Twists
from dualkin.robots import load, random_configurations, random_velocities

#: the Pinocchio cross-checks run on both backends (the compiled kernels and the numpy judge)
BACKENDS = ("numba", "numpy")

REFS = (
    (pin.LOCAL, "local"),
    (pin.WORLD, "world"),
    (pin.LOCAL_WORLD_ALIGNED, "local_world_aligned"),
)


def rel(a, b, axes=None):
    """Scale-relative error max|a − b| / max(1, max|b|)."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


@pytest.fixture(scope="module")
def models():
    out = {}
    for name in ("panda", "ur5", "solo12", "all_joints", "planar", "spherical", "continuous_chain"):
        out[name] = load(name, geometry=False).model
    out["panda+mimic"] = load("panda", mimic=True, geometry=False).model
    out["mimic+mimic"] = load("mimic", mimic=True, geometry=False).model
    return out


def _pin_reference(model, Q, V):
    data = model.createData()
    ref = {
        "oMi": [],
        "liMi": [],
        "oMf": [],
        "v": {r: [] for _, r in REFS},
        "vf": {r: [] for _, r in REFS},
    }
    for q, v in zip(Q, V):
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        ref["oMi"].append([M.homogeneous for M in data.oMi])
        ref["liMi"].append([M.homogeneous for M in data.liMi])
        ref["oMf"].append([M.homogeneous for M in data.oMf])
        for rf, r in REFS:
            ref["v"][r].append(
                [pin.getVelocity(model, data, i, rf).vector for i in range(model.njoints)]
            )
            ref["vf"][r].append(
                [pin.getFrameVelocity(model, data, f, rf).vector for f in range(model.nframes)]
            )
    return ref


@pytest.mark.parametrize(
    "name",
    [
        "panda",
        "ur5",
        "solo12",
        "all_joints",
        "planar",
        "spherical",
        "continuous_chain",
        "panda+mimic",
        "mimic+mimic",
    ],
)
@pytest.mark.parametrize("backend", BACKENDS)
def test_placements_and_twists_match_pinocchio(models, name, backend):
    model = models[name]
    dm = DualModel(model, name)
    Q = np.concatenate(
        [
            random_configurations(model, 12, rng=1),
            random_configurations(model, 12, rng=2, outside_limits=True),
        ]
    )
    V = random_velocities(model, 24, rng=3)
    res = dm.forward_kinematics(Q, V, backend=backend)
    assert res.backend == backend
    ref = _pin_reference(model, Q, V)
    assert rel(res.placements.homogeneous(), np.array(ref["oMi"])) <= FK_PLACEMENT
    assert rel(res.parent_placements.homogeneous(), np.array(ref["liMi"])) <= FK_PLACEMENT
    assert rel(res.frame_placements.homogeneous(), np.array(ref["oMf"])) <= FK_PLACEMENT
    for rf, r in REFS:
        assert rel(res.joint_twists(rf).vector6(), np.array(ref["v"][r])) <= FK_VELOCITY
        assert rel(res.frame_twists(r).vector6(), np.array(ref["vf"][r])) <= FK_VELOCITY
    # LOCAL is data.v and the documented default
    assert np.array_equal(res.twists.real, res.joint_twists("local").real)


def subspace_columns(dm, k, q):
    """S of node k at one configuration q from the joint table: ``(6, nv_k)``, rows (ω; v).

    Column m is ``joints.subspace_velocity`` with the m-th entry of the node's v set to 1
    (a one-dof node's rate is its single entry).
    """
    kind, prm, i0 = int(dm.nodes_kind[k]), dm.nodes_params[k], int(dm.nodes_idx_q[k])
    qs = [float(q[i0 + j]) if i0 + j < len(q) else 0.0 for j in range(3)]
    cols = []
    for m in range(int(dm.nodes_nv[k])):
        e = np.zeros(6)
        e[m] = 1.0
        cols.append(joints.subspace_velocity(kind, prm, e[0], *qs, *e))
    return np.array(cols, dtype=float).reshape(-1, 6).T


def subspace_times_velocity(dm, k, q, v):
    """S(q) q̇ of node k (ω; v) from the joint table, with the node's entries of v."""
    kind, prm = int(dm.nodes_kind[k]), dm.nodes_params[k]
    i0, j0 = int(dm.nodes_idx_q[k]), int(dm.nodes_idx_v[k])
    qs = [float(q[i0 + j]) if i0 + j < len(q) else 0.0 for j in range(3)]
    vs = [float(v[j0 + j]) if j0 + j < len(v) else 0.0 for j in range(6)]
    return np.array(joints.subspace_velocity(kind, prm, vs[0], *qs, *vs), dtype=float)


@pytest.mark.parametrize("backend", BACKENDS)
def test_every_joint_type_matches_jdata(models, backend):
    """jdata.M == P⁻¹ liMi, jdata.S == the joint table's S, jdata.v == S v — every type."""
    model = models["all_joints"]
    dm = DualModel(model)
    types = {model.joints[i].shortname() for i in range(1, model.njoints)}
    assert types == set(dk_types())
    Q = random_configurations(model, 6, rng=7, outside_limits=True)
    V = random_velocities(model, 6, rng=8)
    res = dm.forward_kinematics(Q, V, backend=backend)
    data = model.createData()
    checked = set()
    for s in range(len(Q)):
        pin.forwardKinematics(model, data, Q[s], V[s])
        for i in range(1, model.njoints):
            jd = data.joints[i]
            liMi = res.parent_placements[s, i].homogeneous()
            jM = (model.jointPlacements[i].inverse() * pin.SE3(liMi)).homogeneous
            assert rel(jM, jd.M.homogeneous) <= FK_PLACEMENT, model.names[i]
            nodes = np.flatnonzero(dm.nodes_joint == i)
            if len(nodes) == 1:  # the composite's S lives in its last sub-joint's frame
                k = nodes[0]
                qn = dm.check_configuration(Q[s])
                S = subspace_columns(dm, k, qn)  # (6, nv), rows (ω; v)
                S_pin = np.asarray(jd.S).reshape(6, -1)
                assert rel(np.concatenate([S[3:], S[:3]]), S_pin) <= FK_VELOCITY, model.names[i]
                Sv = subspace_times_velocity(dm, k, qn, V[s])
                assert rel(np.concatenate([Sv[3:], Sv[:3]]), jd.v.vector) <= FK_VELOCITY, (
                    model.names[i]
                )
            checked.add(model.joints[i].shortname())
    assert checked == types


def dk_types():
    from dualkin.robots import ALL_JOINT_TYPES

    return ALL_JOINT_TYPES


def _two_joint_model(jm, rng):
    """RX then ``jm``, with random placements."""
    m = pin.Model()
    P = [pin.SE3(pin.exp3(rng.standard_normal(3)), rng.standard_normal(3)) for _ in range(2)]
    j1 = m.addJoint(0, pin.JointModelRX(), P[0], "base")
    m.addJoint(j1, jm, P[1], "joint")
    return m


def _compare(model, Q, V, backend="auto"):
    dm = DualModel(model)
    res = dm.forward_kinematics(Q, V, backend=backend)
    ref = _pin_reference(model, Q, V)
    assert rel(res.placements.homogeneous(), np.array(ref["oMi"])) <= FK_PLACEMENT
    assert rel(res.parent_placements.homogeneous(), np.array(ref["liMi"])) <= FK_PLACEMENT
    for rf, r in REFS:
        assert rel(res.joint_twists(rf).vector6(), np.array(ref["v"][r])) <= FK_VELOCITY
    return dm, res


@pytest.mark.parametrize(
    "make",
    [
        lambda: pin.JointModelHX(0.3),
        lambda: pin.JointModelHelicalUnaligned(np.array([0.0, 0.6, 0.8]), -0.4),
        lambda: pin.JointModelUniversal(np.array([0.0, 0.6, 0.8]), np.array([1.0, 0.0, 0.0])),
        lambda: pin.JointModelEllipsoid(0.3, 0.5, 0.7),
        lambda: pin.JointModelSphericalZYX(),
        lambda: pin.JointModelPlanar(),
        lambda: pin.JointModelTranslation(),
    ],
    ids=[
        "HX",
        "HelicalUnaligned",
        "Universal",
        "Ellipsoid",
        "SphericalZYX",
        "Planar",
        "Translation",
    ],
)
@pytest.mark.parametrize("backend", BACKENDS)
def test_non_root_multi_dof_joints(make, backend, rng):
    """Each joint type below a moving parent: the generic actInv path of the recursion."""
    model = _two_joint_model(make(), rng)
    Q = random_configurations(model, 5, rng=rng)
    V = random_velocities(model, 5, rng=rng)
    _compare(model, Q, V, backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_nested_composite(backend, rng):
    P = [pin.SE3(pin.exp3(rng.standard_normal(3)), rng.standard_normal(3)) for _ in range(5)]
    inner = pin.JointModelComposite(pin.JointModelPZ(), P[0])
    inner.addJoint(pin.JointModelSpherical(), P[1])
    outer = pin.JointModelComposite(pin.JointModelRY(), P[2])
    outer.addJoint(inner, P[3])
    outer.addJoint(pin.JointModelRUBZ(), P[4])
    m = pin.Model()
    j = m.addJoint(0, pin.JointModelFreeFlyer(), P[0], "ff")
    m.addJoint(j, outer, P[1], "composite")
    Q = random_configurations(m, 5, rng=rng)
    V = random_velocities(m, 5, rng=rng)
    dm, _ = _compare(m, Q, V, backend)
    assert dm.n_nodes == 1 + 1 + 4  # universe, free-flyer, RY, PZ, Spherical, RUBZ


@pytest.mark.parametrize(
    "make,scaling,offset",
    [
        (lambda: pin.JointModelRUBZ(), 0.5, 0.3),  # scaling·atan2(sin, cos) + offset
        (lambda: pin.JointModelHY(0.2), -1.3, 0.1),
        (lambda: pin.JointModelPrismaticUnaligned(np.array([0.6, 0.0, 0.8])), -2.0, 0.05),
        (lambda: pin.JointModelRevoluteUnaligned(np.array([0.36, 0.48, 0.8])), 1.5, 0.0),
    ],
    ids=["RUBZ", "HY", "PrismaticUnaligned", "RevoluteUnaligned"],
)
@pytest.mark.parametrize("backend", BACKENDS)
def test_mimic_variants(make, scaling, offset, backend, rng):
    m = pin.Model()
    P = [pin.SE3(pin.exp3(rng.standard_normal(3)), rng.standard_normal(3)) for _ in range(3)]
    j1 = m.addJoint(0, pin.JointModelRX(), P[0], "base")
    j2 = m.addJoint(j1, make(), P[1], "mimicked")
    m.addJoint(j1, make(), P[2], "mimicking")
    m = pin.transformJointIntoMimic(m, j2, 3, scaling, offset)
    assert m.joints[3].shortname() == "JointModelMimic"
    Q = random_configurations(m, 6, rng=rng)
    V = random_velocities(m, 6, rng=rng)
    dm, _ = _compare(m, Q, V, backend)
    assert dm.nodes_mimic[dm.joint_node[3]]


@pytest.mark.parametrize(
    "theta", [0.0, np.pi, -np.pi, 2 * np.pi, -2 * np.pi, 3 * np.pi, 7.5, -1234.5]
)
@pytest.mark.parametrize("backend", BACKENDS)
def test_revolute_tan_quarter_angle_at_every_angle(theta, backend):
    """Revolute placements at multiples of π and at large angles, bounded and unbounded."""
    m = pin.Model()
    m.addJoint(
        0, pin.JointModelRevoluteUnaligned(np.array([0.0, 0.6, 0.8])), pin.SE3.Identity(), "j"
    )
    m.addJoint(0, pin.JointModelRUBY(), pin.SE3.Identity(), "u")
    q = np.array([theta, np.cos(theta), np.sin(theta)])
    res = DualModel(m).forward_kinematics(q, backend=backend)
    data = m.createData()
    pin.forwardKinematics(m, data, q)
    for i in (1, 2):
        assert rel(res.placements[i].homogeneous(), data.oMi[i].homogeneous) <= FK_PLACEMENT
    assert np.all(res.placements.is_unit(1e-14))


def test_twists_are_derivatives_of_placements(models):
    """LOCAL twist = vee(M⁻¹ Ṁ) by central differences of the FK along pin.integrate."""
    model = models["all_joints"]
    dm = DualModel(model)
    q = random_configurations(model, 1, rng=11)[0]
    v = random_velocities(model, 1, rng=12)[0]
    h = 1e-6
    res = dm.forward_kinematics(q, v)
    plus = dm.forward_kinematics(pin.integrate(model, q, h * v)).placements.homogeneous()
    minus = dm.forward_kinematics(pin.integrate(model, q, -h * v)).placements.homogeneous()
    M0 = res.placements.homogeneous()
    for i in range(1, model.njoints):
        inv = np.linalg.inv(M0[i])
        d = (inv @ plus[i] - inv @ minus[i]) / (2 * h)  # = M⁻¹Ṁ = [[ω~, v], [0, 0]]
        fd = np.array([d[0, 3], d[1, 3], d[2, 3], d[2, 1], d[0, 2], d[1, 0]])
        assert rel(res.twists[i].vector6(), fd) <= FK_FINITE_DIFFERENCE, model.names[i]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("with_data", [False, True], ids=["fresh", "data"])
@pytest.mark.parametrize("batch", [(), (1,), (3, 1, 2)], ids=str)
def test_batched_equals_loop(models, batch, with_data, backend):
    """A batch (in fresh buffers or in a DualData wider than the batch) equals the loop."""
    model = models["all_joints"]
    dm = DualModel(model)
    n = int(np.prod(batch, dtype=int))
    Q = random_configurations(model, n, rng=5).reshape(batch + (model.nq,))
    V = random_velocities(model, n, rng=6).reshape(batch + (model.nv,))
    data = dm.create_data(n + 3) if with_data else None
    res = dm.forward_kinematics(Q, V, data=data, backend=backend)
    assert res.batch_shape == batch
    assert res.placements.batch_shape == batch + (model.njoints,)
    assert res.frame_placements.batch_shape == batch + (model.nframes,)
    assert res.twists.batch_shape == batch + (model.njoints,)
    for idx in np.ndindex(*batch):
        one = dm.forward_kinematics(Q[idx], V[idx], backend=backend)
        assert one.batch_shape == ()
        for a, b in (
            (res.placements[idx].real, one.placements.real),
            (res.placements[idx].dual, one.placements.dual),
            (res.frame_placements[idx].dual, one.frame_placements.dual),
            (res.parent_placements[idx].dual, one.parent_placements.dual),
            (res.joint_twists("world")[idx].dual, one.joint_twists("world").dual),
            (res.frame_twists("lwa")[idx].real, one.frame_twists("lwa").real),
        ):
            assert rel(a, b) <= FK_BATCH


@pytest.mark.parametrize("backend", BACKENDS)
def test_q_and_v_batches_broadcast(models, backend):
    model = models["panda"]
    dm = DualModel(model)
    Q = random_configurations(model, 4, rng=1)
    v = random_velocities(model, 1, rng=2)[0]
    res = dm.forward_kinematics(Q, v, backend=backend)
    assert res.batch_shape == (4,)
    one = dm.forward_kinematics(Q[2], v, backend=backend)
    assert rel(res.twists[2].dual, one.twists.dual) <= FK_BATCH


def test_result_objects_and_conversions(models):
    model = models["solo12"]
    dm = DualModel(model, "solo12")
    q = random_configurations(model, 1, rng=3)[0]
    v = random_velocities(model, 1, rng=4)[0]
    res = dm.forward_kinematics(q, v)
    assert isinstance(res, KinematicsResult)
    data = model.createData()
    pin.forwardKinematics(model, data, q, v)
    pin.updateFramePlacements(model, data)
    frame = model.frames[-1].name
    pose = res.frame_placement(frame)
    assert isinstance(pose, Placements) and isinstance(pose, dk.DualQuaternion)
    assert pose.batch_shape == ()
    M = pose.se3()
    assert isinstance(M, pin.SE3)
    assert rel(M.homogeneous, data.oMf[model.getFrameId(frame)].homogeneous) <= FK_PLACEMENT
    xyzq = res.placements.xyzquat()
    for i in range(1, model.njoints):
        ref = pin.SE3ToXYZQUAT(data.oMi[i])
        same = np.allclose(xyzq[i], ref, atol=1e-12) or np.allclose(
            xyzq[i], np.concatenate([ref[:3], -ref[3:]]), atol=1e-12
        )
        assert same
    objs = res.placements.se3()
    assert objs.shape == (model.njoints,) and isinstance(objs[3], pin.SE3)
    T = res.placements.tensor()
    assert rel(T.block_matrix()[4], data.oMi[4].action) <= FK_PLACEMENT
    tw = res.joint_twist("FR_KFE", pin.WORLD)
    assert isinstance(tw, Twists)
    mo = tw.motion()
    assert isinstance(mo, pin.Motion)
    ref = pin.getVelocity(model, data, model.getJointId("FR_KFE"), pin.WORLD)
    assert rel(mo.vector, ref.vector) <= FK_VELOCITY
    assert "solo12" in repr(res) and "solo12" in repr(dm)


def test_cayley_coordinates_of_placements(models):
    model = models["panda"]
    dm = DualModel(model)
    Q = random_configurations(model, 7, rng=9, outside_limits=True)
    res = dm.forward_kinematics(Q)
    data = model.createData()
    H = []
    for q in Q:
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        H.append([M.homogeneous for M in data.oMf])
    H = np.array(H)
    for n in (1, 2, 3, 5):
        v = res.frame_placements.cayley(n, branch="auto")
        assert v.batch_shape == (7, model.nframes)
        assert rel(dk.cayley(v, n).matrix(), H) <= FK_PLACEMENT * 10 * n


def test_cayley_rates_are_derivatives_of_coordinates(models):
    model = models["all_joints"]
    dm = DualModel(model)
    q = random_configurations(model, 1, rng=21)[0]
    v = random_velocities(model, 1, rng=22)[0]
    h = 1e-6
    res = dm.forward_kinematics(q, v)
    for n in (1, 2, 4):
        coords, rate = res.cayley_rates(n, branch=0, frame="ee")
        cp = (
            dm.forward_kinematics(pin.integrate(model, q, h * v)).frame_placement("ee").cayley(n, 0)
        )
        cm = (
            dm.forward_kinematics(pin.integrate(model, q, -h * v))
            .frame_placement("ee")
            .cayley(n, 0)
        )
        assert rel(rate.real, (cp.real - cm.real) / (2 * h)) <= FK_FINITE_DIFFERENCE
        assert rel(rate.dual, (cp.dual - cm.dual) / (2 * h)) <= FK_FINITE_DIFFERENCE
    coords, rate = res.cayley_rates(3)
    assert rate.batch_shape == (model.njoints,)


# --- bad input -------------------------------------------------------------------------------
@pytest.mark.parametrize("backend", BACKENDS)
def test_wrong_length_names_nq_nv_and_robot(models, backend):
    dm = DualModel(models["panda"], "panda")
    with pytest.raises(ValueError, match=r"nq = 9 for robot 'panda'.*shape \(8,\)"):
        dm.forward_kinematics(np.zeros(8), backend=backend)
    with pytest.raises(ValueError, match=r"nv = 9 for robot 'panda'"):
        dm.forward_kinematics(np.zeros(9), np.zeros((2, 10)), backend=backend)
    with pytest.raises(ValueError, match="nq = 9"):
        dm.forward_kinematics(0.0, backend=backend)


@pytest.mark.parametrize(
    "bad", [np.zeros(9, complex), np.array(["0"] * 9), np.zeros(9, bool), [None] * 9]
)
@pytest.mark.parametrize("backend", BACKENDS)
def test_wrong_dtype(models, bad, backend):
    dm = DualModel(models["panda"], "panda")
    with pytest.raises(TypeError, match=r"real array.*nq = 9 for robot 'panda'"):
        dm.forward_kinematics(bad, backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_integer_q_is_accepted(models, backend):
    dm = DualModel(models["ur5"])
    res = dm.forward_kinematics(np.zeros(6, dtype=int), backend=backend)
    assert res.placements.real.dtype == np.float64


@pytest.mark.parametrize("backend", BACKENDS)
def test_non_finite_names_the_joint(models, backend):
    dm = DualModel(models["panda"], "panda")
    q = np.zeros((2, 9))
    q[1, 3] = np.nan
    with pytest.raises(ValueError, match=r"q\[1, 3\].*panda_joint4.*robot 'panda'"):
        dm.forward_kinematics(q, backend=backend)
    with pytest.raises(ValueError, match="v must be finite"):
        dm.forward_kinematics(np.zeros(9), np.full(9, np.inf), backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_non_unit_quaternion_is_normalised_with_a_warning(models, backend):
    model = models["solo12"]
    dm = DualModel(model, "solo12")
    q = random_configurations(model, 1, rng=1)[0]
    q_bad = q.copy()
    q_bad[3:7] *= 1.3
    with pytest.warns(
        NonUnitConfigurationWarning, match=r"q\[3:7\].*quaternion.*root_joint.*normalised"
    ):
        res = dm.forward_kinematics(q_bad, backend=backend)
    ref = dm.forward_kinematics(q, backend=backend)
    assert rel(res.placements.dual, ref.placements.dual) <= FK_BATCH
    assert np.array_equal(q_bad[3:7], q[3:7] * 1.3)  # the input is not modified
    with pytest.raises(NonUnitConfigurationError, match=r"norm 1\.3.*non_unit='raise'"):
        dm.forward_kinematics(q_bad, non_unit="raise", backend=backend)
    q_zero = q.copy()
    q_zero[3:7] = 0.0
    with pytest.raises(ValueError, match="is zero"):
        dm.forward_kinematics(q_zero, backend=backend)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        dm.forward_kinematics(q, backend=backend)  # unit within 1e-10: silent
    with pytest.raises(ValueError, match="non_unit"):
        dm.forward_kinematics(q, non_unit="ignore", backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_non_unit_cos_sin_pairs(models, backend):
    for name, sl in (("continuous_chain", slice(0, 2)), ("planar", slice(2, 4))):
        model = models[name]
        dm = DualModel(model, name)
        q = random_configurations(model, 1, rng=1)[0]
        q[sl] *= 0.5
        with pytest.warns(NonUnitConfigurationWarning, match=r"\(cos θ, sin θ\)"):
            dm.forward_kinematics(q, backend=backend)


def test_unknown_frame_and_joint_list_close_matches(models):
    dm = DualModel(models["panda"], "panda")
    res = dm.forward_kinematics(dm.neutral())
    with pytest.raises(KeyError, match="panda_hand_tcp"):
        res.frame_placement("panda_hand_tpc")
    with pytest.raises(KeyError, match="no joint named 'panda_joint99'.*panda_joint"):
        res.joint_placement("panda_joint99")
    with pytest.raises(IndexError, match="out of range"):
        res.frame_placement(10_000)
    with pytest.raises(ValueError, match="reference must be one of"):
        res.frame_twist(0, "sideways")


@pytest.mark.parametrize("backend", BACKENDS)
def test_twists_need_v(models, backend):
    dm = DualModel(models["ur5"])
    res = dm.forward_kinematics(np.zeros(6), backend=backend)
    with pytest.raises(ValueError, match=r"twists need velocities.*\(\*batch, 6\)"):
        res.twists  # noqa: B018


def test_unsupported_joint_type_is_a_clear_error(models, monkeypatch):
    import dualkin.bridge.model as mod

    monkeypatch.setattr(mod, "_one_dof_kind", lambda name: (None, False))
    with pytest.raises(
        NotImplementedError, match=r"joint 1 'shoulder_pan_joint' has type JointModelRZ"
    ):
        DualModel(models["ur5"])


def test_mimic_of_helical_unaligned_is_refused_not_crashed(rng):
    """Pinocchio 4.1 segfaults evaluating it and hides its axis: a clear error instead."""
    m = pin.Model()
    for name in ("a", "b"):
        m.addJoint(
            0,
            pin.JointModelHelicalUnaligned(np.array([0.0, 0.6, 0.8]), 0.25),
            pin.SE3.Identity(),
            name,
        )
    m = pin.transformJointIntoMimic(m, 1, 2, -1.3, 0.1)
    with pytest.raises(NotImplementedError, match=r"joint 2 'b'.*HelicalUnaligned"):
        DualModel(m)


def test_non_unit_axis_is_rejected():
    m = pin.Model()
    m.addJoint(
        0, pin.JointModelRevoluteUnaligned(np.array([0.3, 0.5, 0.81])), pin.SE3.Identity(), "j"
    )
    with pytest.raises(ValueError, match=r"joint 1 'j'.*norm 0\.998"):
        DualModel(m)


def test_not_a_model():
    with pytest.raises(TypeError, match="pinocchio.Model"):
        DualModel("panda")


def test_node_arrays_for_kernels(models):
    dm = DualModel(models["all_joints"])
    assert dm.nodes_kind.dtype == np.int8
    assert dm.nodes_placement.shape == (dm.n_nodes, 8)
    assert set(JointKind(k).name for k in dm.nodes_kind) >= {"REVOLUTE", "ELLIPSOID", "FREEFLYER"}
    assert np.all(dm.nodes_parent[1:] < np.arange(1, dm.n_nodes))  # topological order
    # placement dual quaternions are unit
    assert np.all(
        dk.DualQuaternion(dm.nodes_placement[:, :4], dm.nodes_placement[:, 4:]).is_unit(1e-14)
    )
