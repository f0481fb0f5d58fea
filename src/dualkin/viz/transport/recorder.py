"""An in-process stand-in for ``meshcat.Visualizer`` + its server: records the scene.

:class:`SceneRecorder` implements the :class:`~dualkin.viz.scene.protocol.VisualizerLike`
subset that dualkin and Pinocchio's ``MeshcatVisualizer`` use (``__getitem__``,
``set_object``, ``set_transform``, ``set_property``, ``delete``, ``set_animation``,
``static_html``, ``window.send``, ``path``). Commands are lowered and msgpack-packed
exactly as ``meshcat.Visualizer`` sends them and stored in a scene tree with the server's
semantics (``set_object`` clears the node's properties, ``delete`` drops the subtree), so
``static_html()`` gives the same page the server would, without a server process.

It is both the offline backend of :class:`~dualkin.viz.scene.viewer.Viewer` (``offline=True``:
HTML/PNG export with no server) and the fake of the unit tests (``dualkin.viz.testing``):
``transforms``, ``objects``, ``properties``, ``commands`` expose what was drawn.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .static_html import _pack, build_static_html

__all__ = ["MeshcatPath", "SceneRecorder"]


class MeshcatPath:
    """Same semantics as ``meshcat.path.Path``: ``append`` splits on '/', and an empty
    element (a leading '/') restarts from the scene root."""

    __slots__ = ["entries"]

    def __init__(self, entries: tuple[str, ...] = ()):
        self.entries = tuple(entries)

    def append(self, other: str) -> MeshcatPath:
        new = self.entries
        for element in other.split("/"):
            new = () if len(element) == 0 else new + (element,)
        return MeshcatPath(new)

    def lower(self) -> str:
        return "/" + "/".join(self.entries)

    def __hash__(self) -> int:
        return hash(self.entries)

    def __eq__(self, other) -> bool:
        return getattr(other, "entries", None) == self.entries

    def __repr__(self) -> str:
        return f"MeshcatPath({self.lower()!r})"


@dataclass
class _Node:
    object: tuple | None = None           # (packed, lowered, command object)
    properties: list = field(default_factory=list)
    transform: tuple | None = None
    animation: tuple | None = None
    children: dict = field(default_factory=dict)

    def find(self, entries) -> _Node:
        node = self
        for e in entries:
            node = node.children.setdefault(e, _Node())
        return node

    def walk(self, prefix: str = ""):
        yield prefix or "/", self
        for name, child in self.children.items():
            yield from child.walk(f"{prefix}/{name}")


class _State:
    def __init__(self):
        self.tree = _Node()
        self.commands: list[dict] = []


class _Window:
    """The ``window`` attribute Pinocchio's DAE loader sends raw commands through."""

    def __init__(self, state: _State):
        self._state = state

    def send(self, command) -> None:
        lowered = command.lower()
        packed = _pack(lowered)
        st = self._state
        st.commands.append(lowered)
        kind = lowered["type"]
        entries = [e for e in lowered.get("path", "").split("/") if e]
        entry = (packed, lowered, command)
        if kind == "set_object":
            node = st.tree.find(entries)
            node.object = entry
            node.properties = []
        elif kind == "set_transform":
            st.tree.find(entries).transform = entry
        elif kind == "set_property":
            st.tree.find(entries).properties.append(entry)
        elif kind == "set_animation":
            st.tree.find(entries).animation = entry
        elif kind == "delete":
            if entries:
                parent = st.tree.find(entries[:-1])
                parent.children.pop(entries[-1], None)
            else:
                st.tree = _Node()
        else:
            raise ValueError(f"unsupported meshcat command {kind!r}")


