"""dualkin.viz without a browser: geometry, overlays, robots and animations on the fake
visualizer, joint trajectories, the dual scene (batched dual FK, screws, twists, Cayley-n
integration) against Pinocchio, the static-HTML reader, the meshcat server lifecycle."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from tolerances import (
    VIZ_ANIMATION,
    VIZ_CAYLEY_INTEGRATION,
    VIZ_EXACT,
    VIZ_FLOAT32,
    VIZ_PARENT_DEATH_GRACE,
    VIZ_TRAJECTORY_FD,
)
from viz_helpers import SRC, env_with_src, joint_screw_axes, pid_alive, wait_dead

pytest.importorskip("meshcat")
pin = pytest.importorskip("pinocchio")
erd = pytest.importorskip("example_robot_data")

from dualkin import viz  # noqa: E402
from dualkin.bridge import trajectory  # noqa: E402
from dualkin.robots import load  # noqa: E402
from dualkin.viz.app import dual_geometry  # noqa: E402
from dualkin.viz.scene import geometry as G  # noqa: E402
from dualkin.viz.scene import overlays, protocol  # noqa: E402
from dualkin.viz.scene import robot as vrobot  # noqa: E402
from dualkin.viz.scene import viewer as vviewer  # noqa: E402
from dualkin.viz.testing import FakeVisualizer  # noqa: E402
from dualkin.viz.transport import png as vpng  # noqa: E402
from dualkin.viz.transport import static_html  # noqa: E402

PARENT_DEATH_GRACE = VIZ_PARENT_DEATH_GRACE


def run_py(code: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=timeout, env=env_with_src())


@pytest.fixture(scope="module")
def panda():
    return erd.load("panda")


@pytest.fixture(scope="module")
def panda_fk(panda):
    return dual_geometry.pinocchio_placements(panda.model)


@pytest.fixture
def fake():
    return FakeVisualizer()


@pytest.fixture
def viewer(fake):
    return viz.Viewer(viewer=fake)


def rand_pose(rng) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    T = np.eye(4)
    T[:3, :3] = pin.Quaternion(q[0], q[1], q[2], q[3]).toRotationMatrix()
    T[:3, 3] = rng.normal(size=3)
    return T


# --- import hygiene ------------------------------------------------------------------------
def test_import_viz_is_lazy():
    out = run_py("""
        import sys, dualkin.viz
        print([m for m in ('meshcat', 'pinocchio', 'playwright', 'zmq', 'IPython', 'tornado')
               if m in sys.modules])
    """)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_import_dualkin_does_not_import_viz():
    out = run_py("import sys, dualkin; print('dualkin.viz' in sys.modules)")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_only_viz_imports_meshcat():
    for path in (SRC / "dualkin").rglob("*.py"):
        if "viz" in path.relative_to(SRC / "dualkin").parts:
            continue
        text = path.read_text()
        assert "import meshcat" not in text and "from meshcat" not in text, path


def test_fake_and_real_visualizer_follow_the_protocol():
    import meshcat

    assert isinstance(FakeVisualizer(), protocol.VisualizerLike)
    for name in ("__getitem__", "set_object", "set_transform", "set_property", "delete",
                 "set_animation", "static_html"):
        assert callable(getattr(meshcat.Visualizer, name))


# --- geometry ------------------------------------------------------------------------------
def test_frame_y_along_is_a_rotation_with_y_on_the_direction(rng):
    d = rng.normal(size=(5, 3))
    d[0] = [0, 0, 1]
    d[1] = [0, 0, -3]
    o = rng.normal(size=(5, 3))
    T = G.frame_y_along(o, d)
    R = T[:, :3, :3]
    assert np.allclose(R.transpose(0, 2, 1) @ R, np.eye(3), atol=VIZ_EXACT)
    assert np.allclose(np.linalg.det(R), 1.0, atol=VIZ_EXACT)
    assert np.allclose(R[:, :, 1], d / np.linalg.norm(d, axis=1, keepdims=True), atol=VIZ_EXACT)
    assert np.allclose(T[:, :3, 3], o) and np.allclose(T[:, 3], [0, 0, 0, 1])
    with pytest.raises(ValueError, match="non-zero"):
        G.frame_y_along([0, 0, 0], [0, 0, 0])


def test_line_foot_and_plucker_round_trip(rng):
    p, d = rng.normal(size=3), rng.normal(size=3)
    foot = G.line_foot(p, d)
    assert abs(foot @ d) < VIZ_EXACT * 10
    assert np.linalg.norm(np.cross(foot - p, d)) < VIZ_EXACT * 10  # on the line
    u, m = G.plucker_from_line(p, d)
    foot2, u2 = G.line_from_plucker(3.0 * u, 3.0 * m)
    assert np.allclose(foot2, foot, atol=VIZ_EXACT) and np.allclose(u2, u, atol=VIZ_EXACT)


def test_screw_from_twist(rng):
    u = G.unit(rng.normal(size=3))
    foot = G.line_foot(rng.normal(size=3), u)
    w, h = 1.7, 0.3
    omega = w * u
    v = -np.cross(omega, foot) + h * omega     # velocity of the point at the origin
    point, u2, ang, lin = G.screw_from_twist(omega, v)
    assert np.allclose(point, foot, atol=VIZ_EXACT) and np.allclose(u2, u, atol=VIZ_EXACT)
    assert np.isclose(ang, w) and np.isclose(lin / ang, h)
    point, u3, ang, lin = G.screw_from_twist(np.zeros(3), [0, 0, 2.0])
    assert ang == 0 and lin == 2.0 and np.allclose(u3, [0, 0, 1]) and np.allclose(point, 0)
    with pytest.raises(ValueError):
        G.screw_from_twist(np.zeros(3), np.zeros(3))


def test_quaternions_match_pinocchio_and_are_continuous(rng):
    Ts = np.array([rand_pose(rng) for _ in range(40)])
    Ts[0, :3, :3] = np.diag([1.0, -1.0, -1.0])        # angle π cases
    Ts[1, :3, :3] = np.diag([-1.0, 1.0, -1.0])
    q = G.quaternions_xyzw_from_matrices(Ts)
    for T, qi in zip(Ts, q):
        ref = pin.Quaternion(T[:3, :3]).coeffs()       # (x, y, z, w)
        assert min(np.abs(qi - ref).max(), np.abs(qi + ref).max()) < VIZ_EXACT * 100
    c = G._continuous(-q[::-1] * np.where(np.arange(40) % 2, 1, -1)[:, None])
    assert np.all(np.sum(c[1:] * c[:-1], axis=1) >= 0)


def test_geometry_placements_equal_pinocchio(panda, rng):
    model, gmodel = panda.model, panda.visual_model
    data, gdata = model.createData(), gmodel.createData()
    qs = [pin.randomConfiguration(model) for _ in range(3)]
    oMi = dual_geometry.pinocchio_placements(model)(np.array(qs))            # (3, njoints, 4, 4)
    names, parents, placements, scales = vrobot.geometry_arrays(gmodel)
    oMg = G.geometry_placements(oMi, parents, placements, scales)   # batched
    for t, q in enumerate(qs):
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, gmodel, gdata)
        for k in range(len(names)):
            assert np.allclose(oMg[t, k], gdata.oMg[k].homogeneous, atol=VIZ_EXACT)
    with pytest.raises(ValueError, match="joint"):
        G.geometry_placements(oMi[:, :3], parents, placements)


def test_tube_and_sphere_meshes():
    P = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 1, 1.0]])
    V, F = G.tube_mesh(P, 0.01, sides=8, closed_joints=False)
    assert V.shape == (3 * 16, 3) and F.shape == (3 * 16, 3) and F.max() == len(V) - 1
    # every ring vertex is at the tube radius from its segment
    for s in range(3):
        a, b = P[s], P[s + 1]
        seg = V[16 * s:16 * (s + 1)]
        t = np.clip((seg - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
        dist = np.linalg.norm(seg - (a + t[:, None] * (b - a)), axis=1)
        assert np.allclose(dist, 0.01)
    C = np.array([[0, 0, 0], [2, 0, 0.0]])
    V, F = G.sphere_mesh(C, 0.5)
    blocks = V.reshape(2, -1, 3)
    assert np.allclose(blocks.mean(axis=1), C, atol=1e-12)
    assert np.allclose(np.linalg.norm(blocks - C[:, None], axis=2), 0.5)


def test_colors():
    assert G.color_int("magenta") == 0xFF00FF and G.color_int((0, 1.0, 0)) == 0x00FF00
    assert G.as_rgba(0x102030, 0.5) == pytest.approx((16 / 255, 32 / 255, 48 / 255, 0.5))
    for bad in ("nocolour", (2.0, 0, 0), 0x1000000):
        with pytest.raises(ValueError):
            G.as_rgba(bad)


# --- overlays on the fake ------------------------------------------------------------------
OV = vviewer.OVERLAY_ROOT


def test_draw_line_node_transform_and_cylinder(viewer, fake):
    path = viewer.draw_line("l1", [0.3, 0.5, 0.2], [0, 2.0, 0], length=1.5, radius=0.01)
    assert path == f"{OV}/l1"
    T = fake.transforms[f"{OV}/l1/line"]
    assert np.allclose(T[:3, 1], [0, 1, 0]) and np.allclose(T[:3, 3], [0.3, 0, 0.2])
    geom = fake.objects[f"{OV}/l1/line"]["geometries"][0]
    assert geom["type"] == "CylinderGeometry"
    assert geom["height"] == 1.5 and geom["radiusTop"] == geom["radiusBottom"] == 0.01
    mat = fake.objects[f"{OV}/l1/line"]["materials"][0]
    assert mat["color"] == 0xFF00FF
    assert fake.properties[f"{OV}/l1"] == {"visible": True}


def test_plucker_line_is_the_same_line(viewer, fake, rng):
    p, d = rng.normal(size=3), rng.normal(size=3)
    viewer.draw_line("a", p, d)
    viewer.draw_plucker_line("b", d, np.cross(p, d))
    Ta, Tb = fake.transforms[f"{OV}/a/line"], fake.transforms[f"{OV}/b/line"]
    assert np.allclose(Ta[:3, 3], Tb[:3, 3]) and np.allclose(Ta[:3, 1], Tb[:3, 1])


def test_arrow_tip_and_head(viewer, fake):
    o, vec = np.array([0.1, 0.2, 0.3]), np.array([0.0, 0.3, 0.4])
    viewer.draw_arrow("a", o, vec, radius=0.01)
    shaft = fake.transforms[f"{OV}/a/shaft"]
    head = fake.transforms[f"{OV}/a/head"]
    hgeom = fake.objects[f"{OV}/a/head"]["geometries"][0]
    sgeom = fake.objects[f"{OV}/a/shaft"]["geometries"][0]
    u = vec / np.linalg.norm(vec)
    assert hgeom["radiusTop"] == 0 and hgeom["radiusBottom"] == pytest.approx(0.025)
    tip = head[:3, 3] + 0.5 * hgeom["height"] * head[:3, 1]
    base = shaft[:3, 3] - 0.5 * sgeom["height"] * shaft[:3, 1]
    assert np.allclose(tip, o + vec) and np.allclose(base, o)
    assert np.allclose(head[:3, 1], u) and np.allclose(shaft[:3, 1], u)
    assert sgeom["height"] + hgeom["height"] == pytest.approx(np.linalg.norm(vec))
    with pytest.raises(ValueError, match="non-zero"):
        viewer.draw_arrow("z", o, np.zeros(3))


def test_triad_node_transform_is_the_given_pose(viewer, fake, rng):
    T = rand_pose(rng)
    viewer.draw_triad("frame", T, scale=0.2)
    assert np.array_equal(fake.transforms[f"{OV}/frame"], T)
    for k, axis in enumerate("xyz"):
        head = fake.transforms[f"{OV}/frame/{axis}/head"]
        assert np.allclose(head[:3, 1], np.eye(3)[k])              # local axis
        mat = fake.objects[f"{OV}/frame/{axis}/head"]["materials"][0]
        assert mat["color"] == overlays.AXIS_COLORS[k]


def test_triads_batch(viewer, fake, rng):
    Ts = np.array([rand_pose(rng) for _ in range(4)])
    viewer.draw_triads("frames", Ts)
    for i in range(4):
        assert np.array_equal(fake.transforms[f"{OV}/frames/{i}"], Ts[i])


def _mesh_vertices(fake, path):
    import meshcat.geometry as mg

    geom = fake.object_commands[path].object.geometry
    assert isinstance(geom, mg.TriangularMeshGeometry)
    return geom.vertices.astype(float)


@pytest.mark.parametrize("pitch", [0.0, 0.05, -0.03])
def test_screw_axis_helix_has_the_pitch(viewer, fake, pitch):
    point, u = np.array([0.2, 0.1, 0.0]), np.array([0.0, 0.0, 1.0])
    viewer.draw_screw_axis("s", point, u, pitch, length=1.0, helix_radius=0.05, turns=1.0)
    line = fake.transforms[f"{OV}/s/line"]
    assert np.allclose(line[:3, 1], u) and np.allclose(line[:3, 3], [0.2, 0.1, 0])
    V = _mesh_vertices(fake, f"{OV}/s/helix")
    rel = V - point
    radial = np.linalg.norm(rel[:, :2], axis=1)
    tube_r = 0.6 * 0.004
    assert np.all(np.abs(radial - 0.05) <= tube_r + VIZ_FLOAT32)
    # one turn: the helix rises 2π·pitch along the axis (plus the tube's thickness)
    height = np.ptp(rel @ u)
    assert height == pytest.approx(2 * np.pi * abs(pitch) + 2 * tube_r, abs=2 * tube_r)
    assert f"{OV}/s/helix_head" in fake.objects
    # the centreline itself advances ``pitch`` per radian about the axis
    c = G.helix_points(point, u, pitch, 0.05, turns=1.0, n=50) - point
    theta = np.unwrap(np.arctan2(c[:, 1], c[:, 0]))
    assert np.allclose(np.diff(c[:, 2]) / np.diff(theta), pitch)


def test_screw_axis_pure_translation(viewer, fake):
    viewer.draw_screw_axis("t", [0, 0, 0], [1, 0, 0], np.inf)
    assert f"{OV}/t/translation/head" in fake.objects
    assert f"{OV}/t/helix" not in fake.objects


def test_twist_parts_and_spatial_twist(viewer, fake):
    viewer.draw_twist("w", [0, 1, 0], [0, 0, 1], angular=2.0, linear=0.5, scale_linear=0.2)
    shaft = fake.objects[f"{OV}/w/linear/shaft"]["geometries"][0]["height"]
    head = fake.objects[f"{OV}/w/linear/head"]["geometries"][0]["height"]
    assert shaft + head == pytest.approx(0.1)
    assert {f"{OV}/w/angular", f"{OV}/w/angular_head"} <= set(fake.objects)
    viewer.draw_twist("r", [0, 1, 0], [0, 0, 1], angular=1.0, linear=0.0)
    assert f"{OV}/r/linear/shaft" not in fake.objects
    # ω + εv with v at the origin: the same axis as the screw form
    omega = np.array([0, 0, 2.0])
    v = -np.cross(omega, [0, 1, 0]) + 0.25 * omega
    viewer.draw_spatial_twist("s", omega, v)
    assert np.allclose(fake.transforms[f"{OV}/s/line"], fake.transforms[f"{OV}/w/line"])
    assert np.allclose(fake.transforms[f"{OV}/s/linear/head"],
                       fake.transforms[f"{OV}/w/linear/head"])


def test_path_and_markers(viewer, fake):
    P = np.c_[np.linspace(0, 1, 20), np.sin(np.linspace(0, 3, 20)), np.zeros(20)]
    viewer.draw_path("p", P, markers=True, radius=0.005)
    V = _mesh_vertices(fake, f"{OV}/p/tube")
    # every tube vertex is close to the polyline
    d = np.min(np.linalg.norm(V[:, None, :] - P[None, :, :], axis=2), axis=1)
    seglen = np.max(np.linalg.norm(np.diff(P, axis=0), axis=1))
    assert np.all(d <= seglen / 2 + 0.005 + VIZ_FLOAT32)
    M = _mesh_vertices(fake, f"{OV}/p/markers").reshape(20, -1, 3)
    assert np.allclose(M.mean(axis=1), P, atol=VIZ_FLOAT32)
    viewer.draw_path("l", P, style="line")
    assert fake.objects[f"{OV}/l/line"]["object"]["type"] == "Line"
    viewer.draw_markers("m", P[:3], radius=0.02)
    S = _mesh_vertices(fake, f"{OV}/m/spheres").reshape(3, -1, 3)
    assert np.allclose(S.mean(axis=1), P[:3], atol=VIZ_FLOAT32)
    viewer.draw_markers("pts", P[:3], style="points")
    assert fake.objects[f"{OV}/pts/points"]["object"]["type"] == "Points"
    with pytest.raises(ValueError):
        viewer.draw_path("bad", P[:1])


def test_toggles_redraw_delete(viewer, fake):
    viewer.draw_line("screws/j1", [0, 0, 0], [0, 0, 1])
    viewer.draw_line("screws/j2", [1, 0, 0], [0, 0, 1])
    viewer.draw_triad("ee", np.eye(4))
    assert viewer.overlay_names == ["screws/j1", "screws/j2", "ee"]
    viewer.set_overlay_visible("ee", False)
    assert fake.properties[f"{OV}/ee"]["visible"] is False
    assert viewer.toggle_overlay("ee") is True
    assert fake.properties[f"{OV}/ee"]["visible"] is True
    viewer.set_overlay_visible("screws", False)              # a group
    assert fake.properties[f"{OV}/screws"]["visible"] is False
    assert f"{OV}/screws/j1" not in fake.properties or \
        fake.properties[f"{OV}/screws/j1"]["visible"] is True  # own flag untouched
    assert not viewer.overlay_visible("screws/j1")           # hidden through its group
    assert not viewer.overlay_visible("screws")
    assert viewer.toggle_overlay("screws") is True and viewer.overlay_visible("screws/j2")
    assert viewer.overlay_names == ["screws/j1", "screws/j2", "ee"]
    viewer.set_overlay_visible("screws", False)
    viewer.set_overlays_visible(False)
    assert fake.properties[OV]["visible"] is False
    with pytest.raises(KeyError):
        viewer.set_overlay_visible("nothing", True)
    with pytest.raises(ValueError):
        viewer.draw_line("bad name", [0, 0, 0], [1, 0, 0])
    # a redraw replaces the old children
    viewer.draw_arrow("ee", [0, 0, 0], [1, 0, 0])
    assert f"{OV}/ee/x/head" not in fake.objects and f"{OV}/ee/head" in fake.objects
    viewer.draw_line("hidden", [0, 0, 0], [1, 0, 0], visible=False)
    assert fake.properties[f"{OV}/hidden"]["visible"] is False
    viewer.delete_overlay("screws")
    assert not [p for p in fake.node_paths() if p.startswith(f"{OV}/screws")]
    assert viewer.overlay_names == ["ee", "hidden"]
    viewer.clear_overlays()
    assert not [p for p in fake.node_paths() if p.startswith(f"{OV}/")]


def test_camera_background_grid(viewer, fake):
    viewer.set_camera([1.0, 2.0, 3.0], zoom=1.5)
    assert fake.properties["/Cameras/default/rotated/<object>"] == {
        "position": [1.0, 3.0, -2.0], "zoom": 1.5}
    viewer.set_background((0.2, 0.2, 0.2))
    viewer.show_grid(False)
    viewer.show_axes(False)
    assert fake.properties["/Background"]["top_color"] == [0.2, 0.2, 0.2]
    assert fake.properties["/Grid"] == {"visible": False}
    assert fake.properties["/Axes"] == {"visible": False}


# --- robots and animation on the fake ----------------------------------------------------------
def test_robot_nodes_and_placements(viewer, fake, panda, panda_fk):
    q = pin.randomConfiguration(panda.model)
    oMi = panda_fk(q)[0]
    robot = viewer.add_robot(panda.model, panda.visual_model, name="panda")
    sent = robot.set_joint_placements(oMi)
    data, gdata = panda.model.createData(), panda.visual_model.createData()
    pin.forwardKinematics(panda.model, data, q)
    pin.updateGeometryPlacements(panda.model, data, panda.visual_model, gdata)
    assert len(robot.node_paths) == panda.visual_model.ngeoms
    for k, path in enumerate(robot.node_paths):
        assert path == f"{vviewer.ROBOT_ROOT}/panda/visuals/{panda.visual_model.geometryObjects[k].name}"
        assert path in fake.objects                            # the mesh was loaded
        assert np.allclose(fake.transforms[path], gdata.oMg[k].homogeneous, atol=VIZ_EXACT)
        assert np.array_equal(fake.transforms[path], sent[k])
    assert fake.objects[robot.node_paths[0]]["object"]["type"] == "_meshfile_object"
    robot.set_visible(False)
    assert fake.properties[robot.visuals_path]["visible"] is False
    with pytest.raises(ValueError, match=r"\(\.\.\., 10, 4, 4\)"):
        robot.set_joint_placements(oMi[:-1])


def test_ghost_robot_is_translucent_geometry_only(viewer, fake, panda, panda_fk):
    ghost = viewer.add_robot(panda.model, panda.visual_model, name="ghost", color=0x80C0FF,
                             opacity=0.3)
    obj = fake.objects[ghost.node_paths[0]]
    assert obj["geometries"][0]["type"] == "_meshfile" and obj["geometries"][0]["format"] == "dae"
    mat = obj["materials"][0]
    assert mat["opacity"] == 0.3 and mat["transparent"] is True and mat["color"] == 0x80C0FF


def test_animation_keyframes_read_back(viewer, fake, panda, panda_fk):
    T = 7
    Q = trajectory.SmoothSweep(panda.model, n=T).configurations
    oMi = panda_fk(Q)
    robot = viewer.add_robot(panda.model, panda.visual_model)
    ghost = viewer.add_robot(panda.model, panda.visual_model, name="ghost", opacity=0.3)
    ee = oMi[:, -1]
    viewer.animate(robot, oMi, fps=12, ghost=ghost, ghost_joint_placements=oMi[::-1],
                   ee_placements=ee, play=False)
    html = fake.static_html()
    commands = static_html.read_scene_commands(html)
    anim = static_html.scene_animation(commands)
    oMg = robot.geometry_placements(oMi)
    ngeom = len(robot.node_paths)
    assert len(anim) == 2 * ngeom + 1
    for k, path in enumerate(robot.node_paths):
        node = anim[path]
        assert node.fps == 12 and len(node.frames) == T
        assert np.allclose(node.times, np.arange(T) / 12)
        assert np.allclose(node.matrices, oMg[:, k], atol=VIZ_ANIMATION)
        # the static pose is frame 0
        assert np.allclose(static_html.scene_transforms(commands)[path], oMg[0, k], atol=VIZ_EXACT)
    goMg = ghost.geometry_placements(oMi[::-1])
    assert np.allclose(anim[ghost.node_paths[3]].matrices, goMg[:, 3], atol=VIZ_ANIMATION)
    assert np.allclose(anim[f"{OV}/ee"].matrices, ee, atol=VIZ_ANIMATION)
    options = [c for c in commands if c["type"] == "set_animation"][0]["options"]
    assert options == {"play": False, "repetitions": 1}
    with pytest.raises(ValueError):
        viewer.animate(robot, oMi[0])
    with pytest.raises(ValueError):
        viewer.animate(robot, oMi, ee_placements=ee[:-1])


def test_animation_of_scaled_mesh_keeps_rigid_tracks(rng):
    from dualkin.viz.scene.animation import build_animation, rigid_part

    fake = FakeVisualizer()
    Ts = np.array([rand_pose(rng) for _ in range(5)])
    scaled = Ts @ np.diag([2.0, 3.0, 0.5, 1.0])
    assert np.allclose(rigid_part(scaled), Ts)
    fake.set_animation(build_animation(fake, {"/a": scaled}, fps=10))
    node = static_html.scene_animation(static_html.read_scene_commands(fake.static_html()))["/a"]
    assert np.allclose(node.matrices, Ts, atol=VIZ_ANIMATION)


# --- static HTML ---------------------------------------------------------------------------
def test_static_html_is_self_contained_and_readable(viewer, fake, rng):
    T = rand_pose(rng)
    viewer.draw_triad("f", T)
    viewer.set_overlay_visible("f", False)
    html = viewer.static_html()
    assert "MeshCat.Viewer" in html and len(html) > 500_000        # main.min.js inlined
    assert static_html.external_references(html) == []
    assert "<script src" not in html
    cmds = static_html.read_scene_commands(html)
    assert len(cmds) == static_html.count_scene_commands(html)
    assert np.array_equal(static_html.scene_transforms(cmds)[f"{OV}/f"], T)
    assert static_html.scene_properties(cmds)[f"{OV}/f"] == {"visible": False}
    assert set(static_html.scene_objects(cmds)) >= {f"{OV}/f/x/head", f"{OV}/f/z/shaft"}
    # the reader finds references when there are some
    assert static_html.external_references('<script src="https://cdn.x/three.js"></script>') == [
        "https://cdn.x/three.js"]


def test_export_html_errors_name_the_path(viewer, tmp_path):
    viewer.draw_line("l", [0, 0, 0], [1, 0, 0])
    out = viewer.export_html(tmp_path / "scene.html")
    assert out.read_text().count('fetch("data:') == static_html.count_scene_commands(out.read_text())
    for bad in (tmp_path / "missing-dir" / "scene.html", tmp_path):
        with pytest.raises(viz.ExportError, match=str(bad)):
            viewer.export_html(bad)


def test_render_png_without_chromium_names_the_package(tmp_path):
    html = tmp_path / "s.html"
    html.write_text("<html></html>")
    with pytest.raises(viz.ChromiumNotFoundError, match="Debian package 'chromium'"):
        viz.render_png(html, tmp_path / "s.png", executable="/nonexistent/chromium")
    with pytest.raises(viz.ChromiumNotFoundError, match="chromium"):
        vpng.render_png_cli(html, tmp_path / "s.png", executable="/nonexistent/chromium")


def test_sweep_respects_limits_and_frames(panda, panda_fk):
    model = panda.model
    Q = trajectory.SmoothSweep(model, n=12, amplitude=2.0).configurations
    assert Q.shape == (12, model.nq)
    assert np.all(Q >= model.lowerPositionLimit) and np.all(Q <= model.upperPositionLimit)
    assert np.all(np.ptp(Q, axis=0) > 0)                       # every joint moves
    # frame 0 is q0, clipped into the limits (panda's neutral has q4 = 0 > upper -0.0698)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    assert np.array_equal(Q[0], np.clip(pin.neutral(model), lo, hi))
    oMi = panda_fk(Q)
    fid = model.getFrameId("panda_hand_tcp")
    f = model.frames[fid]
    oMf = oMi[:, f.parentJoint] @ f.placement.homogeneous
    data = model.createData()
    for t in (0, 7):
        pin.framesForwardKinematics(model, data, Q[t])
        assert np.allclose(oMf[t], data.oMf[fid].homogeneous, atol=VIZ_EXACT)


# --- joint trajectories ----------------------------------------------------------------------
def fd_velocity(model, traj, t, h=1e-5):
    """Central difference of q(t) on the configuration manifold (Pinocchio's difference)."""
    return np.array([pin.difference(model, traj.q(s - h), traj.q(s + h)) / (2 * h) for s in t])


@pytest.mark.parametrize("name", ["panda", "floating", "all_joints"])
def test_trajectories_velocity_is_the_derivative(name):
    model = load(name, geometry=False).model
    sweep = trajectory.SmoothSweep(model, n=16, fps=8, amplitude=0.7)
    keys = trajectory.KeyframeTrajectory(model, sweep.configurations[::3], fps=4)
    for traj in (sweep, keys):
        # away from the knots (the spline is C1, not C2, there)
        t = traj.times[:-1] + 0.37 / traj.fps
        assert np.abs(fd_velocity(model, traj, t) - traj.v(t)).max() < VIZ_TRAJECTORY_FD
        Qk = traj.q(traj.times)
        assert max(np.abs(pin.difference(model, a, b)).max()
                   for a, b in zip(Qk, traj.configurations)) < VIZ_EXACT
    # the spline's velocity is continuous at the key frames
    kn = keys.times[1:-1]
    assert np.abs(keys.v(kn - 1e-9) - keys.v(kn + 1e-9)).max() < 1e-6
    # the sweep's loop closes: one more frame would be frame 0
    assert np.abs(pin.difference(model, sweep._q(sweep.period), sweep.q0)).max() < VIZ_EXACT


def test_trajectory_input_errors(panda):
    model = panda.model
    with pytest.raises(ValueError, match=r"\(K, nq = 9\)"):
        trajectory.KeyframeTrajectory(model, np.zeros((4, 3)))
    with pytest.raises(ValueError, match="at least 2"):
        trajectory.KeyframeTrajectory(model, np.zeros((1, 9)))
    with pytest.raises(ValueError, match="NaN"):
        trajectory.KeyframeTrajectory(model, np.full((3, 9), np.nan))
    with pytest.raises(ValueError, match="fps"):
        trajectory.SmoothSweep(model, fps=0)
    with pytest.raises(ValueError, match="times must lie"):
        trajectory.SmoothSweep(model, n=4).q(10.0)
    assert isinstance(trajectory.as_trajectory(model, np.zeros((3, 9))), trajectory.KeyframeTrajectory)
    assert isinstance(trajectory.as_trajectory(model, None), trajectory.SmoothSweep)


# --- the dual scene against Pinocchio --------------------------------------------------------------
@pytest.fixture(scope="module")
def panda_robot():
    return load("panda")


@pytest.fixture(scope="module")
def animated_scene(panda_robot):
    return viz.compute_dual_geometry(panda_robot, animate=True, n=12, fps=20)


@pytest.fixture(scope="module")
def static_scene(panda_robot):
    rng = np.random.default_rng(7)
    q = pin.randomConfiguration(panda_robot.model)
    return viz.compute_dual_geometry(panda_robot, q, v=rng.normal(size=9))


def pinocchio_frames(model, Q, V, fid):
    """(oMi (K, nj, 4, 4), oMf (K, 4, 4), WORLD frame velocity (K, 6) [v, ω]) from Pinocchio."""
    data = model.createData()
    oMi, oMf, vel = [], [], []
    for q, v in zip(Q, V):
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        oMi.append([M.homogeneous for M in data.oMi])
        oMf.append(data.oMf[fid].homogeneous)
        vel.append(pin.getFrameVelocity(model, data, fid, pin.WORLD).vector)
    return np.array(oMi), np.array(oMf), np.array(vel)


@pytest.mark.parametrize("which", ["static", "animated"])
def test_scene_placements_and_twists_equal_pinocchio(which, static_scene, animated_scene):
    sc = static_scene if which == "static" else animated_scene
    oMi, oMf, vel = pinocchio_frames(sc.model, sc.q, sc.v, sc.ee_frame)
    assert sc.ee_name == "panda_hand_tcp"
    assert np.abs(sc.joint_placements - oMi).max() < VIZ_EXACT
    assert np.abs(sc.ee_placements - oMf).max() < VIZ_EXACT
    assert np.abs(sc.ghost_placements - oMi).max() < VIZ_EXACT
    assert np.abs(sc.ee_velocity - vel[:, :3]).max() < VIZ_EXACT * 10
    assert np.abs(sc.ee_omega - vel[:, 3:]).max() < VIZ_EXACT * 10
    data = sc.model.createData()
    for k, (q, v) in enumerate(zip(sc.q, sc.v)):
        pin.forwardKinematics(sc.model, data, q, v)
        aligned = pin.getFrameVelocity(sc.model, data, sc.ee_frame, pin.LOCAL_WORLD_ALIGNED)
        assert np.abs(sc.ee_origin_velocity[k] - aligned.linear).max() < VIZ_EXACT * 10
    assert sc.errors["dual_fk_vs_pinocchio"] < VIZ_EXACT


def test_scene_screws_equal_pinocchio(static_scene):
    sc = static_scene
    # joint screw axes: Pinocchio's joint motion subspaces at the same placements
    ref = joint_screw_axes(sc.model, sc.ghost_placements[0])
    assert [a.joint for a in sc.joint_axes] == [r[0] for r in ref]
    for ax, (i, point, u, pitch) in zip(sc.joint_axes, ref):
        M = sc.ghost_placements[0, i]
        assert np.allclose(M[:3, :3] @ ax.local_direction, u, atol=VIZ_EXACT)
        assert np.allclose(ax.direction, u, atol=VIZ_EXACT)
        world_point = M[:3, :3] @ ax.local_point + M[:3, 3]
        assert np.linalg.norm(np.cross(world_point - point, u)) < VIZ_EXACT * 10  # same line
        assert ax.pitch == pitch or abs(ax.pitch - pitch) < VIZ_EXACT
    # displacement screw: Pinocchio's log6 of the end-effector pose, ξ = (v, ω)
    xi = pin.log6(pin.SE3(sc.ee_placements[0]))
    w, v = xi.angular, xi.linear
    alpha = np.linalg.norm(w)
    point, u, pitch = sc.displacement_screw(0)
    assert np.isclose(sc.ee_angle[0], alpha, atol=VIZ_EXACT)
    assert np.allclose(u, w / alpha, atol=1e-10)
    assert np.allclose(point, np.cross(w, v) / alpha**2, atol=1e-10)
    assert np.isclose(pitch, w @ v / alpha**2, atol=1e-10)
    # twist axis: the screw of Pinocchio's WORLD frame velocity
    _, _, vel = pinocchio_frames(sc.model, sc.q, sc.v, sc.ee_frame)
    lin, ang = vel[0, :3], vel[0, 3:]
    point, u, angular, linear = sc.twist_screw(0)
    assert np.isclose(angular, np.linalg.norm(ang)) and np.allclose(u * angular, ang)
    assert np.allclose(point, np.cross(ang, lin) / (ang @ ang), atol=1e-10)
    assert np.isclose(linear, u @ lin)
    # every point of the axis moves along it: v(p) = v0 + ω × p ∥ ω
    assert np.linalg.norm(np.cross(lin + np.cross(ang, point), ang)) < 1e-10


def test_scene_cayley_integration(animated_scene):
    from dualkin.cayley import cayley_inverse
    from dualkin.quaternion import DualQuaternion

    sc = animated_scene
    out = sc.integration
    assert sc.cayley_n == 3 and out.form.startswith("cayley") and out.method == "rk4"
    assert len(out.times) == (sc.n_frames - 1) * sc.substeps + 1
    assert np.allclose(out.times[::sc.substeps], sc.times)
    _, oMf, _ = pinocchio_frames(sc.model, sc.q, sc.v, sc.ee_frame)
    err = np.abs(sc.cayley_placements - oMf).max()
    assert err < VIZ_CAYLEY_INTEGRATION
    assert sc.errors["cayley_vs_dual_fk"] < VIZ_CAYLEY_INTEGRATION
    assert np.allclose(sc.cayley_path[::sc.substeps], oMf[:, :3, 3], atol=VIZ_CAYLEY_INTEGRATION)
    # the branch labels: the integrated coordinates are cayley_inverse on that branch
    K = sc.n_frames
    coords = out.coordinates[::sc.substeps]
    for k in range(K):
        q = DualQuaternion.from_matrix(sc.cayley_placements[k])
        vk = cayley_inverse(q, 3, int(sc.branches[k]))
        assert np.allclose(vk.real, coords.real[k], atol=1e-6), k
    # markers: every label change of the branch history, at the integrated position
    labels = np.asarray(out.branches)
    changes = np.flatnonzero(labels[1:] != labels[:-1]) + 1
    assert [m.time for m in sc.switches] == pytest.approx(out.times[changes].tolist())
    for m, j in zip(sc.switches, changes):
        assert (m.branch_from, m.branch_to) == (labels[j - 1], labels[j])
        assert np.allclose(m.position, sc.cayley_path[j])


def test_scene_branch_switches_of_a_spinning_joint():
    """Two full turns of an unbounded joint: the Cayley-3 chart must switch branch (the
    integrator's jump), besides the continuous crossings of the branch domains."""
    robot = load("continuous_chain")
    model = robot.model
    K = 24
    th = np.linspace(0, 4 * np.pi, K)
    Q = np.tile(np.array(pin.neutral(model)), (K, 1))
    iq = model.joints[2].idx_q                                # c_x, (cos θ, sin θ)
    Q[:, iq], Q[:, iq + 1] = np.cos(th), np.sin(th)
    sc = viz.compute_dual_geometry(robot, Q, fps=6, cayley=3)
    assert sc.animated and np.array_equal(sc.q, Q)               # the user's key frames
    kinds = [m.kind for m in sc.switches]
    assert "branch" in kinds and "crossing" in kinds
    assert sc.errors["cayley_vs_dual_fk"] < VIZ_CAYLEY_INTEGRATION
    for m in sc.switches:
        assert m.branch_from != m.branch_to
    ev = [e for e in sc.integration.switches if e.kind == "branch"]
    assert [m.time for m in sc.switches if m.kind == "branch"] == [e.time for e in ev]


def test_scene_input_errors(panda_robot):
    with pytest.raises(ValueError, match="unknown end-effector frame.*nope"):
        viz.compute_dual_geometry(panda_robot, frame="nope")
    with pytest.raises(ValueError, match="nq = 9"):
        viz.compute_dual_geometry(panda_robot, np.zeros(4))
    with pytest.raises(ValueError, match="static view"):
        viz.compute_dual_geometry(panda_robot, animate=True, n=3, v=np.zeros(9))
    with pytest.raises(ValueError, match="cayley"):
        viz.compute_dual_geometry(panda_robot, cayley=0)
    with pytest.raises(ValueError, match="unknown robot name 'nope'"):
        viz.compute_dual_geometry("nope")
    with pytest.raises(ValueError, match="visual_model"):
        viz.compute_dual_geometry(panda_robot.model)


# --- the dual scene drawn on the fake ---------------------------------------------------------------
OVERLAY_NAMES_STATIC = {"displacement_axis", "twist", "ee"}


def test_draw_scene_nodes_and_transforms(static_scene, panda_robot):
    fake = FakeVisualizer()
    vw = viz.Viewer(viewer=fake)
    paths = viz.draw_dual_geometry(vw, static_scene)
    sc = static_scene
    model = sc.model
    axes = {f"joint_axes/{model.names[a.joint]}" for a in sc.joint_axes}
    frames = {f"joint_frames/{model.names[j]}" for j in range(1, model.njoints)}
    assert set(vw.overlay_names) == axes | frames | OVERLAY_NAMES_STATIC
    assert len(axes) == 9 and fake.animation is None
    assert fake.properties[f"{vviewer.OVERLAY_ROOT}/joint_frames"]["visible"] is False  # group
    assert not any(vw.overlay_visible(f) for f in frames)
    assert all(vw.overlay_visible(n) for n in axes | OVERLAY_NAMES_STATIC)
    # robot meshes at the dual-FK placements == Pinocchio's geometry placements
    data, gdata = model.createData(), panda_robot.visual_model.createData()
    pin.forwardKinematics(model, data, sc.q[0], sc.v[0])
    pin.updateFramePlacements(model, data)
    pin.updateGeometryPlacements(model, data, panda_robot.visual_model, gdata)
    robot = vw.robots["robot"]
    for k, path in enumerate(robot.node_paths):
        assert path.startswith(f"{vviewer.ROBOT_ROOT}/robot/visuals/")
        assert np.allclose(fake.transforms[path] @ np.diag([*1 / robot.scales[k], 1]),
                           gdata.oMg[k].homogeneous, atol=VIZ_EXACT)
    # the ghost: collision geometry, translucent
    ghost = vw.robots["ghost"]
    cdata = panda_robot.collision_model.createData()
    pin.updateGeometryPlacements(model, data, panda_robot.collision_model, cdata)
    assert len(ghost.node_paths) == panda_robot.collision_model.ngeoms
    for k, path in enumerate(ghost.node_paths):
        assert np.allclose(fake.transforms[path] @ np.diag([*1 / ghost.scales[k], 1]),
                           cdata.oMg[k].homogeneous, atol=VIZ_EXACT)
    assert fake.objects[ghost.node_paths[0]]["materials"][0]["opacity"] < 1
    # joint axes: node = oMi, the child line along the joint axis (Pinocchio's)
    for i, point, u, pitch in joint_screw_axes(model, [M.homogeneous for M in data.oMi]):
        node = f"{vviewer.OVERLAY_ROOT}/joint_axes/{model.names[i]}"
        assert np.allclose(fake.transforms[node], data.oMi[i].homogeneous, atol=VIZ_EXACT)
        line = fake.transforms[node] @ fake.transforms[f"{node}/line"]
        assert np.allclose(np.abs(line[:3, 1] @ u), 1.0, atol=VIZ_EXACT)
        assert np.linalg.norm(np.cross(line[:3, 3] - point, u)) < 1e-10
        assert (f"{node}/helix" in fake.objects) == np.isfinite(pitch)
    for j in range(1, model.njoints):                     # joint frames: triads at oMi
        node = f"{vviewer.OVERLAY_ROOT}/joint_frames/{model.names[j]}"
        assert np.allclose(fake.transforms[node], data.oMi[j].homogeneous, atol=VIZ_EXACT)
    # the end-effector triad == Pinocchio's oMf; the displacement and twist lines
    fid = sc.ee_frame
    assert np.allclose(fake.transforms[paths["ee"]], data.oMf[fid].homogeneous, atol=VIZ_EXACT)
    xi = pin.log6(data.oMf[fid])
    line = fake.transforms[f"{paths['displacement_axis']}/line"]
    w = xi.angular / np.linalg.norm(xi.angular)
    assert np.allclose(line[:3, 1], w, atol=1e-10)
    assert np.allclose(line[:3, 3], np.cross(xi.angular, xi.linear) / (xi.angular @ xi.angular),
                       atol=1e-10)
    vel = pin.getFrameVelocity(model, data, fid, pin.WORLD)
    line = fake.transforms[f"{paths['twist']}/line"]
    assert np.allclose(line[:3, 1], vel.angular / np.linalg.norm(vel.angular), atol=1e-10)
    with pytest.raises(ValueError, match="unknown overlays"):
        viz.draw_dual_geometry(vw, sc, overlays=["nope"])
    shown = viz.Viewer(viewer=FakeVisualizer())
    viz.draw_dual_geometry(shown, sc, overlays=["joint_frames"])          # named: shown
    assert "visible" not in shown.vis.properties.get(f"{vviewer.OVERLAY_ROOT}/joint_frames", {})


@pytest.mark.parametrize("name", ["planar", "spherical", "mimic"])
def test_draw_scene_of_project_robots(name):
    """The project's robots (URDF and MJCF, primitive shapes, a mimic model) on the fake:
    every visual and collision geometry placed as Pinocchio places it."""
    robot = load(name, mimic=name == "mimic")
    sc = viz.compute_dual_geometry(robot, animate=True, n=4, fps=2)
    fake = FakeVisualizer()
    vw = viz.Viewer(viewer=fake)
    viz.draw_dual_geometry(vw, sc)
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, sc.q[0])
    for gm, visual in ((robot.visual_model, vw.robots["robot"]),
                       (robot.collision_model, vw.robots["ghost"])):
        gdata = gm.createData()
        pin.updateGeometryPlacements(model, data, gm, gdata)
        assert len(visual.node_paths) == gm.ngeoms > 0
        for k, path in enumerate(visual.node_paths):
            assert path in fake.objects
            M = fake.transforms[path] @ np.diag([*1 / visual.scales[k], 1])
            assert np.allclose(M, gdata.oMg[k].homogeneous, atol=VIZ_EXACT), path
    assert fake.animation is not None
    assert sc.errors["cayley_vs_dual_fk"] < VIZ_CAYLEY_INTEGRATION


