"""dualkin.viz in a real headless Chromium (Debian package ``chromium``): static export and
live viewer rendered to PNG, checked by pixel statistics; no browser or server left behind.

Scenes use a uniform grey background, no grid or axes, and overlays of distinct saturated
hues, so that "the robot is visible" (pixels differing from the empty scene) and "overlay
X is visible" (pixels of X's hue) are measurable.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("meshcat")
pytest.importorskip("playwright")
pin = pytest.importorskip("pinocchio")
erd = pytest.importorskip("example_robot_data")

from dualkin import viz  # noqa: E402
from dualkin.viz.render import PROFILE_PREFIX  # noqa: E402

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not os.path.exists("/usr/bin/chromium"),
                       reason="needs the Debian package chromium (/usr/bin/chromium)"),
]

W, H = 640, 480

# --- pixel-statistic thresholds (one place; measured values in comments) --------------------
#: a pixel "differs" when a channel changes by more than this (0..255)
PIXEL_DELTA = 24
#: the robot covers at least this fraction of the image (measured 0.030, static and live)
ROBOT_FRACTION = 0.015
#: the overlays change at least this fraction of the image (measured 0.029 .. 0.036)
OVERLAY_FRACTION = 0.01
#: pixels of each overlay's hue that must be present (measured 727 .. 2292 per hue)
MIN_HUE_PIXELS = 100
#: at most this many pixels of an overlay hue where no overlay is drawn (measured 0 .. 1)
MAX_STRAY_HUE_PIXELS = 10
#: two renderings of the same scene differ by at most this fraction (measured 0.0)
SAME_SCENE_FRACTION = 0.002
#: the robot moving between the first and the last key frame (measured 0.043)
ANIMATION_FRACTION = 0.01

BACKGROUND = (0.25, 0.25, 0.25)
CAMERA = (1.15, 0.95, 0.75)
#: overlay name → (colour, hue in degrees)
OVERLAY_HUES = {
    "line": (0xFF00FF, 300),       # magenta
    "screw": (0xFFFF00, 60),       # yellow
    "twist": (0x00FFFF, 180),      # cyan
    "path": (0xFF8000, 30),        # orange
    "markers": (0x00FF00, 120),    # green
    "arrow": (0x0000FF, 240),      # blue
}


def hue_mask(img: np.ndarray, hue: float, tol: float = 12.0, min_sat: float = 0.5,
             min_val: float = 0.2) -> np.ndarray:
    """Pixels of a saturated colour of the given hue (degrees)."""
    x = img.astype(float) / 255.0
    mx, mn = x.max(axis=2), x.min(axis=2)
    c = mx - mn
    r, g, b = x[..., 0], x[..., 1], x[..., 2]
    safe = np.where(c > 0, c, 1.0)
    h = np.where(mx == r, ((g - b) / safe) % 6, np.where(mx == g, (b - r) / safe + 2,
                                                          (r - g) / safe + 4)) * 60.0
    sat = np.where(mx > 0, c / np.where(mx > 0, mx, 1.0), 0.0)
    dh = np.abs((h - hue + 180.0) % 360.0 - 180.0)
    return (c > 0) & (sat >= min_sat) & (mx >= min_val) & (dh <= tol)


def differing(a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of pixels whose colour differs by more than PIXEL_DELTA in some channel."""
    return float(np.mean(np.abs(a.astype(int) - b.astype(int)).max(axis=2) > PIXEL_DELTA))


def hue_counts(img: np.ndarray) -> dict[str, int]:
    return {name: int(hue_mask(img, hue).sum()) for name, (_, hue) in OVERLAY_HUES.items()}


def descendants(pid: int | None = None) -> list[tuple[int, str]]:
    """(pid, cmdline) of every live descendant process of ``pid`` (default: this one)."""
    root = os.getpid() if pid is None else pid
    parent: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(") ", 1)[1].split()
            if fields[0] != "Z":
                parent[int(entry)] = int(fields[1])
        except (OSError, IndexError):
            continue
    out, frontier = [], [root]
    while frontier:
        p = frontier.pop()
        for child, ppid in parent.items():
            if ppid == p:
                try:
                    with open(f"/proc/{child}/cmdline", "rb") as f:
                        cmd = f.read().replace(b"\0", b" ").decode(errors="replace")
                except OSError:
                    cmd = ""
                out.append((child, cmd))
                frontier.append(child)
    return out


def all_processes() -> list[tuple[int, str]]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/cmdline", "rb") as f:
                    out.append((int(entry), f.read().replace(b"\0", b" ").decode(errors="replace")))
            except OSError:
                pass
    return out


