"""dualkin.viz in a real headless Chromium (Debian package ``chromium``): the dual view of
panda exported to HTML and served live, rendered to PNG and checked by pixel statistics
against an empty scene and against the same scene with its overlays hidden; no browser or
server left behind.

Scenes use a uniform grey background, no grid or axes, and overlays of distinct saturated
hues (``viz.OVERLAY_COLORS``), so that "the robot is visible" (pixels differing from the
empty scene) and "overlay X is visible" (pixels of X's hue) are measurable. One Chromium
(module fixture) loads every page; panda's Collada meshes make each page take seconds.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest
from tolerances import (
    VIZ_ANIMATION_FRACTION,
    VIZ_GHOST_FRACTION,
    VIZ_MAX_STRAY_HUE_PIXELS,
    VIZ_MIN_HUE_PIXELS,
    VIZ_OVERLAY_FRACTION,
    VIZ_ROBOT_FRACTION,
    VIZ_SAME_SCENE_FRACTION,
)
from viz_helpers import (
    descendants,
    differing,
    hue_counts,
    hue_mask,
    hue_of,
    import_or_skip,
    stack_leftovers,
)

import_or_skip("meshcat")
import_or_skip("playwright")
pin = import_or_skip("pinocchio")
import_or_skip("example_robot_data")

from dualkin import viz  # noqa: E402
from dualkin.robots import load  # noqa: E402
from dualkin.viz.scene import geometry as G  # noqa: E402
from dualkin.viz.scene import robot as vrobot  # noqa: E402
from dualkin.viz.scene import viewer as vviewer  # noqa: E402
from dualkin.viz.transport import png as vpng  # noqa: E402
from dualkin.viz.transport import static_html  # noqa: E402
from dualkin.viz.transport.png import PROFILE_PREFIX  # noqa: E402

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not os.path.exists("/usr/bin/chromium"),
                       reason="needs the Debian package chromium (/usr/bin/chromium)"),
]

W, H = 640, 480
BACKGROUND = (0.25, 0.25, 0.25)
#: the dual overlays and their hues (degrees)
DUAL_HUES = {name: hue_of(c) for name, c in viz.OVERLAY_COLORS.items()}
#: overlays of the primitive scene (test_render_png_both_methods): colour, hue
OVERLAY_HUES = {
    "line": (0xFF00FF, 300),       # magenta
    "screw": (0xFFFF00, 60),       # yellow
    "twist": (0x00FFFF, 180),      # cyan
    "path": (0xFF8000, 30),        # orange
    "markers": (0x00FF00, 120),    # green
    "arrow": (0x0000FF, 240),      # blue
}
PRIMITIVE_HUES = {k: h for k, (_, h) in OVERLAY_HUES.items()}

#: measured pixel statistics, for the report (printed by pytest -s / on failure only)
MEASURED: dict[str, dict] = {}


def leftovers():
    return stack_leftovers(PROFILE_PREFIX)


@pytest.fixture(scope="module")
def browser():
    before = set(leftovers())
    b = viz.Browser(W, H, timeout=120)
    try:
        yield b
    finally:
        b.close()
        deadline = time.monotonic() + 5
        while set(leftovers()) - before and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not set(leftovers()) - before, "the module's browser left processes behind"


@pytest.fixture(scope="module")
def panda_robot():
    return load("panda")


@pytest.fixture(scope="module")
def scene(panda_robot):
    """panda's default sweep, 8 key frames at 4 fps, with its Cayley-3 integration."""
    return viz.compute_dual_geometry(panda_robot, animate=True, n=8, fps=4)


@pytest.fixture(scope="module")
def camera(scene):
    """A camera framing the meshes' origins at the scene's first key frame."""
    names, parents, placements, _ = vrobot.geometry_arrays(scene.visual_model)
    oMg = G.geometry_placements(scene.joint_placements[0], parents, placements)
    return viz.frame_points(oMg[:, :3, 3], aspect=W / H, fill=0.7)


CAMERA = viz.Camera((1.25, 1.05, 0.85), (0.0, 0.0, 0.0))


def setup_scene(v: viz.Viewer, camera=CAMERA) -> None:
    v.set_background(BACKGROUND)
    v.show_grid(False)
    v.show_axes(False)
    v.set_camera(camera.position, target=camera.target)


@pytest.fixture(scope="module")
def empty_image(browser, camera, tmp_path_factory):
    """The empty scene (same background and camera) rendered once."""
    tmp = tmp_path_factory.mktemp("empty")
    with viz.Viewer(offline=True) as v:
        setup_scene(v, camera)
        html = v.export_html(tmp / "empty.html")
    return vpng.read_png(browser.load(html).screenshot(tmp / "empty.png"))