def test_animation_export_equals_batched_dual_fk(animated_scene, tmp_path):
    from dualkin.bridge.model import DualModel

    sc = animated_scene
    with viz.Viewer(offline=True) as vw:
        paths = viz.draw_dual_geometry(vw, sc, play=False)
        html = vw.export_html(tmp_path / "anim.html").read_text()
        robot, ghost = vw.robots["robot"], vw.robots["ghost"]
    cmds = static_html.read_scene_commands(html)
    anim = static_html.scene_animation(cmds)
    K = sc.n_frames
    assert K == 12 and all(len(a.frames) == K for a in anim.values())
    assert all(a.fps == 20 for a in anim.values())
    assert {"ee", "ee_cayley", "ee_path"} <= set(paths)
    # the played robot poses: batched dual FK of the key frames, computed here
    oMi = DualModel(sc.model).forward_kinematics(sc.q).placements.matrix()
    names, parents, placements, _ = vrobot.geometry_arrays(sc.visual_model)
    oMg = oMi[:, parents] @ placements                               # (K, ngeom, 4, 4)
    for k, path in enumerate(robot.node_paths):
        assert np.allclose(anim[path].matrices, oMg[:, k], atol=VIZ_ANIMATION)
    # ... and Pinocchio's, one configuration at a time (the ghost's placements)
    ref, oMf, _ = pinocchio_frames(sc.model, sc.q, sc.v, sc.ee_frame)
    gnames, gparents, gplacements, _ = vrobot.geometry_arrays(sc.ghost_model)
    goMg = ref[:, gparents] @ gplacements
    for k, path in enumerate(ghost.node_paths):
        assert np.allclose(anim[path].matrices, goMg[:, k], atol=VIZ_ANIMATION)
    assert np.allclose(anim[paths["ee"]].matrices, oMf, atol=VIZ_ANIMATION)
    assert np.allclose(anim[paths["ee_cayley"]].matrices, oMf, atol=VIZ_CAYLEY_INTEGRATION)
    for ax in sc.joint_axes:
        node = f"{vviewer.OVERLAY_ROOT}/joint_axes/{sc.model.names[ax.joint]}"
        assert np.allclose(anim[node].matrices, ref[:, ax.joint], atol=VIZ_ANIMATION)
    for j in range(1, sc.model.njoints):
        node = f"{vviewer.OVERLAY_ROOT}/joint_frames/{sc.model.names[j]}"
        assert np.allclose(anim[node].matrices, ref[:, j], atol=VIZ_ANIMATION)
    options = [c for c in cmds if c["type"] == "set_animation"][0]["options"]
    assert options["play"] is False
    # the integrated path and the branch markers are in the page
    objs = static_html.scene_objects(cmds)
    assert f"{paths['ee_path']}/tube" in objs
    if sc.switches:
        assert f"{paths['branch_switches']}/spheres" in objs


