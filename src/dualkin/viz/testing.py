"""Test support: a fake meshcat visualizer that needs no server.

``FakeVisualizer`` is :class:`dualkin.viz.transport.recorder.SceneRecorder`: it records node names,
lowered objects, the 4x4 transforms given to ``set_transform`` and properties (``visible``
toggles), and can still produce the static HTML. Use it as ``Viewer(viewer=FakeVisualizer())``.
"""

from __future__ import annotations

from .transport.recorder import MeshcatPath, SceneRecorder

__all__ = ["FakeVisualizer", "MeshcatPath"]


class FakeVisualizer(SceneRecorder):
    """A recording stand-in for ``meshcat.Visualizer`` (see :class:`SceneRecorder`)."""

    def __getitem__(self, path: str) -> FakeVisualizer:
        return FakeVisualizer(_state=self._state, _path=self.path.append(path))
