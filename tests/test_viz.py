"""dualkin.viz without a browser: geometry, overlays, robots and animations on the fake
visualizer, the static-HTML reader, and the meshcat server lifecycle."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("meshcat")
pin = pytest.importorskip("pinocchio")
erd = pytest.importorskip("example_robot_data")

from dualkin import viz  # noqa: E402
from dualkin.viz import geometry as G  # noqa: E402
from dualkin.viz.testing import FakeVisualizer  # noqa: E402

SRC = Path(__file__).resolve().parents[1] / "src"

# --- tolerances of this file (one place) -------------------------------------------------
#: transforms passed through unchanged (float64 lists)
VIZ_EXACT = 1e-12
#: 4x4 rebuilt from an animation's position + quaternion keys
VIZ_ANIMATION = 1e-9
#: mesh vertices, which meshcat packs as float32
VIZ_FLOAT32 = 1e-5
#: seconds a server child may take to notice that its parent died (watchdog period 0.5 s)
PARENT_DEATH_GRACE = 10.0


def env_with_src() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(SRC) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def run_py(code: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=timeout, env=env_with_src())


def pid_alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return False


def wait_dead(pid: int, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not pid_alive(pid):
            return True
        time.sleep(0.05)
    return not pid_alive(pid)


@pytest.fixture(scope="module")
def panda():
    return erd.load("panda")


@pytest.fixture(scope="module")
def panda_fk(panda):
    return viz.pinocchio_placements(panda.model)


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

    assert isinstance(FakeVisualizer(), viz.VisualizerLike)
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
    oMi = viz.pinocchio_placements(model)(np.array(qs))            # (3, njoints, 4, 4)
    names, parents, placements, scales = viz.robot.geometry_arrays(gmodel)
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
OV = viz.OVERLAY_ROOT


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
        assert mat["color"] == viz.overlays.AXIS_COLORS[k]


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
    assert viewer.overlay_visible("screws/j1")               # own flag untouched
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
        assert path == f"{viz.ROBOT_ROOT}/panda/visuals/{panda.visual_model.geometryObjects[k].name}"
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
    Q = viz.sweep(panda.model, n=T)
    oMi = panda_fk(Q)
    robot = viewer.add_robot(panda.model, panda.visual_model)
    ghost = viewer.add_robot(panda.model, panda.visual_model, name="ghost", opacity=0.3)
    ee = oMi[:, -1]
    viewer.animate(robot, oMi, fps=12, ghost=ghost, ghost_joint_placements=oMi[::-1],
                   ee_placements=ee, play=False)
    html = fake.static_html()
    commands = viz.read_scene_commands(html)
    anim = viz.scene_animation(commands)
    oMg = robot.geometry_placements(oMi)
    ngeom = len(robot.node_paths)
    assert len(anim) == 2 * ngeom + 1
    for k, path in enumerate(robot.node_paths):
        node = anim[path]
        assert node.fps == 12 and len(node.frames) == T
        assert np.allclose(node.times, np.arange(T) / 12)
        assert np.allclose(node.matrices, oMg[:, k], atol=VIZ_ANIMATION)
        # the static pose is frame 0
        assert np.allclose(viz.scene_transforms(commands)[path], oMg[0, k], atol=VIZ_EXACT)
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
    from dualkin.viz.animation import build_animation, rigid_part

    fake = FakeVisualizer()
    Ts = np.array([rand_pose(rng) for _ in range(5)])
    scaled = Ts @ np.diag([2.0, 3.0, 0.5, 1.0])
    assert np.allclose(rigid_part(scaled), Ts)
    fake.set_animation(build_animation(fake, {"/a": scaled}, fps=10))
    node = viz.scene_animation(viz.read_scene_commands(fake.static_html()))["/a"]
    assert np.allclose(node.matrices, Ts, atol=VIZ_ANIMATION)


# --- static HTML ---------------------------------------------------------------------------
def test_static_html_is_self_contained_and_readable(viewer, fake, rng):
    T = rand_pose(rng)
    viewer.draw_triad("f", T)
    viewer.set_overlay_visible("f", False)
    html = viewer.static_html()
    assert "MeshCat.Viewer" in html and len(html) > 500_000        # main.min.js inlined
    assert viz.external_references(html) == []
    assert "<script src" not in html
    cmds = viz.read_scene_commands(html)
    assert len(cmds) == viz.count_scene_commands(html)
    assert np.array_equal(viz.scene_transforms(cmds)[f"{OV}/f"], T)
    assert viz.scene_properties(cmds)[f"{OV}/f"] == {"visible": False}
    assert set(viz.scene_objects(cmds)) >= {f"{OV}/f/x/head", f"{OV}/f/z/shaft"}
    # the reader finds references when there are some
    assert viz.external_references('<script src="https://cdn.x/three.js"></script>') == [
        "https://cdn.x/three.js"]


def test_export_html_errors_name_the_path(viewer, tmp_path):
    viewer.draw_line("l", [0, 0, 0], [1, 0, 0])
    out = viewer.export_html(tmp_path / "scene.html")
    assert out.read_text().count('fetch("data:') == viz.count_scene_commands(out.read_text())
    for bad in (tmp_path / "missing-dir" / "scene.html", tmp_path):
        with pytest.raises(viz.ExportError, match=str(bad)):
            viewer.export_html(bad)


def test_render_png_without_chromium_names_the_package(tmp_path):
    html = tmp_path / "s.html"
    html.write_text("<html></html>")
    with pytest.raises(viz.ChromiumNotFoundError, match="Debian package 'chromium'"):
        viz.render_png(html, tmp_path / "s.png", executable="/nonexistent/chromium")
    with pytest.raises(viz.ChromiumNotFoundError, match="chromium"):
        viz.render_png_cli(html, tmp_path / "s.png", executable="/nonexistent/chromium")


def test_view_offline(panda, panda_fk, tmp_path):
    with viz.view(panda.model, panda.visual_model, panda_fk, animate=True, n=5,
                  html=tmp_path / "v.html") as vw:
        assert vw.url is None
        cmds = viz.read_scene_commands((tmp_path / "v.html").read_text())
        anim = viz.scene_animation(cmds)
        assert all(len(a.frames) == 5 for a in anim.values())
        assert f"{OV}/ee" in anim and "ee_path" in vw.overlay_names
        screws = [n for n in vw.overlay_names if n.startswith("screw_axes/")]
        assert len(screws) == 9                       # 7 revolute + 2 prismatic finger joints
    with pytest.raises(RuntimeError, match="closed"):
        vw.draw_line("x", [0, 0, 0], [1, 0, 0])
    q = pin.randomConfiguration(panda.model)
    fake = FakeVisualizer()
    vw = viz.view(panda.model, panda.visual_model, panda_fk, q, ghost_q=q * 0,
                  viewer=viz.Viewer(viewer=fake), screw_axes=False)
    assert fake.animation is None and vw.overlay_names == ["ee"]
    tcp = viz.frame_placements(panda.model, panda_fk(q)[0], "panda_hand_tcp")
    assert np.allclose(fake.transforms[f"{OV}/ee"], tcp, atol=VIZ_EXACT)
    assert set(vw.robots) == {"robot", "ghost"}
    assert "/Cameras/default/rotated/<object>" in fake.properties
    with pytest.raises(ValueError, match="nq"):
        viz.view(panda.model, panda.visual_model, panda_fk, q[:3], viewer=vw)


def test_sweep_respects_limits_and_frames(panda, panda_fk):
    model = panda.model
    Q = viz.sweep(model, n=12, amplitude=2.0)
    assert Q.shape == (12, model.nq)
    assert np.all(Q >= model.lowerPositionLimit) and np.all(Q <= model.upperPositionLimit)
    assert np.all(np.ptp(Q, axis=0) > 0)                       # every joint moves
    oMi = panda_fk(Q)
    fid = viz.default_ee_frame(model)
    assert model.frames[fid].name == "panda_hand_tcp"
    oMf = viz.frame_placements(model, oMi, "panda_hand_tcp")
    data = model.createData()
    for t in (0, 7):
        pin.framesForwardKinematics(model, data, Q[t])
        assert np.allclose(oMf[t], data.oMf[fid].homogeneous, atol=VIZ_EXACT)


def test_joint_screw_axes(panda, panda_fk):
    model = panda.model
    q = pin.randomConfiguration(model)
    oMi = panda_fk(q)[0]
    axes = viz.joint_screw_axes(model, oMi)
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
        cmds = viz.read_scene_commands(v.static_html())
        assert np.array_equal(viz.scene_transforms(cmds)[f"{OV}/f"], T)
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
        return viz.read_scene_commands(v.static_html())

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
