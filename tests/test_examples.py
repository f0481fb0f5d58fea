"""Every script in examples/ runs (a subprocess with a timeout), exits 0 and prints its
result line; meshcat_scene.py writes its HTML and leaves no process behind."""

from __future__ import annotations

import re
import subprocess
import sys
import uuid
from pathlib import Path

import pytest
from viz_helpers import env_with_src, kill_all, marked_processes, wait_no_marked

pytest.importorskip("pinocchio")
pytest.importorskip("example_robot_data")

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run_example(name: str, *args, marker: str | None = None, timeout: float = 180):
    extra = {} if marker is None else {"DUALKIN_TEST_MARKER": marker}
    return subprocess.run([sys.executable, str(EXAMPLES / name), *map(str, args)],
                          capture_output=True, text=True, timeout=timeout,
                          env=env_with_src(**extra))


def test_every_example_is_tested():
    scripts = {p.name for p in EXAMPLES.glob("*.py")}
    assert scripts == {"fk_crosscheck.py", "twist_propagation.py", "cayley_integration.py",
                       "meshcat_scene.py", "inverse_kinematics.py"}
    # the notebook is executed by tests/test_notebook.py
    assert {p.name for p in EXAMPLES.glob("*.ipynb")} == {"notebook.ipynb"}


@pytest.mark.parametrize("script, args, pattern", [
    ("fk_crosscheck.py", ["panda", "all_joints", "--n", "50"],
     r"^fk_crosscheck: OK \(scale-relative error \S+ <= 1e-12\)$"),
    ("twist_propagation.py", ["panda", "--n", "10"],
     r"^twist_propagation: OK \(vs Pinocchio \S+ <= 1e-11, vs finite differences \S+ <= 1e-07\)$"),
    ("cayley_integration.py", ["--orders", "1", "3", "--steps", "200"],
     r"^cayley_integration: OK \(worst pose error \S+ <= 1e-06\)$"),
    ("inverse_kinematics.py", ["ur5", "--n", "100"], r"^inverse_kinematics: OK$"),
])
def test_example_runs(script, args, pattern):
    out = run_example(script, *args)
    assert out.returncode == 0, out.stdout + out.stderr
    assert re.search(pattern, out.stdout, re.MULTILINE), out.stdout
    # nothing on stderr but, on a fresh numba cache, the one-line notice of the first compile
    other = [line for line in out.stderr.splitlines()
             if line.strip() and not line.startswith("dualkin: compiling ")]
    assert other == [], out.stderr


def test_cayley_integration_reports_every_form():
    out = run_example("cayley_integration.py", "--orders", "1", "2", "--steps", "200")
    assert out.returncode == 0, out.stderr
    for form in ("cayley1", "cayley2", "dual_quaternion"):
        assert re.search(rf"^  {form} +pose error vs dual FK", out.stdout, re.MULTILINE), form
    assert "chart switches (recenter)" in out.stdout            # n = 1 has a single branch


def test_meshcat_scene_writes_html_and_leaves_no_process(tmp_path):
    marker = uuid.uuid4().hex
    html = tmp_path / "scene.html"
    try:
        out = run_example("meshcat_scene.py", html, "--n", "10", marker=marker)
        assert out.returncode == 0, out.stderr
        assert re.search(rf"^meshcat_scene: wrote {re.escape(str(html))} \(.* 10 key frames\)$",
                         out.stdout, re.MULTILINE), out.stdout
        from dualkin.viz.transport import static_html

        anim = static_html.scene_animation(static_html.read_scene_commands(html.read_text()))
        assert {len(a.frames) for a in anim.values()} == {10}
        assert wait_no_marked(marker) == []
    finally:
        kill_all(marked_processes(marker))