def test_robot_uses_dual_fk_and_ghost_pinocchio(panda_robot, monkeypatch):
    """Perturb Pinocchio's FK as the scene sees it: only the ghost moves."""
    real = dual_geometry.pinocchio_placements

    def shifted(model):
        fk = real(model)

        def f(Q):
            out = fk(Q)
            out[..., 0, 3] += 1.0
            return out

        return f

    q = pin.randomConfiguration(panda_robot.model)
    monkeypatch.setattr(dual_geometry, "pinocchio_placements", shifted)
    sc = viz.compute_dual_geometry(panda_robot, q)
    assert sc.errors["dual_fk_vs_pinocchio"] == pytest.approx(1.0)
    ref = real(panda_robot.model)(q)
    assert np.abs(sc.joint_placements - ref).max() < VIZ_EXACT
    fake = FakeVisualizer()
    vw = viz.Viewer(viewer=fake)
    viz.draw_dual_geometry(vw, sc)
    names, parents, placements, scales = vrobot.geometry_arrays(panda_robot.visual_model)
    expected = G.geometry_placements(ref[0], parents, placements, scales)
    got = np.array([fake.transforms[p] for p in vw.robots["robot"].node_paths])
    assert np.abs(got - expected).max() < VIZ_EXACT
    ghost = np.array([fake.transforms[p] for p in vw.robots["ghost"].node_paths])
    gn, gp, gpl, gs = vrobot.geometry_arrays(panda_robot.collision_model)
    assert np.allclose(ghost[:, 0, 3] - G.geometry_placements(ref[0], gp, gpl, gs)[:, 0, 3],
                       1.0)


