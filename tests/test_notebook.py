"""examples/notebook.ipynb runs top to bottom in a fresh Jupyter kernel of this interpreter
(nbclient, a temporary working directory): no cell fails, the cell tagged ``scene`` shows
panda's meshcat page (meshes, overlays, animation, nothing fetched from the network) in an
iframe, the cell tagged ``plot`` a PNG that is not blank. The notebook is committed without
outputs.

Marked ``notebook``: with DUALKIN_REQUIRE_NOTEBOOK=1 (set by .ci/run) a skip — nbclient,
nbformat or ipykernel missing — is a failure (tests/conftest.py).
"""

from __future__ import annotations

import base64
import html
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from viz_helpers import env_with_src

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "notebook.ipynb"
KERNEL = "dualkin-test"
#: seconds per cell (a fresh numba cache compiles the kernels in the first cells)
CELL_TIMEOUT = 300

pytestmark = pytest.mark.notebook


def tagged(nb, tag: str):
    cells = [c for c in nb.cells if tag in c.get("metadata", {}).get("tags", [])]
    assert len(cells) == 1, f"expected one cell tagged {tag!r}, found {len(cells)}"
    return cells[0]


def outputs_with(cell, mime: str) -> list[str]:
    return [o["data"][mime] for o in cell.get("outputs", [])
            if o.get("output_type") in ("execute_result", "display_data")
            and mime in o.get("data", {})]


def test_notebook_is_committed_without_outputs():
    nb = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert code
    assert all(c["outputs"] == [] and c["execution_count"] is None for c in code)
    # every code cell comes after a markdown cell that explains it
    kinds = [c["cell_type"] for c in nb["cells"]]
    assert all(kinds[i - 1] == "markdown" for i, k in enumerate(kinds) if k == "code")


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    """The notebook after a run in a kernel whose interpreter is sys.executable."""
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    kernelspec = pytest.importorskip("ipykernel.kernelspec")
    from jupyter_client.kernelspec import KernelSpecManager
    from jupyter_client.manager import AsyncKernelManager

    tmp = tmp_path_factory.mktemp("notebook")
    # a kernel spec of our own: argv[0] is this interpreter, whatever kernel specs the user
    # or the system have installed under the name python3
    kernelspec.write_kernel_spec(tmp / "kernels" / KERNEL,
                                 overrides={"display_name": "dualkin test kernel"})
    ksm = KernelSpecManager(kernel_dirs=[str(tmp / "kernels")], ensure_native_kernel=False)
    assert ksm.get_kernel_spec(KERNEL).argv[0] == sys.executable
    km = AsyncKernelManager(kernel_name=KERNEL, kernel_spec_manager=ksm)

    nb = nbformat.read(NOTEBOOK, as_version=4)
    probe = nbformat.v4.new_code_cell(
        "import json as _j, os as _o, sys as _s\nimport dualkin as _d\n"
        "print(_j.dumps([_s.prefix, _d.__file__, _o.getcwd()]))")
    nb.cells.append(probe)
    work = tmp / "cwd"
    work.mkdir()
    client = nbclient.NotebookClient(nb, km=km, timeout=CELL_TIMEOUT, allow_errors=False,
                                     resources={"metadata": {"path": str(work)}})
    # raises CellExecutionError if a cell fails; shuts the kernel down in any case
    client.execute(cleanup_kc=True, env=env_with_src())
    prefix, dualkin_file, cwd = json.loads(probe.outputs[-1]["text"])
    nb.cells.pop()
    import dualkin

    assert (prefix, Path(dualkin_file), Path(cwd)) == (sys.prefix, Path(dualkin.__file__), work)
    return nb


def test_every_cell_ran_without_error(executed):
    code = [c for c in executed.cells if c.cell_type == "code"]
    assert all(c.execution_count is not None for c in code)
    errors = [o for c in code for o in c.outputs if o.output_type == "error"]
    assert errors == [], errors


def test_scene_cell_shows_the_meshcat_page(executed):
    from dualkin.viz.scene import viewer as vviewer
    from dualkin.viz.transport import static_html

    pages = outputs_with(tagged(executed, "scene"), "text/html")
    assert len(pages) == 1
    frames = re.findall(r'<iframe srcdoc="([^"]*)"', pages[0])
    assert len(frames) == 1
    page = html.unescape(frames[0])
    assert len(page) > 100_000 and static_html.count_scene_commands(page) > 0
    assert static_html.external_references(page) == []
    commands = static_html.read_scene_commands(page)
    objects = static_html.scene_objects(commands)
    meshes = [p for p in objects if p.startswith(vviewer.ROBOT_ROOT)]
    overlays = [p for p in objects if p.startswith(vviewer.OVERLAY_ROOT)]
    assert len(meshes) >= 10 and len(overlays) >= 5, sorted(objects)
    anim = static_html.scene_animation(commands)
    assert anim and {len(a.frames) for a in anim.values()} == {60}


def test_plot_cell_shows_a_plot(executed, tmp_path):
    from dualkin.viz.transport import png as vpng

    pngs = outputs_with(tagged(executed, "plot"), "image/png")
    assert len(pngs) == 1
    path = tmp_path / "plot.png"
    path.write_bytes(base64.b64decode(pngs[0]))
    img = vpng.read_png(path).astype(int)                    # (H, W, 3)
    assert img.shape[0] >= 200 and img.shape[1] >= 300
    background = img[0, 0]
    assert (np.abs(img - background).max(axis=-1) > 40).mean() > 0.01   # not blank
    # the three coordinate colours (matplotlib's tab:red, tab:green, tab:blue) are drawn
    for rgb in ((214, 39, 40), (44, 160, 44), (31, 119, 180)):
        assert (np.abs(img - rgb).max(axis=-1) < 20).sum() > 200, rgb
