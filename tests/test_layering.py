"""The layer direction of docs/design.md, enforced."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "dualkin"
CORE = ["dualkin", "dualkin.algebra", "dualkin.quaternion", "dualkin.cayley", "dualkin.kinematics"]


def run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_core_imports_without_pinocchio_or_meshcat():
    block = (
        "import sys\n"
        "for m in ('pinocchio', 'meshcat', 'example_robot_data'):\n"
        "    sys.modules[m] = None\n"
    )
    out = run(block + "".join(f"import {m}\n" for m in CORE) + "print('core ok')")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "core ok"
    # the block is real: in the same set-up Pinocchio itself cannot be imported
    blocked = run(block + "import pinocchio")
    assert blocked.returncode != 0 and "pinocchio" in blocked.stderr


def test_import_dualkin_loads_no_heavy_dependency():
    out = run(
        "import sys, dualkin\n"
        "heavy = [m for m in ('pinocchio', 'meshcat', 'numba', 'scipy', 'dask') if m in sys.modules]\n"
        "print(heavy)"
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("package", ["algebra", "quaternion", "cayley", "kinematics"])
def test_core_sources_never_import_upper_layers(package):
    forbidden = ("pinocchio", "meshcat", "example_robot_data", "dualkin.bridge", "dualkin.viz")
    for path in (SRC / package).rglob("*.py"):
        text = path.read_text()
        for name in forbidden:
            assert f"import {name}" not in text and f"from {name}" not in text, (path, name)
        for rel in ("..bridge", "..robots", "..viz", "..cli"):
            assert f"from {rel}" not in text, (path, rel)


def test_only_viz_imports_meshcat_and_only_bridge_robots_import_pinocchio():
    for path in SRC.rglob("*.py"):
        rel = path.relative_to(SRC).parts
        text = path.read_text()
        if rel[0] != "viz":
            assert "import meshcat" not in text and "from meshcat" not in text, path
        if rel[0] not in ("bridge", "robots", "viz"):
            assert "import pinocchio" not in text and "from pinocchio" not in text, path
