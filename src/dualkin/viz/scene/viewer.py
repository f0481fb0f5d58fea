"""``Viewer``: a meshcat scene with robots, dual-kinematics overlays and animations.

Scene layout (all absolute meshcat paths)::

    /dualkin/robots/<name>/visuals/<geometry>   robot meshes (RobotVisual)
    /dualkin/overlays/<name>[/...]              overlays; toggled by their "visible" property
    /dualkin/ground/lines                       the ground grid (draw_ground_grid)
    /Cameras/default/rotated/<object>           camera ("position" property, see set_camera)

Backends: a meshcat server started and owned by the viewer (default), an existing server
(``zmq_url=``), an in-process :class:`~dualkin.viz.transport.recorder.SceneRecorder`
(``offline=True``: static HTML and PNG with no server), or any object following
:class:`~dualkin.viz.scene.protocol.VisualizerLike` (``viewer=``, e.g. the test fake).

Camera (meshcat 0.3.2): the viewer's camera sits in ``/Cameras/default/rotated``, a frame
rotated by +90° about x (three.js is y-up), and its orbit controls look at the world
origin; Pinocchio's ``setCameraPosition``/``setCameraTarget`` call ``set_cam_pos`` /
``set_cam_target``, which meshcat 0.3.2 does not have (``AttributeError``).
:meth:`Viewer.set_camera` sets the ``position`` property of the camera object with the
world → y-up change (x, y, z) → (x, z, -y). To look at another point c, the scene root
``/dualkin`` is translated by −c (``set_camera(position, target=c)``); :meth:`Viewer.frame`
chooses position and target so that given points fill the picture.
"""

from __future__ import annotations

import contextlib
import io
import re
import tempfile
from pathlib import Path

import numpy as np

from ..transport.server import MeshcatServer, ServerError
from . import overlays as _ov
from .geometry import as_rgba, line_from_plucker, screw_from_twist

__all__ = ["ExportError", "GROUND_PATH", "OVERLAY_ROOT", "ROBOT_ROOT", "SCENE_ROOT", "Viewer"]

SCENE_ROOT = "/dualkin"
OVERLAY_ROOT = "/dualkin/overlays"
GROUND_PATH = "/dualkin/ground"
ROBOT_ROOT = "/dualkin/robots"
CAMERA_PATH = "/Cameras/default/rotated/<object>"

_OVERLAY_NAME = re.compile(r"[A-Za-z0-9_.\-]+(/[A-Za-z0-9_.\-]+)*")


def _translation(t) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = t
    return T


class ExportError(OSError):
    """The static HTML could not be written."""


def _connect(zmq_url: str, timeout: float):
    """A ``meshcat.Visualizer`` on an existing server, with send/receive timeouts (a plain
    ``Visualizer(zmq_url)`` blocks forever when nothing answers) and without its print."""
    import zmq
    from meshcat.visualizer import ViewerWindow, Visualizer

    win = ViewerWindow.__new__(ViewerWindow)
    win.server_proc = None
    win.zmq_url = zmq_url
    ms = int(timeout * 1000)

    def connect():
        win.connect_zmq()
        for opt, val in ((zmq.LINGER, 0), (zmq.RCVTIMEO, ms), (zmq.SNDTIMEO, ms)):
            win.zmq_socket.setsockopt(opt, val)

    connect()
    try:
        win.web_url = win.request_web_url()
    except zmq.Again:
        win.zmq_socket.close(linger=0)
        raise ServerError(f"no meshcat server answered at {zmq_url} within {timeout:g} s") \
            from None
    # meshcat reconnects after asking for the URL (its ViewerWindow.__init__ explains why)
    old = win.zmq_socket
    connect()
    old.close(linger=0)
    with contextlib.redirect_stdout(io.StringIO()):
        return Visualizer(window=win)