def leftovers() -> list[tuple[int, str]]:
    """Browser / server / driver processes of this test run: our descendants, plus any
    process anywhere using one of dualkin's browser profiles (a Chromium helper orphaned
    by a killed browser would be reparented away from us)."""
    mine = [(p, c) for p, c in descendants()
            if "chromium" in c or "_meshcat_server" in c or "playwright" in c]
    orphans = [(p, c) for p, c in all_processes() if PROFILE_PREFIX in c]
    return sorted(set(mine) | set(orphans))


@pytest.fixture(scope="module")
def panda():
    return erd.load("panda")


@pytest.fixture(scope="module")
def trajectory(panda):
    q0 = pin.neutral(panda.model)
    q0[[1, 3, 5]] = [0.3, -1.8, 1.6]
    Q = viz.sweep(panda.model, q0, n=8, amplitude=0.9)
    return viz.pinocchio_placements(panda.model)(Q)


@pytest.fixture(scope="module")
def tcp(panda, trajectory):
    return viz.frame_placements(panda.model, trajectory, "panda_hand_tcp")


def setup_scene(v: viz.Viewer) -> None:
    v.set_background(BACKGROUND)
    v.show_grid(False)
    v.show_axes(False)
    v.set_camera(CAMERA)


def draw_overlays(v: viz.Viewer, ee_pose: np.ndarray) -> None:
    c = {k: col for k, (col, _) in OVERLAY_HUES.items()}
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
    v.draw_triad("ee", ee_pose, scale=0.2)


def test_static_export_renders_robot_overlays_and_animation(panda, trajectory, tcp, tmp_path):
    # the scene: panda animated (not playing) + overlays; and the same settings, empty
    with viz.Viewer(offline=True) as v:
        setup_scene(v)
        robot = v.add_robot(panda.model, panda.visual_model)
        draw_overlays(v, tcp[0])
        v.animate(robot, trajectory, fps=4, play=False, ee_placements=tcp, ee_name="ee")
        full = v.export_html(tmp_path / "full.html")
    with viz.Viewer(offline=True) as v:
        setup_scene(v)
        empty = v.export_html(tmp_path / "empty.html")
    html = full.read_text()
    assert viz.external_references(html) == []
    anim = viz.scene_animation(viz.read_scene_commands(html))
    assert len(anim) == len(robot.node_paths) + 1                  # + the end-effector triad
    assert all(len(a.frames) == 8 for a in anim.values())

    shots = {}
    t0 = time.monotonic()
    with viz.Browser(W, H, timeout=90) as browser:
        page = browser.load(full)
        load_s = time.monotonic() - t0
        assert page.status["failed"] == 0, page.status
        assert page.requests == [], "the static page fetched from the network"
        assert np.allclose(page.camera_world_position(), CAMERA)
        # cylinders are built along their local y axis: the line's box follows its direction
        lo, hi = page.world_box("/dualkin/overlays/line/line")
        u = np.array([0.0, 1.0, 0.2]) / np.linalg.norm([0.0, 1.0, 0.2])
        assert np.allclose(hi - lo, np.abs(u) * 1.4 + 2 * 0.012 * np.sqrt(1 - u**2), atol=0.01)
        shots["full"] = page.screenshot(tmp_path / "full.png")
        page.set_visible("/dualkin/overlays", False)
        shots["robot"] = page.screenshot(tmp_path / "robot.png")
        page.seek(7 / 4)                                      # the last key frame
        shots["robot_end"] = page.screenshot(tmp_path / "robot_end.png")
        page.set_visible("/dualkin/robots", False)
        shots["hidden"] = page.screenshot(tmp_path / "hidden.png")
        shots["empty"] = browser.load(empty).screenshot(tmp_path / "empty.png")
    img = {k: viz.read_png(p) for k, p in shots.items()}
    assert img["full"].shape == (H, W, 3)

    stats = {
        "robot_vs_empty": differing(img["robot"], img["empty"]),
        "full_vs_robot": differing(img["full"], img["robot"]),
        "hidden_vs_empty": differing(img["hidden"], img["empty"]),
        "end_vs_start": differing(img["robot_end"], img["robot"]),
        "hues_full": hue_counts(img["full"]),
        "hues_robot": hue_counts(img["robot"]),
        "load_s": round(load_s, 1),
    }
    print("static export pixel statistics:", stats)
    assert stats["robot_vs_empty"] > ROBOT_FRACTION
    assert stats["full_vs_robot"] > OVERLAY_FRACTION
    assert stats["hidden_vs_empty"] < SAME_SCENE_FRACTION
    assert stats["end_vs_start"] > ANIMATION_FRACTION
    for name in OVERLAY_HUES:
        assert stats["hues_full"][name] > MIN_HUE_PIXELS, name
        assert stats["hues_robot"][name] < MAX_STRAY_HUE_PIXELS, name
    # the triad's red x axis
    assert hue_mask(img["full"], 0).sum() > MIN_HUE_PIXELS // 2
    assert not leftovers()


