"""Read and write meshcat's static HTML.

How meshcat 0.3.2 serialises a scene (``meshcat/servers/zmqserver.py``, ``get_scene``): the
server walks its scene tree depth first and, for each node, emits the node's
``set_object``, then its ``set_property`` commands in order, then its ``set_transform``,
then its ``set_animation`` (the animation of ``Visualizer.set_animation`` sits on the root
node, so it comes first). Each command is the msgpack (``umsgpack``) encoding of the
lowered command dict, base64-encoded into

    fetch("data:application/octet-binary;base64,<...>")
        .then(res => res.arrayBuffer())
        .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));

inside one page that inlines ``viewer/dist/main.min.js`` (three.js and the viewer, ~850 kB),
so the page needs no network. ``set_transform`` matrices are 16 floats, column-major
(``matrix.T.flatten()``); animation tracks hold ``position`` (vector3) and ``quaternion``
(x, y, z, w) keyed by frame number, with the clip's ``fps``.

:func:`read_scene_commands` decodes every command back; :func:`scene_transforms`,
:func:`scene_properties`, :func:`scene_objects` and :func:`scene_animation` index them by
node path. :func:`build_static_html` writes the same page from packed commands (used by
the in-process :class:`dualkin.viz.transport.recorder.SceneRecorder`).
"""

from __future__ import annotations

import base64
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = [
    "AnimatedNode",
    "build_static_html",
    "count_scene_commands",
    "external_references",
    "meshcat_main_js",
    "read_scene_commands",
    "scene_animation",
    "scene_objects",
    "scene_properties",
    "scene_transforms",
]

_COMMAND_RE = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)')


def _unpack(data: bytes):
    import umsgpack  # meshcat's own msgpack implementation (a meshcat dependency)

    return umsgpack.unpackb(data)


def _pack(obj) -> bytes:
    import umsgpack

    return umsgpack.packb(obj)


def count_scene_commands(html: str) -> int:
    """Number of drawing commands embedded in a static meshcat page."""
    return len(_COMMAND_RE.findall(html))


def read_scene_commands(html: str) -> list[dict]:
    """Decode every command of a meshcat static HTML page, in page order.

    Each is the lowered command dict (``type``, ``path``, and ``object`` / ``matrix`` /
    ``property``+``value`` / ``animations``+``options``), as sent to the viewer.
    """
    if isinstance(html, (bytes, bytearray)):
        html = html.decode("utf-8")
    return [_unpack(base64.b64decode(b)) for b in _COMMAND_RE.findall(html)]


def _matrix(flat) -> np.ndarray:
    return np.asarray(flat, dtype=float).reshape(4, 4).T


def scene_transforms(commands: list[dict]) -> dict[str, np.ndarray]:
    """``{path: 4x4}`` of the last ``set_transform`` of each node."""
    return {c["path"]: _matrix(c["matrix"]) for c in commands if c["type"] == "set_transform"}


def scene_properties(commands: list[dict]) -> dict[str, dict]:
    """``{path: {property: value}}`` (last value wins)."""
    out: dict[str, dict] = {}
    for c in commands:
        if c["type"] == "set_property":
            out.setdefault(c["path"], {})[c["property"]] = c["value"]
    return out


def scene_objects(commands: list[dict]) -> dict[str, dict]:
    """``{path: object dict}`` of ``set_object`` commands (three.js JSON, with meshcat's
    ``_meshfile_*`` extensions)."""
    return {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}


@dataclass(frozen=True)
class AnimatedNode:
    """The keyframes of one animated node: ``frames`` (K,), ``matrices`` (K, 4, 4), ``fps``."""

    path: str
    fps: float
    frames: np.ndarray
    matrices: np.ndarray

    @property
    def times(self) -> np.ndarray:
        return self.frames / self.fps