def test_view_offline_and_errors(panda_robot, tmp_path):
    with viz.view(panda_robot, animate=True, n=5, substeps=4, html=tmp_path / "v.html") as vw:
        assert vw.url is None and vw.server is None
        anim = static_html.scene_animation(static_html.read_scene_commands((tmp_path / "v.html").read_text()))
        assert all(len(a.frames) == 5 for a in anim.values())
        assert vw.dual_geometry.n_frames == 5
        assert "/Cameras/default/rotated/<object>" in vw.vis.properties
    with pytest.raises(RuntimeError, match="closed"):
        vw.draw_line("x", [0, 0, 0], [1, 0, 0])
    # bad outputs are found before anything is computed (a bad robot name is not reached)
    for bad in (tmp_path / "missing" / "v.html", tmp_path):
        with pytest.raises(OSError, match="cannot write the HTML file"):
            viz.view("not-a-robot", html=bad)
    with pytest.raises(viz.ChromiumNotFoundError, match="Debian package 'chromium'"):
        viz.view("not-a-robot", png=tmp_path / "v.png", chromium="/nonexistent/chromium")
    with pytest.raises(ValueError, match="unknown robot"):
        viz.view("not-a-robot")
    with pytest.raises(ValueError, match="frame"):
        viz.view(panda_robot, frame="no_such_frame")