class SceneRecorder:
    """Records meshcat commands; see the module docstring. ``SceneRecorder()`` is the root
    (path ``/meshcat``, like ``meshcat.Visualizer``); ``rec["/a/b"]`` views into the same
    scene."""

    def __init__(self, *, _state: _State | None = None, _path: MeshcatPath | None = None):
        self._state = _State() if _state is None else _state
        self.path = MeshcatPath(("meshcat",)) if _path is None else _path
        self.window = _Window(self._state)

    # -- meshcat.Visualizer API -----------------------------------------------------------
    def __getitem__(self, path: str) -> SceneRecorder:
        return SceneRecorder(_state=self._state, _path=self.path.append(path))

    def set_object(self, geometry, material=None) -> None:
        from meshcat.commands import SetObject

        self.window.send(SetObject(geometry, material, self.path))

    def set_transform(self, matrix=None) -> None:
        from meshcat.commands import SetTransform

        M = np.eye(4) if matrix is None else np.asarray(matrix, dtype=float)
        if M.shape != (4, 4):
            raise ValueError(f"transform must be 4x4, got {M.shape}")
        self.window.send(SetTransform(M, self.path))

    def set_property(self, key: str, value) -> None:
        from meshcat.commands import SetProperty

        self.window.send(SetProperty(key, value, self.path))

    def set_animation(self, animation, play: bool = True, repetitions: int = 1) -> None:
        from meshcat.commands import SetAnimation

        self.window.send(SetAnimation(animation, play=play, repetitions=repetitions))

    def delete(self) -> None:
        from meshcat.commands import Delete

        self.window.send(Delete(self.path))

    def static_html(self) -> str:
        return build_static_html(self.packed_scene())

    def url(self) -> None:
        return None

    def get_image(self, *args, **kwargs):
        raise RuntimeError("a SceneRecorder has no browser to capture an image from; "
                           "use dualkin.viz.render_png on its static HTML")

    # -- inspection -----------------------------------------------------------------------
    def packed_scene(self) -> list[bytes]:
        """Packed commands in the server's ``get_scene`` order."""
        out = []
        for _, node in self._state.tree.walk():
            if node.object is not None:
                out.append(node.object[0])
            out.extend(p[0] for p in node.properties)
            if node.transform is not None:
                out.append(node.transform[0])
            if node.animation is not None:
                out.append(node.animation[0])
        return out

    @property
    def commands(self) -> list[dict]:
        """Every lowered command sent so far, in order (deleted ones included)."""
        return list(self._state.commands)

    def _nodes(self):
        return list(self._state.tree.walk())

    @property
    def transforms(self) -> dict[str, np.ndarray]:
        """``{path: 4x4}`` of the current scene (the matrix given to ``set_transform``)."""
        return {p: np.asarray(n.transform[2].matrix, dtype=float)
                for p, n in self._nodes() if n.transform is not None}

    @property
    def objects(self) -> dict[str, dict]:
        """``{path: lowered object}`` of the current scene."""
        return {p: n.object[1]["object"] for p, n in self._nodes() if n.object is not None}

    @property
    def object_commands(self) -> dict:
        """``{path: command}``: the ``SetObject`` (``.object.geometry``, ``.object.material``)
        or the raw object Pinocchio sent (its ``DaeMeshGeometry``)."""
        return {p: n.object[2] for p, n in self._nodes() if n.object is not None}

    @property
    def properties(self) -> dict[str, dict]:
        """``{path: {property: value}}`` of the current scene (last value wins)."""
        out = {}
        for p, n in self._nodes():
            if n.properties:
                out[p] = {e[1]["property"]: e[1]["value"] for e in n.properties}
        return out

    @property
    def animation(self) -> dict | None:
        """The lowered ``set_animation`` command of the scene, or ``None``."""
        node = self._state.tree
        return None if node.animation is None else node.animation[1]

    def node_paths(self) -> list[str]:
        """Paths of nodes that hold an object, a transform or a property."""
        return [p for p, n in self._nodes()
                if n.object is not None or n.transform is not None or n.properties]

    def __repr__(self) -> str:
        return f"<SceneRecorder at {self.path.lower()}: {len(self._state.commands)} commands>"