def _matrices_from_tracks(pos: np.ndarray, quat_xyzw: np.ndarray) -> np.ndarray:
    x, y, z, w = np.moveaxis(quat_xyzw / np.linalg.norm(quat_xyzw, axis=-1, keepdims=True), -1, 0)
    T = np.zeros((len(pos), 4, 4))
    T[:, 0, 0] = 1 - 2 * (y * y + z * z)
    T[:, 0, 1] = 2 * (x * y - z * w)
    T[:, 0, 2] = 2 * (x * z + y * w)
    T[:, 1, 0] = 2 * (x * y + z * w)
    T[:, 1, 1] = 1 - 2 * (x * x + z * z)
    T[:, 1, 2] = 2 * (y * z - x * w)
    T[:, 2, 0] = 2 * (x * z - y * w)
    T[:, 2, 1] = 2 * (y * z + x * w)
    T[:, 2, 2] = 1 - 2 * (x * x + y * y)
    T[:, :3, 3] = pos
    T[:, 3, 3] = 1
    return T


def scene_animation(commands: list[dict]) -> dict[str, AnimatedNode]:
    """``{path: AnimatedNode}`` from the last ``set_animation`` command (``{}`` if none).

    Tracks other than position + quaternion are ignored.
    """
    anims = [c for c in commands if c["type"] == "set_animation"]
    if not anims:
        return {}
    out = {}
    for entry in anims[-1]["animations"]:
        clip = entry["clip"]
        tracks = {t["name"]: t for t in clip["tracks"]}
        if ".position" not in tracks or ".quaternion" not in tracks:
            continue
        pk, qk = tracks[".position"]["keys"], tracks[".quaternion"]["keys"]
        frames = np.array([k["time"] for k in pk], dtype=float)
        if [k["time"] for k in qk] != list(frames):
            raise ValueError(f"position and quaternion keys differ for {entry['path']}")
        pos = np.array([k["value"] for k in pk], dtype=float)
        quat = np.array([k["value"] for k in qk], dtype=float)
        out[entry["path"]] = AnimatedNode(entry["path"], float(clip["fps"]), frames,
                                          _matrices_from_tracks(pos, quat))
    return out


_EXTERNAL_RE = re.compile(
    r"""(?:<script[^>]*\bsrc\s*=\s*["']?|<link[^>]*\bhref\s*=\s*["']?|<img[^>]*\bsrc\s*=\s*["']?"""
    r"""|@import\s+(?:url\()?["']?|url\(\s*["']?|\bimport\s*\(\s*["']|\bfrom\s+["'])"""
    r"""((?:https?:)?//[^"')\s>]+)""", re.IGNORECASE)


def external_references(html: str) -> list[str]:
    """URLs a page would fetch from the network: ``<script src>``, ``<link href>``,
    ``<img src>``, CSS ``url()`` / ``@import``, JS ``import``. Namespace strings such as
    ``http://www.w3.org/1999/xhtml`` inside the inlined three.js are not references.
    (The browser tests additionally watch the requests the page really makes.)
    """
    return _EXTERNAL_RE.findall(html)


def meshcat_main_js() -> str:
    """The text of meshcat's ``viewer/dist/main.min.js`` (found without importing meshcat)."""
    import importlib.util

    spec = importlib.util.find_spec("meshcat")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError("meshcat is not installed (pip install 'meshcat>=0.3,<0.4')")
    root = Path(next(iter(spec.submodule_search_locations)))
    return (root / "viewer" / "dist" / "main.min.js").read_text(encoding="utf-8")


def _create_command(data: bytes) -> str:
    # byte-for-byte the text meshcat's server writes (zmqserver.create_command)
    return """
fetch("data:application/octet-binary;base64,{}")
    .then(res => res.arrayBuffer())
    .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));
    """.format(base64.b64encode(data).decode("utf-8"))


# meshcat's get_scene page, verbatim
_PAGE = """
                <!DOCTYPE html>
                <html>
                    <head> <meta charset=utf-8> <title>MeshCat</title> </head>
                    <body>
                        <div id="meshcat-pane">
                        </div>
                        <script>
                            {mainminjs}
                        </script>
                        <script>
                            var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
                            {commands}
                        </script>
                         <style>
                            body {{margin: 0; }}
                            #meshcat-pane {{
                                width: 100vw;
                                height: 100vh;
                                overflow: hidden;
                            }}
                        </style>
                        <script id="embedded-json"></script>
                    </body>
                </html>
            """


def build_static_html(packed_commands: list[bytes]) -> str:
    """A static page identical in form to meshcat's ``get_scene`` answer."""
    commands = "".join(_create_command(d) for d in packed_commands)
    return _PAGE.format(mainminjs=meshcat_main_js(), commands=commands)
