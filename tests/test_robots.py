"""dualkin.robots: project robot files, all_joints, example robots, samplers."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from tolerances import PINOCCHIO

import dualkin.robots as R
from dualkin.robots.example import load_example

REPO = Path(__file__).resolve().parents[1]

# What Pinocchio 4.1 builds for each project robot (robots/README.md), universe excluded.
PROJECT_JOINTS = {
    "planar": ["Planar", "RZ", "RY"],
    "floating": ["FreeFlyer", "RX", "PZ", "RevoluteUnaligned"],
    "continuous_chain": [
        "RevoluteUnboundedUnaligned",
        "RUBX",
        "RUBY",
        "RUBZ",
        "RevoluteUnboundedUnaligned",
    ],
    "prismatic_chain": ["PX", "PY", "PZ", "RZ", "PrismaticUnaligned"],
    "spherical": ["Spherical", "RevoluteUnaligned", "PX", "Composite"],
    "mimic": ["RZ", "RY", "RY", "PX", "PX"],
}
PROJECT_NQ_NV = {
    "planar": (6, 5),
    "floating": (10, 9),
    "continuous_chain": (10, 5),
    "prismatic_chain": (5, 5),
    "spherical": (8, 7),
    "mimic": (5, 5),
}
PRIMITIVES = {"BOX", "CYLINDER", "SPHERE", "CAPSULE", "Box", "Cylinder", "Sphere", "Capsule"}
ALL_TYPES = {
    "JointModel" + s
    for s in (
        "RX RY RZ RevoluteUnaligned RUBX RUBY RUBZ RevoluteUnboundedUnaligned PX PY PZ "
        "PrismaticUnaligned HX HY HZ HelicalUnaligned FreeFlyer Spherical SphericalZYX "
        "Planar Translation Universal Ellipsoid Composite Mimic"
    ).split()
}


def shortnames(model: pin.Model) -> list[str]:
    return [j.shortname().removeprefix("JointModel") for j in model.joints[1:]]


def fk(model: pin.Model, q: np.ndarray, v: np.ndarray | None = None) -> pin.Data:
    data = model.createData()
    if v is None:
        pin.forwardKinematics(model, data, q)
    else:
        pin.forwardKinematics(model, data, q, v)
    return data


@pytest.fixture(scope="module")
def all_joints() -> pin.Model:
    return R.all_joints_model()


# --- project robot files ----------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(PROJECT_JOINTS))
def test_project_robot_joint_types(name):
    robot = R.load(name)
    assert shortnames(robot.model) == PROJECT_JOINTS[name]
    assert (robot.model.nq, robot.model.nv) == PROJECT_NQ_NV[name]
    assert robot.name == name
    assert Path(robot.source) == R.data_dir() / R.PROJECT_FILES[name]
    assert robot.model.existFrame(robot.end_effector)
    assert robot.end_effector_id < robot.model.nframes
    # primitive geometry only: no mesh file
    for geom in (robot.visual_model, robot.collision_model):
        assert geom.ngeoms >= 1
        for obj in geom.geometryObjects:
            assert type(obj.geometry).__name__ in PRIMITIVES, obj.name
            assert obj.meshPath.upper() in PRIMITIVES, obj.meshPath
    assert robot.visual_model.ngeoms >= robot.model.njoints - 1


def test_spherical_composite_holds_hinge_and_slide():
    model = R.load("spherical", geometry=False).model
    composite = model.joints[model.getJointId("Composite_double_hinge")].extract()
    assert [j.shortname() for j in composite.joints] == ["JointModelRY", "JointModelPZ"]
    assert model.frames[model.getFrameId("tip")].type == pin.FrameType.OP_FRAME


def test_continuous_axis_is_normalised():
    # axis "0.3 0.5 0.81" (norm 0.998): the rotation stays orthogonal, about the unit axis
    model = R.load("continuous_chain", geometry=False).model
    q = pin.neutral(model)
    q[0:2] = np.cos(0.7), np.sin(0.7)
    data = fk(model, q)
    R_joint = model.jointPlacements[1].rotation.T @ data.oMi[1].rotation
    axis = np.array([0.3, 0.5, 0.81]) / np.linalg.norm([0.3, 0.5, 0.81])
    assert np.allclose(pin.log3(R_joint), 0.7 * axis, atol=PINOCCHIO)


def test_readme_lists_every_project_file():
    text = (R.data_dir() / "README.md").read_text()
    for filename in R.PROJECT_FILES.values():
        assert f"`{filename}`" in text


def test_data_dir_is_the_repo_robots_folder():
    assert R.data_dir() == REPO / "robots"


def test_mimic_urdf_with_and_without_mimic():
    plain = R.load("mimic", geometry=False).model
    mimic = R.load("mimic", mimic=True).model
    assert shortnames(mimic) == ["RZ", "RY", "Mimic", "PX", "Mimic"]
    assert (mimic.nq, mimic.nv, mimic.nvExtended) == (3, 3, 5)
    assert list(mimic.mimicking_joints) == [3, 5] and list(mimic.mimicked_joints) == [2, 4]
    # mimic q = (wrist, finger, slider); plain q adds finger_mimic and slider_mimic
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = R.random_configurations(mimic, 1, rng=rng)[0]
        v = R.random_velocities(mimic, 1, rng=rng)[0]
        wrist, finger, slider = q
        q_plain = np.array([wrist, finger, -1.5 * finger + 0.2, slider, -2.0 * slider + 0.01])
        v_plain = np.array([v[0], v[1], -1.5 * v[1], v[2], -2.0 * v[2]])
        d_m, d_p = fk(mimic, q, v), fk(plain, q_plain, v_plain)
        for i in range(1, mimic.njoints):
            assert np.allclose(d_m.oMi[i].homogeneous, d_p.oMi[i].homogeneous, atol=PINOCCHIO)
            assert np.allclose(d_m.v[i].vector, d_p.v[i].vector, atol=PINOCCHIO)


# --- all_joints -------------------------------------------------------------------------


def test_all_joints_has_every_joint_type(all_joints):
    names = {j.shortname() for j in all_joints.joints[1:]}
    assert names == ALL_TYPES == set(R.ALL_JOINT_TYPES)
    assert (all_joints.nq, all_joints.nv, all_joints.njoints) == (51, 44, 27)
    # joints are named after their types
    for i in range(1, all_joints.njoints):
        assert all_joints.joints[i].shortname() == "JointModel" + all_joints.names[i].split("_")[0]
    composite = all_joints.joints[all_joints.getJointId("Composite")].extract()
    assert [j.shortname() for j in composite.joints] == [
        "JointModelRX",
        "JointModelPY",
        "JointModelSphericalZYX",
    ]


def test_all_joints_is_deterministic_and_loadable(all_joints):
    other = R.all_joints_model()
    for a, b in zip(all_joints.jointPlacements, other.jointPlacements):
        assert a == b
    robot = R.load("all_joints")
    assert robot.end_effector == "ee" and robot.model.existFrame("ee")
    assert robot.visual_model.ngeoms > robot.model.njoints - 1


def test_all_joints_placements_are_not_trivial(all_joints):
    for i in range(1, all_joints.njoints):
        M = all_joints.jointPlacements[i]
        assert np.linalg.norm(pin.log3(M.rotation)) > 0.1
        assert np.linalg.norm(M.translation) > 1e-3


def test_all_joints_op_frames(all_joints):
    ops = {f.name: f for f in all_joints.frames if f.type == pin.FrameType.OP_FRAME}
    assert set(ops) == {"op_RevoluteUnaligned", "op_FreeFlyer", "op_Planar", "ee"}
    assert not ops["ee"].placement.isIdentity()
    assert not ops["op_FreeFlyer"].placement.isIdentity()
    assert ops["op_Planar"].placement.isIdentity()
    assert ops["ee"].parentJoint == all_joints.getJointId("Composite")


def test_all_joints_mimics_behave_as_mimics(all_joints):
    rng = np.random.default_rng(7)
    q = R.random_configurations(all_joints, 1, rng=rng)[0]
    v = R.random_velocities(all_joints, 1, rng=rng)[0]
    data = fk(all_joints, q, v)
    axis = np.array([0.36, 0.48, 0.8])
    for name, target, jmodel, scaling, offset, parent_name in (
        ("Mimic_RX", "RX", pin.JointModelRX(), -1.7, 0.4, "RevoluteUnaligned"),
        (
            "Mimic_PrismaticUnaligned",
            "PrismaticUnaligned",
            pin.JointModelPrismaticUnaligned(axis),
            2.5,
            -0.05,
            "HelicalUnaligned",
        ),
    ):
        i, j = all_joints.getJointId(name), all_joints.getJointId(target)
        parent = all_joints.getJointId(parent_name)
        assert all_joints.parents[i] == parent
        assert i in list(all_joints.mimicking_joints) and j in list(all_joints.mimicked_joints)
        # rebuild the mimic as an ordinary joint of the mimicked type, driven by hand
        single = pin.Model()
        k = single.addJoint(0, jmodel, all_joints.jointPlacements[i], name)
        idx_q, idx_v = all_joints.joints[j].idx_q, all_joints.joints[j].idx_v
        qk = np.array([scaling * q[idx_q] + offset])
        vk = np.array([scaling * v[idx_v]])
        dk = fk(single, qk, vk)
        expected = data.oMi[parent] * dk.oMi[k]
        assert np.allclose(data.oMi[i].homogeneous, expected.homogeneous, atol=PINOCCHIO)
        liMi = data.oMi[parent].actInv(data.oMi[i])
        v_expected = liMi.actInv(data.v[parent]) + dk.v[k]
        assert np.allclose(data.v[i].vector, v_expected.vector, atol=PINOCCHIO)


# --- samplers ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["all_joints", "spherical", "planar", "floating"])
def test_random_configurations_respect_limits_and_normalisation(name):
    model = R.load(name, geometry=False).model
    layout = R.configuration_layout(model)
    q = R.random_configurations(model, 400, rng=np.random.default_rng(3))
    assert q.shape == (400, model.nq) and q.dtype == np.float64
    lo, hi = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    for index, half in ((layout.angle, np.pi), (layout.linear, 1.0)):
        bounded = (np.abs(lo[index]) < 1e300) & (np.abs(hi[index]) < 1e300)
        x = q[:, index]
        assert np.all(x >= np.where(bounded, lo[index], -half))
        assert np.all(x <= np.where(bounded, hi[index], half))
    if layout.quaternion.size:
        assert np.allclose(np.linalg.norm(q[:, layout.quaternion], axis=-1), 1.0, atol=1e-14)
    if layout.circle.size:
        c, s = q[:, layout.circle[:, 0]], q[:, layout.circle[:, 1]]
        assert np.allclose(c**2 + s**2, 1.0, atol=1e-14)
    covered = np.concatenate(
        [layout.angle, layout.linear, layout.circle.ravel(), layout.quaternion.ravel()]
    )
    assert sorted(covered) == list(range(model.nq))
    for x in q[:20]:
        data = fk(model, x)
        assert all(np.all(np.isfinite(data.oMi[i].homogeneous)) for i in range(model.njoints))


def test_random_configurations_outside_limits(all_joints):
    layout = R.configuration_layout(all_joints)
    q = R.random_configurations(all_joints, 2000, rng=np.random.default_rng(5), outside_limits=True)
    lo, hi = np.asarray(all_joints.lowerPositionLimit), np.asarray(all_joints.upperPositionLimit)
    index = np.concatenate([layout.angle, layout.linear])
    bounded = index[(np.abs(lo[index]) < 1e300) & (np.abs(hi[index]) < 1e300)]
    width = hi[bounded] - lo[bounded]
    x = q[:, bounded]
    outside = (x < lo[bounded]) | (x > hi[bounded])
    assert np.all(outside.mean(axis=0) > 0.4) and np.all(outside.mean(axis=0) < 0.6)
    assert np.all(x >= lo[bounded] - 0.5 * width) and np.all(x <= hi[bounded] + 0.5 * width)
    assert np.allclose(np.linalg.norm(q[:, layout.quaternion], axis=-1), 1.0, atol=1e-14)


def test_random_configurations_deterministic_and_validated(all_joints):
    a = R.random_configurations(all_joints, 3, rng=11)
    b = R.random_configurations(all_joints, 3, rng=np.random.default_rng(11))
    assert np.array_equal(a, b)
    assert R.random_configurations(all_joints, 0, rng=1).shape == (0, all_joints.nq)
    with pytest.raises(ValueError, match="n must be"):
        R.random_configurations(all_joints, -1, rng=1)
    with pytest.raises(TypeError, match="rng must be"):
        R.random_configurations(all_joints, 2, rng="seed")
    with pytest.raises(TypeError, match="model must be"):
        R.random_configurations("panda", 2, rng=1)


def test_random_velocities(all_joints):
    v = R.random_velocities(all_joints, 1000, rng=2)
    assert v.shape == (1000, all_joints.nv)
    assert abs(v.mean()) < 0.05 and abs(v.std() - 1.0) < 0.05
    assert np.array_equal(v, R.random_velocities(all_joints, 1000, rng=2))


# --- names, paths, errors ---------------------------------------------------------------


def test_available():
    names = R.available()
    assert names == sorted(names)
    assert {*PROJECT_JOINTS, "all_joints", "panda", "ur5", "talos_full"} <= set(names)
    if not pin.WITH_SDFORMAT:
        assert "cassie" not in names and len(names) == 6 + 1 + 71


def test_unknown_name_lists_close_matches():
    with pytest.raises(ValueError, match="unknown robot name 'pandda'") as err:
        R.load("pandda")
    assert "panda" in str(err.value) and "available()" in str(err.value)
    with pytest.raises(ValueError, match="no close match"):
        R.load("qqqqqqqqqqqqqqq")
    with pytest.raises(TypeError, match="name must be"):
        R.load(42)


@pytest.mark.skipif(pin.WITH_SDFORMAT, reason="this Pinocchio has SDFormat")
def test_cassie_needs_sdformat():
    with pytest.raises(RuntimeError, match="SDFormat"):
        R.load("cassie", geometry=False)


def test_load_paths(tmp_path):
    urdf = R.data_dir() / "floating.urdf"
    for given in (urdf, str(urdf)):
        robot = R.load(given)
        assert robot.name == "floating" and shortnames(robot.model) == PROJECT_JOINTS["floating"]
    mjcf = R.load(R.data_dir() / "spherical.xml")
    assert shortnames(mjcf.model) == PROJECT_JOINTS["spherical"]
    assert mjcf.end_effector == "tip"  # last frame of the last joint
    # a URDF saved as .xml is recognised by its root element; mimic passes through
    copy = tmp_path / "copy_of_mimic.xml"
    shutil.copy(R.data_dir() / "mimic.urdf", copy)
    robot = R.load(copy, mimic=True)
    assert robot.name == "copy_of_mimic" and shortnames(robot.model).count("Mimic") == 2
    assert robot.end_effector == "slider_mimic"  # last frame of the last joint
    with pytest.raises(FileNotFoundError):
        R.load(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.xml"
    bad.write_text("<sdf version='1.6'/>")
    with pytest.raises(ValueError, match="expected <robot>"):
        R.load(bad)


# --- example robots (a representative fast subset) --------------------------------------

EXAMPLES = {  # name: (nq, nv, joint types, end effector)
    "panda": (9, 9, {"RZ", "PY", "PrismaticUnaligned"}, "panda_hand_tcp"),
    "ur5": (6, 6, {"RY", "RZ"}, "tool0"),
    "pr2": (41, 36, {"FreeFlyer", "PZ", "RUBX", "RX", "RY", "RZ", "RevoluteUnaligned"}, None),
    "talos_full": (51, 50, {"FreeFlyer", "RX", "RY", "RZ"}, None),
    "tiago_no_hand": (14, 12, {"PZ", "RUBZ", "RZ"}, None),
    "double_pendulum_continuous": (4, 2, {"RUBX"}, "link2"),
}


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_example_robots_model_only(name):
    nq, nv, types, ee = EXAMPLES[name]
    robot = R.load(name, geometry=False)
    assert (robot.model.nq, robot.model.nv) == (nq, nv)
    assert set(shortnames(robot.model)) == types
    assert robot.visual_model is None and robot.collision_model is None
    assert Path(robot.source).is_file() and robot.source.endswith(".urdf")
    assert robot.model.existFrame(robot.end_effector)
    if ee is not None:
        assert robot.end_effector == ee


def test_panda_with_geometry():
    robot = R.load("panda")
    assert robot.visual_model.ngeoms > 0 and robot.collision_model.ngeoms > 0
    assert robot.end_effector == "panda_hand_tcp"


@pytest.mark.parametrize("name", ["double_pendulum_continuous", "simple_humanoid", "pr2"])
def test_model_only_equals_package_loader(name):
    a = load_example(name, geometry=False).model
    b = load_example(name, geometry=True).model
    assert (a.nq, a.nv, list(a.names)) == (b.nq, b.nv, list(b.names))
    for i in range(a.njoints):
        assert a.jointPlacements[i] == b.jointPlacements[i]
        assert a.inertias[i] == b.inertias[i]
    for attr in ("lowerPositionLimit", "upperPositionLimit", "velocityLimit", "armature"):
        assert np.array_equal(getattr(a, attr), getattr(b, attr)), attr
    assert [f.name for f in a.frames] == [f.name for f in b.frames]


def test_example_mimic():
    panda = R.load("panda", mimic=True, geometry=False).model
    assert shortnames(panda).count("Mimic") == 1 and (panda.nq, panda.nv) == (8, 8)
    # the reference configuration is remapped to the smaller nq
    refs = {e.key(): np.array(e.data()) for e in panda.referenceConfigurations}
    assert all(q.shape == (panda.nq,) for q in refs.values())
    # same model as Pinocchio's own URDF parser with mimic=True
    parsed = pin.buildModelFromUrdf(R.load("panda", geometry=False).source, mimic=True)
    assert shortnames(parsed) == shortnames(panda)
    assert list(parsed.mimicked_joints) == list(panda.mimicked_joints)
    # romeo mimics a joint that comes later: Pinocchio 4.1 cannot, the error says why
    with pytest.raises(ValueError, match="mimicked joint to come first"):
        R.load("romeo", mimic=True, geometry=False)


def test_example_robot_status_subset():
    rows = R.example_robot_status(["ur5", "cassie"])
    by_name = {r.name: r for r in rows}
    assert by_name["ur5"].ok and by_name["ur5"].joint_types == {
        "JointModelRY": 4,
        "JointModelRZ": 2,
    }
    if not pin.WITH_SDFORMAT:
        assert not by_name["cassie"].ok and "SDFormat" in by_name["cassie"].error
    assert "| ur5 | ok | 6 | 6 | 7 |" in R.status_table(rows)


def test_import_dualkin_does_not_import_robots():
    code = "import sys, dualkin; print('dualkin.robots' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_data_dir_prefers_wheel_layout(tmp_path):
    # In a wheel, pyproject force-includes robots/ as dualkin/robots/data next to _files.py.
    package = tmp_path / "site" / "dualkin" / "robots"
    shutil.copytree(REPO / "robots", package / "data")
    shutil.copy(REPO / "src" / "dualkin" / "robots" / "_files.py", package / "_files.py")
    code = (
        "import importlib.util, sys\n"
        f"spec = importlib.util.spec_from_file_location('f', {str(package / '_files.py')!r})\n"
        "mod = importlib.util.module_from_spec(spec); spec.loader.exec_module(mod)\n"
        "print(mod.data_dir()); print(mod.project_file('spherical'))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [str(package / "data"), str(package / "data" / "spherical.xml")]