def check_dual_view(shots: dict, empty: np.ndarray, scene, label: str) -> dict:
    """The acceptance statistics of the dual view; returns them."""
    stats = {
        "robot_vs_empty": differing(shots["robot"], empty),
        "ghost_vs_robot": differing(shots["robot_ghost"], shots["robot"]),
        "full_vs_robot_ghost": differing(shots["full"], shots["robot_ghost"]),
        "hues_full": hue_counts(shots["full"], DUAL_HUES),
        "hues_no_overlays": hue_counts(shots["robot_ghost"], DUAL_HUES),
        "triad_red_pixels": int(hue_mask(shots["full"], 0).sum()),
    }
    MEASURED[label] = stats
    print(f"{label} pixel statistics:", stats)
    assert stats["robot_vs_empty"] > VIZ_ROBOT_FRACTION
    assert stats["ghost_vs_robot"] > VIZ_GHOST_FRACTION
    assert stats["full_vs_robot_ghost"] > VIZ_OVERLAY_FRACTION
    expected = ["joint_axes", "displacement_axis", "twist", "ee_path"]
    if scene.switches:
        expected.append("branch_switches")
    for name in expected:
        assert stats["hues_full"][name] > VIZ_MIN_HUE_PIXELS, name
    for name in DUAL_HUES:
        assert stats["hues_no_overlays"][name] < VIZ_MAX_STRAY_HUE_PIXELS, name
    assert stats["triad_red_pixels"] > VIZ_MIN_HUE_PIXELS // 2
    return stats


def test_static_dual_view_of_panda(browser, scene, camera, empty_image, tmp_path):
    """The exported HTML of panda with every dual overlay renders offline: robot, ghost and
    overlays visible; the animation moves; hiding everything gives the empty scene."""
    with viz.Viewer(offline=True) as v:
        setup_scene(v, camera)
        paths = viz.draw_dual_geometry(v, scene, play=False)
        html = v.export_html(tmp_path / "panda.html")
    text = html.read_text()
    assert static_html.external_references(text) == []
    anim = static_html.scene_animation(static_html.read_scene_commands(text))
    assert {len(a.frames) for a in anim.values()} == {scene.n_frames}
    assert {"joint_axes/panda_joint1", "displacement_axis", "twist", "ee", "ee_cayley",
            "ee_path"} <= set(paths)

    t0 = time.monotonic()
    page = browser.load(html)
    load_s = time.monotonic() - t0
    assert page.status["failed"] == 0, page.status
    assert page.requests == [], "the static page fetched from the network"
    # the scene root is moved by -target (meshcat's orbit looks at the world origin)
    assert np.allclose(page.camera_world_position(), camera.position - camera.target)
    page.seek(0.0)
    # the displacement axis line is where the scene data put it (cylinder along local y)
    point, u, _ = scene.displacement_screw(0)
    lo, hi = page.world_box(f"{paths['displacement_axis']}/line")
    assert np.allclose(0.5 * (lo + hi) + camera.target, G.line_foot(point, u), atol=0.02)
    shots = {}
    shots["full"] = vpng.read_png(page.screenshot(tmp_path / "full.png"))
    page.set_visible(vviewer.OVERLAY_ROOT, False)
    shots["robot_ghost"] = vpng.read_png(page.screenshot(tmp_path / "robot_ghost.png"))
    page.set_visible(f"{vviewer.ROBOT_ROOT}/ghost", False)
    shots["robot"] = vpng.read_png(page.screenshot(tmp_path / "robot.png"))
    page.seek(scene.times[-1])                                   # the last key frame
    end = vpng.read_png(page.screenshot(tmp_path / "robot_end.png"))
    page.set_visible(vviewer.ROBOT_ROOT, False)
    hidden = vpng.read_png(page.screenshot(tmp_path / "hidden.png"))
    page.page.close()
    assert shots["full"].shape == (H, W, 3)
    stats = check_dual_view(shots, empty_image, scene, "static")
    stats["end_vs_start"] = differing(end, shots["robot"])
    stats["hidden_vs_empty"] = differing(hidden, empty_image)
    stats["load_s"] = round(load_s, 1)
    print("static pixel statistics (with animation and hidden scene):", stats)
    assert stats["end_vs_start"] > VIZ_ANIMATION_FRACTION
    assert stats["hidden_vs_empty"] < VIZ_SAME_SCENE_FRACTION