def test_cli_view_in_process(tmp_path, capsys):
    from dualkin import cli

    html = tmp_path / "p.html"
    code = cli.main(["view", "panda", "--animate", "--n", "4", "--substeps", "4", "--html",
                     str(html)])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "dual FK vs Pinocchio" in out and "Cayley-3 integration" in out
    assert f"wrote {html}" in out and "viewer:" not in out
    anim = static_html.scene_animation(static_html.read_scene_commands(html.read_text()))
    assert all(len(a.frames) == 4 for a in anim.values())
    cases = [
        (["view", "nope", "--html", str(html)], "unknown robot name 'nope'"),
        (["view", "planar", "--frame", "nope", "--html", str(html)], "no frame named 'nope'"),
        (["view", "panda", "--html", str(tmp_path / "no" / "x.html")], "does not exist"),
        (["view", "panda", "--png", str(tmp_path / "x.png"), "--chromium", "/no/chromium"],
         "install the Debian package 'chromium'"),
        (["view", "planar", "--q", "1", "2", "--html", str(html)], "needs 6 numbers"),
        (["view", "panda", "--n", "1", "--html", str(html)], "argument --n:"),
        (["view", "planar", "--trajectory", str(tmp_path / "none.npy"), "--html", str(html)],
         "cannot read"),
    ]
    for argv, message in cases:
        assert cli.main(argv) == 2, argv
        out, err = capsys.readouterr()
        assert message in err, (argv, err)
    np.save(tmp_path / "traj.npy", trajectory.SmoothSweep(load("planar", geometry=False).model, n=3).configurations)
    assert cli.main(["view", "planar", "--trajectory", str(tmp_path / "traj.npy"), "--substeps",
                     "4", "--html", str(html)]) == 0
    assert "3 key frames" in capsys.readouterr().out


