"""The subset of ``meshcat.Visualizer`` that dualkin.viz uses.

A real ``meshcat.Visualizer``, :class:`dualkin.viz.transport.recorder.SceneRecorder` and the test
fake (:class:`dualkin.viz.testing.FakeVisualizer`) all satisfy it, so a
:class:`~dualkin.viz.scene.viewer.Viewer` can be built on any of them (``Viewer(viewer=...)``).

Pinocchio's ``MeshcatVisualizer`` (used to load robot meshes) additionally reads
``node.path`` (an object with ``lower()``) and calls ``node.window.send(command)`` for
Collada meshes; both are part of the protocol.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

__all__ = ["VisualizerLike"]


@runtime_checkable
class VisualizerLike(Protocol):
    path: Any
    window: Any

    def __getitem__(self, path: str) -> VisualizerLike: ...

    def set_object(self, geometry, material=None) -> Any: ...

    def set_transform(self, matrix) -> Any: ...

    def set_property(self, key: str, value) -> Any: ...

    def delete(self) -> Any: ...

    def set_animation(self, animation, play: bool = True, repetitions: int = 1) -> Any: ...

    def static_html(self) -> str: ...