class Viewer:
    """A meshcat scene for dualkin (see the module docstring for backends and layout).

    ``Viewer()`` starts a server (ZMQ from port 6000, HTTP from 7000, next free ports);
    ``url`` is the page to open. Use as a context manager or call ``close()``: the server
    process ends then (and at interpreter exit at the latest).
    """

    def __init__(self, viewer=None, *, offline: bool = False, zmq_url: str | None = None,
                 zmq_port: int | None = None, http_port: int | None = None,
                 host: str = "127.0.0.1", port_tries: int = 100, timeout: float = 30.0):
        self._server: MeshcatServer | None = None
        self._socket = None
        self._closed = False
        self._overlays: dict[str, bool] = {}
        self._groups: dict[str, bool] = {}           # visibility set on a group prefix
        self.robots: dict[str, object] = {}
        self._ground = False
        #: the :class:`~dualkin.viz.scene.camera.Camera` last set (None: meshcat's default)
        self.camera = None
        #: the :class:`~dualkin.viz.app.dual_geometry.DualGeometry` drawn by
        #: :func:`dualkin.viz.view`
        self.dual_geometry = None
        #: the :class:`~dualkin.ik.IKResult` of a view of a solve (``view(ik_target=...)``)
        self.ik = None
        if sum(x is not None for x in (viewer, zmq_url)) + bool(offline) > 1:
            raise ValueError("give at most one of viewer=, zmq_url=, offline=True")
        if viewer is not None:
            self._vis = viewer
        elif offline:
            from ..transport.recorder import SceneRecorder

            self._vis = SceneRecorder()
        else:
            if zmq_url is None:
                self._server = MeshcatServer(zmq_port, http_port, host=host,
                                             port_tries=port_tries, start_timeout=timeout)
                zmq_url = self._server.zmq_url
            try:
                self._vis = _connect(zmq_url, timeout)
            except BaseException:
                self.close()
                raise
            self._socket = self._vis.window.zmq_socket

    # -- lifecycle ------------------------------------------------------------------------
    @property
    def vis(self):
        """The underlying meshcat-like visualizer (root node ``/meshcat``)."""
        self._check_open()
        return self._vis

    @property
    def server(self) -> MeshcatServer | None:
        return self._server

    @property
    def url(self) -> str | None:
        """The viewer page (``http://127.0.0.1:<port>/static/``), or None offline."""
        if self._server is not None:
            return self._server.web_url
        url = getattr(self._vis, "url", None)
        return url() if callable(url) else url

    @property
    def closed(self) -> bool:
        return self._closed

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("this Viewer is closed")

    def close(self) -> None:
        """Close the connection and end an owned server (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._socket is not None:
                self._socket.close(linger=0)
        finally:
            if self._server is not None:
                self._server.close()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __getitem__(self, path: str):
        return self.vis[path]

    def open(self) -> Viewer:
        """Open ``url`` in the default web browser."""
        import webbrowser

        if not self.url:
            raise RuntimeError("no live viewer to open (offline scene): export_html instead")
        webbrowser.open(self.url, new=2)
        return self

    def __repr__(self) -> str:
        kind = ("closed" if self._closed else self.url or type(self._vis).__name__)
        return f"<dualkin.viz.Viewer {kind}: {len(self.robots)} robots, " \
               f"{len(self._overlays)} overlays>"

    # -- scene settings -------------------------------------------------------------------
    def set_camera(self, position, *, target=None, zoom: float | None = None) -> None:
        """Put the camera at world ``position`` (z up), looking at world ``target`` (default
        the origin); mouse orbits then turn about ``target``.

        meshcat 0.3.2 has no camera-target command and its orbit controls look at the world
        origin (translating the camera group does not move what it looks at: three.js'
        ``lookAt`` takes world coordinates — checked in Chromium). So a target c translates
        the scene root ``/dualkin`` by −c and puts the camera at ``position − c``: every
        robot, overlay and the ground grid move together, meshcat's own ``/Grid`` and
        ``/Axes`` (at the world origin) do not, so a target other than the origin hides
        ``/Axes`` (draw a triad at the identity to mark the world origin)."""
        from .camera import Camera

        p = np.asarray(position, dtype=float).reshape(-1)
        c = np.zeros(3) if target is None else np.asarray(target, dtype=float).reshape(-1)
        cam = Camera(p, c)                     # checks: 3 finite numbers each, distinct
        rel = cam.position - cam.target
        self.vis[SCENE_ROOT].set_transform(_translation(-cam.target))
        if np.any(cam.target != 0):
            # meshcat's axes mark the world origin, which the picture no longer shows there
            self.show_axes(False)
        node = self.vis[CAMERA_PATH]
        node.set_property("position", [float(rel[0]), float(rel[2]), float(-rel[1])])
        if zoom is not None:
            node.set_property("zoom", float(zoom))
        self.camera = cam

    def frame(self, points, *, aspect: float = 4 / 3, grid: bool = True, **kwargs):
        """Aim the camera at ``points`` (N, 3), or (K, N, 3) for K moments of an animation
        (e.g. :meth:`RobotVisual.bounding_points` of every key frame), with :func:`~dualkin.viz.scene.camera.frame_points`
        (``aspect`` = width / height of the picture; ``kwargs``: its ``azimuth``,
        ``elevation``, ``fill``) and, with ``grid``, lay a ground grid under them sized so
        that its far edge stays in the picture (meshcat's own grid is hidden then).
        Returns the :class:`~dualkin.viz.scene.camera.Camera`."""
        from .camera import frame_points, grid_half_size

        cam = frame_points(points, aspect=aspect, **kwargs)
        P = np.asarray(points, dtype=float).reshape(-1, 3)
        self.set_camera(cam.position, target=cam.target)
        if grid:
            centre = 0.5 * (P[:, :2].min(axis=0) + P[:, :2].max(axis=0))   # the footprint's
            foot = float(np.max(np.linalg.norm(P[:, :2] - centre, axis=1)))
            half = grid_half_size(cam, centre, aspect, largest=max(3.0 * foot, 1.0))
            self.draw_ground_grid(centre, max(half, 1.2 * foot, 0.1))
        return cam

    def draw_ground_grid(self, center, half_size: float, spacing: float | None = None,
                         color=0x9A9A9A) -> str:
        """A ground grid (z = 0) at ``/dualkin/ground`` (:func:`~dualkin.viz.scene.overlays.
        draw_grid`: 1-pixel lines in short segments, so it renders in headless Chromium too);
        hides meshcat's ``/Grid``. :meth:`show_grid` toggles both."""
        node = self.vis[GROUND_PATH]
        node.delete()
        _ov.draw_grid(node, center, half_size, spacing, color)
        self._ground = True
        self.vis["/Grid"].set_property("visible", False)
        return GROUND_PATH

    def set_background(self, top=None, bottom=None, *, visible: bool | None = None) -> None:
        """Background gradient colours (any colour :func:`~dualkin.viz.scene.geometry.as_rgba`
        accepts; ``bottom`` defaults to ``top``) and visibility (hidden = transparent)."""
        node = self.vis["/Background"]
        if top is not None:
            bottom = top if bottom is None else bottom
            node.set_property("top_color", list(as_rgba(top)[:3]))
            node.set_property("bottom_color", list(as_rgba(bottom)[:3]))
        if visible is not None:
            node.set_property("visible", bool(visible))

    def show_grid(self, visible: bool = True) -> None:
        """Show or hide the ground grid: dualkin's (:meth:`draw_ground_grid`) if drawn,
        else meshcat's ``/Grid``."""
        if self._ground:
            self.vis[GROUND_PATH].set_property("visible", bool(visible))
        else:
            self.vis["/Grid"].set_property("visible", bool(visible))

    def show_axes(self, visible: bool = True) -> None:
        self.vis["/Axes"].set_property("visible", bool(visible))

    # -- robots ---------------------------------------------------------------------------
    def add_robot(self, model, visual_model, *, name: str = "robot", collision_model=None,
                  color=None, opacity: float | None = None, joint_placements=None):
        """Load a robot's visual meshes (Pinocchio's MeshcatVisualizer loader) under
        ``/dualkin/robots/<name>``; ``color``/``opacity`` give one material to every mesh
        (a translucent ghost: ``opacity=0.3``). Place it with
        ``robot.set_joint_placements(oMi)`` or ``joint_placements=`` here.
        Returns a :class:`~dualkin.viz.scene.robot.RobotVisual`."""
        from .robot import RobotVisual

        if name in self.robots:
            self.vis[f"{ROBOT_ROOT}/{name}"].delete()
        robot = RobotVisual(self.vis, model, visual_model, name=name,
                            collision_model=collision_model, color=color, opacity=opacity,
                            root=ROBOT_ROOT)
        self.robots[name] = robot
        if joint_placements is not None:
            robot.set_joint_placements(joint_placements)
        return robot

    # -- overlays -------------------------------------------------------------------------
    def overlay_path(self, name: str) -> str:
        if not _OVERLAY_NAME.fullmatch(name):
            raise ValueError(f"overlay name must be like 'a', 'a/b' (letters, digits, _ . -), "
                             f"got {name!r}")
        return f"{OVERLAY_ROOT}/{name}"

    @property
    def overlay_names(self) -> list[str]:
        return list(self._overlays)

    def _new_overlay(self, name: str):
        path = self.overlay_path(name)
        node = self.vis[path]
        # a redraw replaces the overlay (and whatever was below its path)
        node.delete()
        self._forget(name)
        return node

    def _finish_overlay(self, name: str, node, visible: bool) -> str:
        node.set_property("visible", bool(visible))
        self._overlays[name] = bool(visible)
        return self.overlay_path(name)

    def _draw(self, name: str, fn, *args, visible: bool = True, **kwargs) -> str:
        node = self._new_overlay(name)
        fn(node, *args, **kwargs)
        return self._finish_overlay(name, node, visible)

    def draw_line(self, name: str, point, direction, length: float = 2.0,
                  radius: float = 0.004, color=0xFF00FF, *, opacity=None,
                  visible: bool = True) -> str:
        """A Plücker line (infinite line through ``point`` along ``direction``) clipped to
        ``length``, centred at its foot (closest point to the origin). Returns its path."""
        return self._draw(name, _ov.draw_line, point, direction, length, radius, color,
                          opacity, visible=visible)

    def draw_plucker_line(self, name: str, direction, moment, length: float = 2.0,
                          radius: float = 0.004, color=0xFF00FF, **kw) -> str:
        """The line of Plücker coordinates (d, m = p × d)."""
        foot, u = line_from_plucker(direction, moment)
        return self.draw_line(name, foot, u, length, radius, color, **kw)

    def draw_arrow(self, name: str, origin, vector, radius: float = 0.006, color=0xFF8000, *,
                   opacity=None, head_radius=None, head_length=None,
                   visible: bool = True) -> str:
        """An arrow from ``origin`` to ``origin + vector`` (cylinder + cone)."""
        return self._draw(name, _ov.draw_arrow, origin, vector, radius, color, opacity,
                          head_radius, head_length, visible=visible)

    def draw_triad(self, name: str, T, scale: float = 0.1, *, radius=None,
                   colors=_ov.AXIS_COLORS, opacity=None, visible: bool = True) -> str:
        """A frame at the 4x4 pose ``T``: the overlay node's transform is ``T``."""
        return self._draw(name, _ov.draw_triad, T, scale, radius, colors, opacity,
                          visible=visible)

    def draw_triads(self, name: str, Ts, scale: float = 0.1, *, radius=None,
                    colors=_ov.AXIS_COLORS, opacity=None, visible: bool = True) -> str:
        """Frames at each of ``Ts`` (N, 4, 4), as children ``<name>/0``, ``<name>/1``, …
        of one overlay (toggled together)."""
        Ts = np.asarray(Ts, dtype=float).reshape(-1, 4, 4)
        node = self._new_overlay(name)
        for i, T in enumerate(Ts):
            _ov.draw_triad(node[str(i)], T, scale, radius, colors, opacity)
        return self._finish_overlay(name, node, visible)

    def draw_screw_axis(self, name: str, point, direction, pitch: float, length: float = 1.0,
                        radius: float = 0.004, color=0xFFD700, *, helix_radius: float = 0.04,
                        turns: float = 1.5, helix_color=None, opacity=None,
                        visible: bool = True) -> str:
        """A screw axis with a helix of the given ``pitch`` (length per radian; 0 = pure
        rotation, ±inf = pure translation)."""
        return self._draw(name, _ov.draw_screw_axis, point, direction, pitch, length, radius,
                          helix_radius, turns, color, helix_color, opacity, visible=visible)

    def draw_twist(self, name: str, point_on_axis, axis_direction, angular: float,
                   linear: float, *, length: float = 1.0, radius: float = 0.004,
                   scale_angular: float = 1.0, scale_linear: float = 0.2,
                   arc_radius: float = 0.06, color=0x00E0E0, opacity=None,
                   visible: bool = True) -> str:
        """A twist in screw form: ω = angular·u about, v = linear·u along the axis."""
        return self._draw(name, _ov.draw_twist, point_on_axis, axis_direction, angular, linear,
                          length, radius, scale_angular, scale_linear, arc_radius, color,
                          opacity, visible=visible)

    def draw_spatial_twist(self, name: str, omega, v, **kw) -> str:
        """A twist ω + εv (v = velocity of the point at the world origin: Pinocchio's WORLD
        convention) drawn on its screw axis (see :func:`~dualkin.viz.scene.geometry.screw_from_twist`)."""
        point, u, angular, linear = screw_from_twist(omega, v)
        return self.draw_twist(name, point, u, angular, linear, **kw)

    def draw_path(self, name: str, points, color=0x00C0FF, radius: float = 0.004, *,
                  style: str = "tube", markers: bool = False, marker_radius=None,
                  marker_color=None, opacity=None, visible: bool = True) -> str:
        """A polyline (N, 3): a tube mesh (default) or meshcat's 1-pixel ``Line``; optional
        sphere markers at the points."""
        return self._draw(name, _ov.draw_path, points, color, radius, style, markers,
                          marker_radius, marker_color, opacity, visible=visible)

    def draw_markers(self, name: str, points, color=0x40FF40, radius: float = 0.015, *,
                     style: str = "spheres", opacity=None, visible: bool = True) -> str:
        """Markers at (N, 3) points: one merged sphere mesh, or meshcat ``Points``."""
        return self._draw(name, _ov.draw_markers, points, color, radius, style, opacity,
                          visible=visible)

    def set_overlay_pose(self, name: str, T) -> None:
        """Set the 4x4 transform of an overlay's own node: what was drawn in it is then in
        that frame's coordinates (e.g. a joint axis drawn in its joint frame, placed by oMi)."""
        path = self._check_overlay(name)
        T = np.asarray(T, dtype=float)
        if T.shape != (4, 4):
            raise ValueError(f"overlay pose must be 4x4, got {T.shape}")
        self.vis[path].set_transform(T)

    def _check_overlay(self, name: str) -> str:
        path = self.overlay_path(name)
        if not any(n == name or n.startswith(name + "/") for n in self._overlays):
            raise KeyError(f"no overlay {name!r}; overlays: {self.overlay_names}")
        return path

    def set_overlay_visible(self, name: str, visible: bool) -> None:
        """Show or hide an overlay, or a group of them (``name`` a path prefix)."""
        path = self._check_overlay(name)
        self.vis[path].set_property("visible", bool(visible))
        if name in self._overlays:
            self._overlays[name] = bool(visible)
        else:
            self._groups[name] = bool(visible)

    def _own_flag(self, name: str) -> bool:
        return self._overlays.get(name, self._groups.get(name, True))

    def toggle_overlay(self, name: str) -> bool:
        """Flip an overlay's (or a group's) own visibility; returns the new state."""
        self._check_overlay(name)
        state = not self._own_flag(name)
        self.set_overlay_visible(name, state)
        return state

    def overlay_visible(self, name: str) -> bool:
        """Whether an overlay (or group) is shown: its own flag and every enclosing group's
        (meshcat hides a node whose parent is hidden)."""
        self._check_overlay(name)
        parts = name.split("/")
        prefixes = ["/".join(parts[:k]) for k in range(1, len(parts))]
        return self._own_flag(name) and all(self._groups.get(p, True) for p in prefixes)

    def set_overlays_visible(self, visible: bool) -> None:
        """Show or hide every overlay at once (the ``/dualkin/overlays`` group)."""
        self.vis[OVERLAY_ROOT].set_property("visible", bool(visible))

    def _forget(self, name: str) -> None:
        for table in (self._overlays, self._groups):
            for other in [n for n in table if n == name or n.startswith(name + "/")]:
                del table[other]

    def delete_overlay(self, name: str) -> None:
        path = self._check_overlay(name)
        self.vis[path].delete()
        self._forget(name)

    def clear_overlays(self) -> None:
        self.vis[OVERLAY_ROOT].delete()
        self._overlays.clear()
        self._groups.clear()

    # -- animation ------------------------------------------------------------------------
    def animate(self, robot, joint_placements, *, fps: float = 30.0, ghost=None,
                ghost_joint_placements=None, ee_placements=None, ee_name: str = "ee",
                ee_scale: float = 0.1, extra_tracks: dict | None = None, play: bool = True,
                repetitions: int = 1):
        """Animate ``robot`` through joint placements (T, njoints, 4, 4), key frame k at
        time k/fps, with meshcat's animation API.

        ``ghost``: a second :class:`RobotVisual` (e.g. ``add_robot(..., name="ghost",
        opacity=0.3)``) placed by ``ghost_joint_placements``: (njoints, 4, 4) static or
        (T, njoints, 4, 4) animated. ``ee_placements`` (T, 4, 4): an animated triad overlay
        ``ee_name``. ``extra_tracks``: more ``{path: (T, 4, 4)}`` rigid tracks. The scene's
        static pose is frame 0. Replaces any previous animation; returns it.
        """
        from .animation import build_animation

        oMi = np.asarray(joint_placements, dtype=float)
        if oMi.ndim != 4:
            raise ValueError(f"joint placements must be (T, njoints, 4, 4), got {oMi.shape}")
        T = len(oMi)
        tracks: dict[str, np.ndarray] = {}

        def add_robot_tracks(r, placements):
            oMg = r.geometry_placements(placements)          # (T, ngeom, 4, 4), scaled
            for node, M in zip(r._nodes, oMg[0]):
                node.set_transform(M)
            for i, p in enumerate(r.node_paths):
                tracks[p] = oMg[:, i]

        add_robot_tracks(robot, oMi)
        if ghost is not None:
            if ghost_joint_placements is None:
                raise ValueError("ghost given without ghost_joint_placements")
            g = np.asarray(ghost_joint_placements, dtype=float)
            if g.ndim == 3:
                ghost.set_joint_placements(g)
            elif g.ndim == 4 and len(g) == T:
                add_robot_tracks(ghost, g)
            else:
                raise ValueError(f"ghost joint placements must be (njoints, 4, 4) or "
                                 f"({T}, njoints, 4, 4), got {g.shape}")
        if ee_placements is not None:
            ee = np.asarray(ee_placements, dtype=float)
            if ee.shape != (T, 4, 4):
                raise ValueError(f"ee placements must be ({T}, 4, 4), got {ee.shape}")
            tracks[self.draw_triad(ee_name, ee[0], ee_scale)] = ee
        for path, M in (extra_tracks or {}).items():
            tracks[path] = np.asarray(M, dtype=float)
        anim = build_animation(self.vis, tracks, fps)
        self.vis.set_animation(anim, play=play, repetitions=repetitions)
        return anim

    # -- export ---------------------------------------------------------------------------
    def static_html(self) -> str:
        """meshcat's self-contained page of the current scene (no network needed)."""
        return self.vis.static_html()

    def notebook_html(self, height: int = 400) -> str:
        """The current scene for a Jupyter cell: :meth:`static_html` in an ``iframe``
        (``srcdoc``, so the saved notebook shows it with no server), ``height`` pixels
        tall, resizable. A Viewer that ends a cell displays this (``_repr_html_``)."""
        import html

        height = int(height)
        if height <= 0:
            raise ValueError(f"height must be a positive number of pixels, got {height}")
        return (f'<div style="height: {height}px; width: 100%; overflow: hidden; '
                f'resize: both"><iframe srcdoc="{html.escape(self.static_html())}" '
                f'style="width: 100%; height: 100%; border: none"></iframe></div>')

    def _repr_html_(self) -> str:
        return self.notebook_html()

    def export_html(self, path) -> Path:
        """Write :meth:`static_html` to ``path``; :class:`ExportError` names the path."""
        path = Path(path)
        html = self.static_html()
        try:
            path.write_text(html, encoding="utf-8")
        except OSError as exc:
            raise ExportError(exc.errno, f"cannot write the scene HTML to {path}: "
                              f"{exc.strerror or exc}", str(path)) from exc
        return path

    def render_png(self, png_path, width: int = 800, height: int = 600,
                   timeout: float = 60.0, **kwargs) -> Path:
        """PNG of the current scene: static HTML rendered by headless Chromium
        (:func:`dualkin.viz.transport.png.render_png`)."""
        from ..transport.png import render_png

        with tempfile.TemporaryDirectory(prefix="dualkin-html-") as tmp:
            html = self.export_html(Path(tmp) / "scene.html")
            return render_png(html, png_path, width, height, timeout, **kwargs)

    def snapshot(self, png_path, width: int = 800, height: int = 600,
                 timeout: float = 60.0, **kwargs) -> Path:
        """PNG of the live viewer page (``url``) in headless Chromium, once it has received
        the whole scene over its WebSocket."""
        from ..transport.png import snapshot_url
        from ..transport.static_html import count_scene_commands

        if not self.url:
            raise RuntimeError("no live viewer (offline scene): use render_png")
        expected = count_scene_commands(self.static_html())
        return snapshot_url(self.url, png_path, width, height, timeout,
                            expected_commands=expected, **kwargs)
