"""``dualkin view`` as a user runs it: a subprocess that writes HTML + PNG and exits, and one
that serves the live viewer until SIGINT. Every process either leaves behind is found by an
environment marker (inherited by the meshcat server, Playwright's driver and Chromium)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import time
import urllib.request
import uuid

import numpy as np
import pytest
from tolerances import VIZ_ROBOT_FRACTION
from viz_helpers import (
    dualkin_command,
    env_with_src,
    kill_all,
    marked_processes,
    wait_no_marked,
)

pytest.importorskip("meshcat")
pytest.importorskip("pinocchio")
pytest.importorskip("example_robot_data")

from dualkin.viz.transport import png as vpng  # noqa: E402
from dualkin.viz.transport import static_html  # noqa: E402

HAVE_CHROMIUM = os.path.exists("/usr/bin/chromium")


def robot_pixels(img: np.ndarray) -> float:
    """Fraction of light, unsaturated pixels: panda's white shells (meshcat's default
    background is a saturated blue gradient)."""
    x = img.astype(float) / 255
    mx, mn = x.max(axis=2), x.min(axis=2)
    return float(np.mean((mx > 0.6) & (mx - mn < 0.15 * mx)))


@pytest.mark.browser
@pytest.mark.skipif(not HAVE_CHROMIUM, reason="needs the Debian package chromium")
def test_view_writes_html_and_png_and_leaves_no_process(tmp_path):
    marker = uuid.uuid4().hex
    html, png = tmp_path / "panda.html", tmp_path / "panda.png"
    try:
        out = subprocess.run(
            dualkin_command() + ["view", "panda", "--animate", "--n", "6", "--substeps", "4",
                                 "--no-ghost",
                                 "--html", str(html), "--png", str(png), "--width", "400",
                                 "--height", "300"],
            capture_output=True, text=True, timeout=180,
            env=env_with_src(DUALKIN_TEST_MARKER=marker))
        assert out.returncode == 0, out.stderr
        assert f"wrote {html}" in out.stdout and f"wrote {png}" in out.stdout
        assert "viewer:" not in out.stdout                     # no server was started
        anim = static_html.scene_animation(static_html.read_scene_commands(html.read_text()))
        assert anim and {len(a.frames) for a in anim.values()} == {6}
        img = vpng.read_png(png)
        assert img.shape == (300, 400, 3)
        assert robot_pixels(img) > VIZ_ROBOT_FRACTION
        assert wait_no_marked(marker) == []
    finally:
        kill_all(marked_processes(marker))


def test_view_serves_until_sigint_and_leaves_no_process(tmp_path):
    """Also: the asked-for HTTP port is busy, so the next free one is taken."""
    marker = uuid.uuid4().hex
    blocker = socket.socket()
    blocker.bind(("127.0.0.1", 0))
    blocker.listen(1)
    port = blocker.getsockname()[1]
    proc = subprocess.Popen(
        dualkin_command() + ["view", "panda", "--port", str(port)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=env_with_src(DUALKIN_TEST_MARKER=marker))
    try:
        url = None
        lines = []
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line)
            if line.startswith("viewer: "):
                url = line.split(None, 1)[1].strip()
                break
        assert url is not None, "".join(lines) + proc.stderr.read()
        assert url.startswith("http://127.0.0.1:") and url.endswith("/static/")
        assert int(url.rsplit(":", 1)[1].split("/")[0]) > port         # busy one skipped
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200 and b"MeshCat" in page.read()
        servers = [p for p, c in marked_processes(marker) if "_meshcat_server" in c]
        assert len(servers) == 1
        assert proc.stdout.readline().startswith("serving until interrupted")
        time.sleep(0.3)
        assert proc.poll() is None                              # still serving
        proc.send_signal(signal.SIGINT)
        rest, err = proc.communicate(timeout=30)
        assert proc.returncode == 130, err                      # 128 + SIGINT, as a shell
        assert "stopped" in rest and "Traceback" not in err
        assert wait_no_marked(marker) == []
    finally:
        blocker.close()
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        kill_all(marked_processes(marker))


def test_view_bad_input_exits_2_with_a_message(tmp_path):
    """Unknown robot (subprocess: the real entry point); the other bad inputs are checked
    in-process in test_viz.py."""
    out = subprocess.run(dualkin_command() + ["view", "no_such_robot"], capture_output=True,
                         text=True, timeout=60, env=env_with_src())
    assert out.returncode == 2
    assert "unknown robot name 'no_such_robot'" in out.stderr
    assert "Traceback" not in out.stderr