def test_joint_screw_axes(panda, panda_fk):
    model = panda.model
    q = pin.randomConfiguration(model)
    oMi = panda_fk(q)[0]
    axes = joint_screw_axes(model, oMi)
    assert [a[0] for a in axes] == list(range(1, model.njoints))     # all 1-DoF
    for i, point, u, pitch in axes:
        kind = model.joints[i].shortname()
        S = np.asarray(model.joints[i].createData().S).reshape(6)   # [v, ω] local
        R = oMi[i, :3, :3]
        if kind.startswith("JointModelR"):                           # revolute: about z
            assert pitch == pytest.approx(0, abs=VIZ_EXACT)
            assert np.allclose(u, R @ S[3:], atol=VIZ_EXACT)
            assert np.allclose(u, oMi[i, :3, 2], atol=VIZ_EXACT)
            assert np.linalg.norm(np.cross(point - oMi[i, :3, 3], u)) < VIZ_EXACT * 100
        else:                                                        # prismatic fingers
            assert kind.startswith("JointModelP") and pitch == np.inf
            assert np.allclose(u, R @ S[:3] / np.linalg.norm(S[:3]), atol=VIZ_EXACT)


# --- the meshcat server ----------------------------------------------------------------------
def busy_port() -> tuple[socket.socket, int]:
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 0)
    s.bind(("127.0.0.1", 0))
    s.listen(1)
    return s, s.getsockname()[1]