def test_live_dual_view_of_panda(browser, scene, camera, empty_image, tmp_path):
    """The live viewer page gets the same scene over its WebSocket, then live toggles."""
    with viz.Viewer() as v:
        server_pid = v.server.pid
        setup_scene(v, camera)
        viz.draw_dual_geometry(v, scene, play=False)
        expected = static_html.count_scene_commands(v.static_html())
        page = browser.load(v.url, expected_commands=expected)
        try:
            assert page.status["failed"] == 0, page.status
            assert all(r.startswith(v.url.rsplit("/", 2)[0]) or r.startswith("ws://")
                       for r in page.requests), page.requests        # only its own server
            page.seek(0.0)
            shots = {"full": vpng.read_png(page.screenshot(tmp_path / "live.png"))}
            n = page.handled
            v.set_overlays_visible(False)          # sent by the server to the open page
            page.wait_for_commands(n + 1)
            shots["robot_ghost"] = vpng.read_png(page.screenshot(tmp_path / "live_rg.png"))
            v.robots["ghost"].set_visible(False)
            page.wait_for_commands(n + 2)
            shots["robot"] = vpng.read_png(page.screenshot(tmp_path / "live_robot.png"))
        finally:
            page.page.close()
        assert any(server_pid == p for p, _ in descendants())
    check_dual_view(shots, empty_image, scene, "live")


def test_render_png_both_methods(tmp_path):
    """render_png (Playwright) and render_png_cli (chromium --screenshot) on an
    overlays-only scene, with one overlay hidden in the exported HTML."""
    before = set(leftovers())
    c = {k: col for k, (col, _) in OVERLAY_HUES.items()}
    with viz.Viewer(offline=True) as v:
        setup_scene(v)
        v.draw_line("line", [0.45, 0.0, 0.25], [0.0, 1.0, 0.2], length=1.4, radius=0.012,
                    color=c["line"])
        v.draw_screw_axis("screw", [0.0, -0.45, 0.0], [0.0, 0.0, 1.0], pitch=0.03, length=1.2,
                          radius=0.01, helix_radius=0.07, color=c["screw"])
        v.draw_twist("twist", [-0.35, 0.35, 0.0], [0.0, 0.0, 1.0], angular=3.0, linear=1.5,
                     radius=0.01, arc_radius=0.1, length=1.0, color=c["twist"])
        s = np.linspace(0, 2 * np.pi, 80)
        v.draw_path("path", np.c_[0.55 * np.cos(s), 0.55 * np.sin(s), 0.05 + 0 * s],
                    radius=0.01, color=c["path"])
        v.draw_markers("markers", [[0.3, 0.3, 0.9], [0.3, -0.3, 0.9], [-0.2, 0.0, 1.0]],
                       radius=0.04, color=c["markers"])
        v.draw_arrow("arrow", [0.0, 0.0, 0.0], [0.0, 0.6, 0.6], radius=0.015, color=c["arrow"])
        v.set_overlay_visible("line", False)
        html = v.export_html(tmp_path / "ov.html")
    a = vpng.read_png(viz.render_png(html, tmp_path / "a.png", W, H, timeout=60))
    b = vpng.read_png(vpng.render_png_cli(html, tmp_path / "b.png", W, H, timeout=60,
                                        virtual_time_budget_ms=4000))
    for img in (a, b):
        counts = hue_counts(img, PRIMITIVE_HUES)
        print("render_png hue counts:", counts)
        assert counts["line"] < VIZ_MAX_STRAY_HUE_PIXELS              # hidden in the export
        for name in ("screw", "twist", "path", "markers", "arrow"):
            assert counts[name] > VIZ_MIN_HUE_PIXELS, name
    assert not set(leftovers()) - before


def test_no_browser_or_server_left(tmp_path):
    """Viewer.snapshot (its own browser) and an explicit Browser: processes exist while in
    use and none is left after close (the module's shared browser excepted)."""
    before = set(leftovers())
    with viz.Viewer() as v:
        setup_scene(v)
        v.draw_markers("m", [[0, 0, 0.3]], radius=0.1, color=OVERLAY_HUES["markers"][0])
        shot = vpng.read_png(v.snapshot(tmp_path / "snap.png", 320, 240))
        assert hue_counts(shot, PRIMITIVE_HUES)["markers"] > VIZ_MIN_HUE_PIXELS
        browser = viz.Browser(320, 240)
        try:
            profile = Path(browser._profile)
            mine = set(leftovers()) - before
            assert any(profile.name in c for _, c in mine)
            assert any("_meshcat_server" in c for _, c in mine)
        finally:
            browser.close()
    deadline = time.monotonic() + 5
    while set(leftovers()) - before and time.monotonic() < deadline:
        time.sleep(0.1)
    assert set(leftovers()) - before == set()
    assert not profile.exists()
