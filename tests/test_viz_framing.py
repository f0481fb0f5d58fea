"""The default camera frames the robot (issue 18): PNG-sized pages of panda, ur5, solo12 and
talos at their reference configurations, and of panda animated, rendered in headless
Chromium. The robot's pixels are the picture minus the same page with ``/dualkin/robots``
hidden (the overlays stay); the grid's pixels are the picture with robots and overlays
hidden minus the same with the ground grid hidden too.

For every case: the robot's bounding box spans ≥ VIZ_FRAME_SPAN of the width or height
(animated: at its first frame), lies wholly inside the picture and has its centre in the
middle third (animated: at every key frame and half-way between key frames); of the rows showing grid, at least
VIZ_FRAME_GRID_BELOW lie below the robot's centre, and the grid's far edge is inside the
picture (its top row is not the picture's first)."""

from __future__ import annotations

import os

import numpy as np
import pytest
from tolerances import (
    VIZ_FRAME_GRID_BELOW,
    VIZ_FRAME_GRID_ROW_PIXELS,
    VIZ_FRAME_SPAN,
    VIZ_PIXEL_DELTA,
)
from viz_helpers import import_or_skip

import_or_skip("meshcat")
import_or_skip("playwright")
import_or_skip("pinocchio")

from dualkin import viz  # noqa: E402
from dualkin.viz.scene.viewer import GROUND_PATH, OVERLAY_ROOT, ROBOT_ROOT  # noqa: E402
from dualkin.viz.transport.png import read_png  # noqa: E402

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not os.path.exists("/usr/bin/chromium"),
                       reason="needs the Debian package chromium (/usr/bin/chromium)"),
]

W, H = 800, 600
CASES = [("panda", False), ("ur5", False), ("solo12", False), ("talos", False),
         ("panda", True)]
MEASURED: dict[str, list] = {}


@pytest.fixture(scope="module")
def browser():
    with viz.Browser(W, H, timeout=120) as b:
        yield b


def changed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a.astype(int) - b.astype(int)).max(axis=2) > VIZ_PIXEL_DELTA


def shot(page, path) -> np.ndarray:
    return read_png(page.screenshot(path))[..., :3]


def box_of(mask: np.ndarray):
    """(x0, y0, x1, y1) of the set pixels, inclusive."""
    ys, xs = np.nonzero(mask)
    assert len(xs), "no pixels"
    return xs.min(), ys.min(), xs.max(), ys.max()


def robot_box(page, tmp_path, tag: str):
    full = shot(page, tmp_path / f"{tag}-full.png")
    page.set_visible(ROBOT_ROOT, False)
    bare = shot(page, tmp_path / f"{tag}-bare.png")
    page.set_visible(ROBOT_ROOT, True)
    return box_of(changed(full, bare))


def check_box(box, label: str, span: bool) -> None:
    x0, y0, x1, y1 = box
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    wide, tall = (x1 - x0 + 1) / W, (y1 - y0 + 1) / H
    MEASURED.setdefault(label, []).append({"box": tuple(int(b) for b in box),
                                           "span": (round(wide, 3), round(tall, 3))})
    if span:
        assert max(wide, tall) >= VIZ_FRAME_SPAN, (label, wide, tall)
    # wholly inside: no robot pixel on the picture's border
    assert x0 > 0 and y0 > 0 and x1 < W - 1 and y1 < H - 1, (label, box)
    assert W / 3 <= cx <= 2 * W / 3 and H / 3 <= cy <= 2 * H / 3, (label, cx, cy)


@pytest.mark.parametrize(("robot", "animate"), CASES,
                         ids=[f"{r}{'-animated' if a else ''}" for r, a in CASES])
def test_the_robot_fills_the_picture(browser, tmp_path, robot, animate):
    html = tmp_path / "scene.html"
    kwargs = {"animate": True, "n": 12, "fps": 4} if animate else {}
    with viz.view(robot, html=html, width=W, height=H, play=False, **kwargs) as v:
        key_times = v.dual_geometry.times
    page = browser.load(html)
    label = f"{robot}{' animated' if animate else ''}"
    # every key frame, and half-way between them (the animation interpolates)
    times = np.union1d(key_times, 0.5 * (key_times[1:] + key_times[:-1])) if animate else [None]
    first = None
    for k, t in enumerate(times):
        if t is not None:
            page.seek(float(t))
        box = robot_box(page, tmp_path, f"t{k}")
        check_box(box, label, span=k == 0)
        first = box if first is None else first
    # the ground grid, at the first moment
    if animate:
        page.seek(0.0)
    page.set_visible(ROBOT_ROOT, False)
    page.set_visible(OVERLAY_ROOT, False)
    grid = shot(page, tmp_path / "grid.png")
    page.set_visible(GROUND_PATH, False)
    empty = shot(page, tmp_path / "empty.png")
    rows = np.nonzero(changed(grid, empty).sum(axis=1) >= VIZ_FRAME_GRID_ROW_PIXELS)[0]
    centre = (first[1] + first[3]) / 2
    below = float(np.mean(rows > centre))
    MEASURED[label].append({"grid_rows": int(len(rows)), "below_centre": round(below, 3),
                            "grid_top_row": int(rows.min())})
    print(label, MEASURED[label])
    assert len(rows) > H / 4, (label, len(rows))
    assert below >= VIZ_FRAME_GRID_BELOW, (label, below)
    assert rows.min() > 0, (label, "the grid reaches the top of the picture")


def test_an_explicit_camera_is_kept(tmp_path):
    """``camera=`` (position and target) overrides the framing; a position alone keeps the
    framed target."""
    with viz.view("ur5", camera=[(2.0, -1.0, 1.5), (0.1, 0.2, 0.3)]) as v:
        np.testing.assert_allclose(v.camera.position, [2.0, -1.0, 1.5])
        np.testing.assert_allclose(v.camera.target, [0.1, 0.2, 0.3])
    with viz.view("ur5") as framed, viz.view("ur5", camera=(3.0, 0.0, 1.0)) as v:
        np.testing.assert_allclose(v.camera.target, framed.camera.target)
        np.testing.assert_allclose(v.camera.position, [3.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="camera"):
        viz.view("ur5", camera=(1.0, 2.0))