def test_render_png_both_methods(tmp_path):
    """render_png (Playwright) and render_png_cli (chromium --screenshot) on an
    overlays-only scene, with one overlay hidden in the exported HTML."""
    with viz.Viewer(offline=True) as v:
        setup_scene(v)
        draw_overlays(v, np.eye(4))
        v.set_overlay_visible("line", False)
        html = v.export_html(tmp_path / "ov.html")
    a = viz.read_png(viz.render_png(html, tmp_path / "a.png", W, H, timeout=60))
    b = viz.read_png(viz.render_png_cli(html, tmp_path / "b.png", W, H, timeout=60,
                                        virtual_time_budget_ms=4000))
    for img in (a, b):
        counts = hue_counts(img)
        print("render_png hue counts:", counts)
        assert counts["line"] < MAX_STRAY_HUE_PIXELS              # hidden in the export
        for name in ("screw", "twist", "path", "markers", "arrow"):
            assert counts[name] > MIN_HUE_PIXELS, name
    assert not leftovers()


def test_live_viewer_snapshot(panda, trajectory, tcp, tmp_path):
    """The live page gets the scene over its WebSocket, then live updates (a toggle)."""
    with viz.Viewer() as v:
        server_pid = v.server.pid
        setup_scene(v)
        robot = v.add_robot(panda.model, panda.visual_model)
        robot.set_joint_placements(trajectory[0])
        draw_overlays(v, tcp[0])
        expected = viz.count_scene_commands(v.static_html())
        with viz.Browser(W, H, timeout=90) as browser:
            page = browser.load(v.url, expected_commands=expected)
            assert page.status["failed"] == 0, page.status
            assert all(r.startswith(v.url.rsplit("/", 2)[0]) or r.startswith("ws://")
                       for r in page.requests), page.requests        # only its own server
            full = viz.read_png(page.screenshot(tmp_path / "live.png"))
            n = page.handled
            v.set_overlays_visible(False)          # sent by the server to the open page
            v.set_overlay_visible("line", True)    # inside a hidden group: stays hidden
            page.wait_for_commands(n + 2)
            robot_only = viz.read_png(page.screenshot(tmp_path / "live_robot.png"))
        assert any(server_pid == p for p, _ in descendants())
    with viz.Viewer(offline=True) as e:
        setup_scene(e)
        empty = viz.read_png(e.render_png(tmp_path / "empty.png", W, H))
    stats = {"robot_vs_empty": differing(robot_only, empty),
             "full_vs_robot": differing(full, robot_only),
             "hues_full": hue_counts(full), "hues_robot": hue_counts(robot_only)}
    print("live viewer pixel statistics:", stats)
    assert stats["robot_vs_empty"] > ROBOT_FRACTION
    assert stats["full_vs_robot"] > OVERLAY_FRACTION
    for name in OVERLAY_HUES:
        assert stats["hues_full"][name] > MIN_HUE_PIXELS, name
        assert stats["hues_robot"][name] < MAX_STRAY_HUE_PIXELS, name
    assert not leftovers()


def test_no_browser_or_server_left(tmp_path):
    """Viewer.snapshot (its own browser) and an explicit Browser: processes exist while in
    use and none is left after close."""
    with viz.Viewer() as v:
        setup_scene(v)
        v.draw_markers("m", [[0, 0, 0.3]], radius=0.1, color=OVERLAY_HUES["markers"][0])
        shot = viz.read_png(v.snapshot(tmp_path / "snap.png", W, H))
        assert hue_counts(shot)["markers"] > MIN_HUE_PIXELS
        browser = viz.Browser(W, H)
        try:
            profile = Path(browser._profile)
            mine = leftovers()
            assert any("chromium" in c for _, c in mine)
            assert any("_meshcat_server" in c for _, c in mine)
        finally:
            browser.close()
    deadline = time.monotonic() + 5
    while leftovers() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert leftovers() == []
    assert not profile.exists()