def test_server_lifecycle_and_busy_ports():
    blocker, port = busy_port()
    try:
        with viz.MeshcatServer(http_port=port, zmq_port=port + 1) as srv:
            pid = srv.pid
            assert pid_alive(pid)
            assert srv.http_port > port                       # the busy one was skipped
            assert srv.web_url == f"http://127.0.0.1:{srv.http_port}/static/"
            with pytest.raises(viz.ServerError, match=f"port {srv.http_port}"):
                viz.MeshcatServer(http_port=srv.http_port, zmq_port=port + 200, port_tries=1)
            with pytest.raises(viz.ServerError, match=f"port {port}"):
                viz.MeshcatServer(http_port=port, zmq_port=port + 300, port_tries=1)
        assert wait_dead(pid, 5)
    finally:
        blocker.close()


def test_viewer_owns_its_server(rng):
    T = rand_pose(rng)
    with viz.Viewer() as v:
        pid = v.server.pid
        assert v.url.startswith("http://127.0.0.1:") and v.url.endswith("/static/")
        v.draw_triad("f", T)
        cmds = static_html.read_scene_commands(v.static_html())
        assert np.array_equal(static_html.scene_transforms(cmds)[f"{OV}/f"], T)
    assert v.closed and wait_dead(pid, 5)
    v.close()                                                  # idempotent


def test_server_scene_equals_offline_recorder(panda, panda_fk):
    """The in-process recorder writes the page the server would (same commands)."""
    oMi = panda_fk(pin.neutral(panda.model))[0]

    def build(v):
        v.add_robot(panda.model, panda.visual_model, joint_placements=oMi)
        v.draw_screw_axis("s", [0, 0, 0], [0, 0, 1], 0.1)
        v.draw_path("p", np.eye(3))
        v.set_overlay_visible("s", False)
        v.draw_line("gone", [0, 0, 0], [1, 0, 0])
        v.delete_overlay("gone")
        v.set_camera([1, 1, 1])
        return static_html.read_scene_commands(v.static_html())

    def strip(x):
        if isinstance(x, dict):
            return {k: strip(v) for k, v in x.items() if k not in ("uuid", "geometry",
                                                                    "material")}
        if isinstance(x, list):
            return [strip(v) for v in x]
        return x

    with viz.Viewer() as live:
        a = build(live)
    with viz.Viewer(offline=True) as off:
        b = build(off)
    assert [c["path"] for c in a] == [c["path"] for c in b]
    assert strip(a) == strip(b)


def test_connect_to_nothing_fails_fast():
    _, port = busy_port()                                     # a port with no ZMQ peer
    t0 = time.monotonic()
    with pytest.raises(viz.ServerError, match="no meshcat server"):
        viz.Viewer(zmq_url=f"tcp://127.0.0.1:{port}", timeout=0.5)
    assert time.monotonic() - t0 < 5


def test_server_ends_at_interpreter_exit_without_close():
    out = run_py("""
        from dualkin.viz import Viewer
        v = Viewer()
        print(v.server.pid, flush=True)
    """)
    assert out.returncode == 0, out.stderr
    assert wait_dead(int(out.stdout.split()[0]), 5)


def test_server_ends_when_its_parent_is_killed():
    """meshcat's own launcher leaves the server running after SIGKILL of the parent (it
    only has an atexit hook); ours exits via its parent watchdog."""
    proc = subprocess.Popen([sys.executable, "-c", textwrap.dedent("""
        import sys, time
        from dualkin.viz import MeshcatServer
        s = MeshcatServer()
        print(s.pid, flush=True)
        time.sleep(120)
    """)], stdout=subprocess.PIPE, text=True, env=env_with_src())
    pid = None
    try:
        pid = int(proc.stdout.readline())
        assert pid_alive(pid)
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        assert wait_dead(pid, PARENT_DEATH_GRACE), f"meshcat server {pid} outlived its parent"
    finally:
        proc.kill()
        proc.wait()
        proc.stdout.close()
        if pid is not None and pid_alive(pid):                # never leave an orphan behind
            os.kill(pid, signal.SIGKILL)


def test_notebook_html_embeds_the_static_page():
    import html as html_lib
    import re

    with viz.Viewer(offline=True) as v:
        v.draw_arrow("a", [0, 0, 0], [1, 0, 0])
        cell = v._repr_html_()
        src = re.search(r'srcdoc="([^"]*)"', cell).group(1)
        assert html_lib.unescape(src) == v.static_html()
        assert 'height: 250px' in v.notebook_html(250)
        with pytest.raises(ValueError, match="height"):
            v.notebook_html(0)


# --- framing: camera and ground grid ---------------------------------------------------------
def test_frame_points_is_the_nearest_camera_that_fits(rng):
    from dualkin.viz.scene.camera import CENTRING, project

    P = rng.normal(size=(200, 3)) * [0.3, 0.2, 0.5] + [0.4, -0.2, 0.6]
    for aspect in (4 / 3, 0.5, 2.0):
        cam = viz.frame_points(P, aspect=aspect, fill=0.8)
        back = (cam.position - cam.target) / np.linalg.norm(cam.position - cam.target)
        assert 0 < back[2] < np.sin(np.deg2rad(30))          # above the target, looking down
        xy, depth = project(cam, P, aspect)
        assert np.all(depth > 0) and np.abs(xy).max() <= 0.8 + 1e-9
        # the projections are centred, and the target is near the box centre
        np.testing.assert_allclose(0.5 * (xy.min(0) + xy.max(0)), 0.0, atol=CENTRING)
        assert np.linalg.norm(cam.target - 0.5 * (P.min(0) + P.max(0))) < 0.2 * np.ptp(P, 0).max()
        # nearest: 1 % closer and some point falls outside
        closer = viz.Camera(cam.target + 0.99 * (cam.position - cam.target), cam.target)
        assert np.abs(project(closer, P, aspect)[0]).max() > 0.8
    # the projection is the pinhole model: the target at the centre, a point on the right
    # edge of a 90°-wide view at x = 1
    xy, depth = project(cam, cam.target, 1.0)
    np.testing.assert_allclose(xy, 0.0, atol=1e-12)
    for bad in ({"aspect": 0.0}, {"fill": 1.5}, {"elevation": 0.0}):
        with pytest.raises(ValueError):
            viz.frame_points(P, **bad)
    with pytest.raises(ValueError, match="finite"):
        viz.frame_points(np.full((2, 3), np.nan))
    with pytest.raises(ValueError, match="differ"):
        viz.Camera((1.0, 1.0, 1.0), (1.0, 1.0, 1.0))


def test_grid_far_edge_fits_and_segments_are_short():
    from dualkin.viz.scene.camera import grid_half_size, project

    box = np.array([[x, y, z] for x in (0, 0.5) for y in (0, 0.5) for z in (0, 1.0)])
    cam = viz.frame_points(box, aspect=4 / 3)
    centre = np.array([0.25, 0.25])
    h = grid_half_size(cam, centre, 4 / 3, largest=50.0)
    assert 0 < h < 50.0
    corners = np.array([[centre[0] + sx * h, centre[1] + sy * h, 0.0]
                        for sx in (-1, 1) for sy in (-1, 1)])
    xy, depth = project(cam, corners, 4 / 3)
    farthest = np.argmax(depth)
    assert np.abs(xy[farthest]).max() <= 0.95 + 1e-6
    # and it is the largest that fits: 5 % more and a far corner or edge leaves the picture
    bigger = np.array([[centre[0] + sx * 1.05 * h, centre[1] + sy * 1.05 * h, 0.0]
                       for sx in np.linspace(-1, 1, 9) for sy in (-1, 1)]
                      + [[centre[0] + sx * 1.05 * h, centre[1] + sy * 1.05 * h, 0.0]
                         for sx in (-1, 1) for sy in np.linspace(-1, 1, 9)])
    xy, depth = project(cam, bigger, 4 / 3)
    assert np.abs(xy[depth >= np.median(depth)]).max() > 0.95
    fake = FakeVisualizer()
    with viz.Viewer(viewer=fake) as v:
        v.draw_ground_grid((0.2, -0.1), 1.0, spacing=0.25)
        obj = fake.objects["/dualkin/ground/lines"]
        assert obj["object"]["type"] == "LineSegments"
        packed = obj["geometries"][0]["data"]["attributes"]["position"]["array"]
        assert packed.type == 23                              # msgpack ext: float32 array
        P = np.frombuffer(packed.data, dtype=np.float32).astype(float).reshape(-1, 2, 3)
        lengths = np.linalg.norm(P[:, 1] - P[:, 0], axis=1)
        assert lengths.max() <= 0.25 + 1e-6 and lengths.min() > 0
        assert np.allclose(P[..., 2], 0.0)
        assert P[..., 0].min() == pytest.approx(-0.8) and P[..., 0].max() == pytest.approx(1.2)
        assert fake.properties["/Grid"]["visible"] is False      # meshcat's long lines hidden
        v.show_grid(False)
        assert fake.properties["/dualkin/ground"]["visible"] is False
    with pytest.raises(ValueError, match="half_size"):
        viz.Viewer(viewer=FakeVisualizer()).draw_ground_grid((0, 0), 0.0)


def test_set_camera_with_a_target_moves_the_scene_root(viewer, fake):
    viewer.set_camera((1.0, 2.0, 3.0), target=(0.5, 0.25, 0.125))
    np.testing.assert_allclose(fake.transforms["/dualkin"][:3, 3], [-0.5, -0.25, -0.125])
    # the camera sits at position - target, in three.js' y-up coordinates
    assert fake.properties["/Cameras/default/rotated/<object>"]["position"] == [
        0.5, 2.875, -1.75]
    assert fake.properties["/Axes"]["visible"] is False
    with pytest.raises(ValueError, match="position"):
        viewer.set_camera((1.0, 2.0))


def test_view_frames_the_whole_animation(panda_robot):
    from dualkin.viz.scene.camera import project

    with viz.view(panda_robot, animate=True, n=6, fps=3, width=640, height=480) as v:
        points = v.robots["robot"].bounding_points(v.dual_geometry.joint_placements)
        assert points.shape == (6, len(v.robots["robot"].node_paths) * 26, 3)
        xy, depth = project(v.camera, points, 640 / 480)
        assert np.all(depth > 0) and np.abs(xy).max() <= 0.9 + 1e-9
        assert np.abs(xy).max() > 0.85                       # and it is tight
        assert v.camera.target[2] > 0.1                      # aimed at the robot, not the floor


def test_view_of_an_ik_solve(tmp_path):
    """view(ik_target=T): the robot animated through the solve's iterates, ending at a q
    whose frame Pinocchio places at T; the target triad and the iterates are overlays."""
    from dualkin.robots import load

    ur5 = load("ur5")
    model = ur5.model
    data = model.createData()
    fid = model.getFrameId("tool0")
    q_goal = pin.randomConfiguration(model)
    pin.framesForwardKinematics(model, data, q_goal)
    T = data.oMf[fid].homogeneous
    q_seed = pin.randomConfiguration(model)
    fake = FakeVisualizer()
    with viz.view(ur5, q_seed, frame="tool0", ik_target=T, viewer=viz.Viewer(viewer=fake)) as v:
        geo = v.dual_geometry
        assert v.ik.success[0] and geo.animated and geo.n_frames >= 2
        np.testing.assert_allclose(geo.q[0], np.clip(q_seed, model.lowerPositionLimit,
                                                     model.upperPositionLimit))
        pin.framesForwardKinematics(model, data, geo.q[-1])
        assert np.linalg.norm(pin.log6(data.oMf[fid].actInv(pin.SE3(T))).vector) < 1e-8
        np.testing.assert_allclose(fake.transforms[v.overlay_path("ik_target")], T,
                                   atol=VIZ_EXACT)
        assert "ik_iterates" in v.overlay_names
    with pytest.raises(ValueError, match="ik_target"):
        viz.view(ur5, ik_target=np.eye(3))


def test_cli_view_of_an_ik_solve(capsys, tmp_path):
    from dualkin import cli

    html = tmp_path / "ik.html"
    argv = ["view", "ur5", "--frame", "tool0", "--ik-target", "0.3", "0.2", "0.4", "1", "0",
            "0", "0", "--html", str(html)]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert re.search(r"inverse kinematics: solved in \d+ iterations", out), out
    anim = static_html.scene_animation(static_html.read_scene_commands(html.read_text()))
    assert anim and min(len(a.frames) for a in anim.values()) >= 2
