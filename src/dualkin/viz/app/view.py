"""``view``: a robot with its dual geometry in meshcat — what ``dualkin view`` runs.

:func:`view` computes a :class:`~dualkin.viz.app.dual_geometry.DualGeometry` (batched dual
FK, joint screw axes, the Mozzi–Chasles axis of the end-effector pose, its twist axis, and
for an animation the end-effector pose integrated in Cayley-n coordinates with its chart
switches; a Pinocchio ghost), draws it (:func:`~dualkin.viz.app.draw.draw_dual_geometry`)
into a :class:`~dualkin.viz.scene.viewer.Viewer`, and frames it: the camera looks at the
centre of the robot's bounding box over every key frame, from above the ground, at the
distance where the robot fills the picture, over a ground grid sized to end inside it
(:meth:`Viewer.frame <dualkin.viz.scene.viewer.Viewer.frame>`).
"""

from __future__ import annotations

import numpy as np

from ..._validation import check_output_path
from ..scene.camera import Camera
from ..scene.viewer import Viewer
from .draw import draw_dual_geometry
from .dual_geometry import DEFAULT_SWITCH_MARGIN, compute_dual_geometry

__all__ = ["view"]


def _camera(camera) -> Camera | None:
    """``camera=``: None (framed automatically), a :class:`Camera`, a position (3,) looking
    at the framed target, or (position, target) / 6 numbers."""
    if camera is None or isinstance(camera, Camera):
        return camera
    c = np.asarray(camera, dtype=float)
    if c.shape == (3,):
        return c
    if c.size == 6:
        c = c.reshape(2, 3)
        return Camera(c[0], c[1])
    raise ValueError(f"camera must be a position (x, y, z) or a position and a target "
                     f"(6 numbers), got an array of shape {c.shape}")


def view(robot, q=None, *, v=None, animate: bool = False, n: int = 60, fps: float = 20.0,
         amplitude: float = 0.6, frame=None, cayley: int = 3, substeps: int | None = None,
         switch_margin: float = DEFAULT_SWITCH_MARGIN, ghost: bool = True, overlays=None,
         html=None, png=None, live: bool = False, open: bool = False, width: int = 800,
         height: int = 600, camera=None, viewer: Viewer | None = None, visual_model=None,
         collision_model=None, ghost_geometry: str = "collision", play: bool = True,
         port: int | None = None, timeout: float = 60.0, chromium=None) -> Viewer:
    """Show a robot and its dual geometry; optionally animate, export HTML, render a PNG.

    ``robot``: a :class:`dualkin.robots.Robot`, a robot name or path, or a ``pin.Model``
    (with ``visual_model=``). ``q``, ``v``, ``animate``, ``n``, ``fps``, ``amplitude``,
    ``frame``, ``cayley``, ``substeps``, ``switch_margin``, ``ghost_geometry``: see
    :func:`~dualkin.viz.app.dual_geometry.compute_dual_geometry`. ``ghost``/``overlays``: what to draw
    (:func:`~dualkin.viz.app.draw.draw_dual_geometry`). ``html``: write the self-contained page; ``png``: render it with
    headless Chromium (``chromium``: the executable, default ``/usr/bin/chromium``) at
    ``width`` × ``height``, showing key frame 0. ``live`` (or ``open``): a meshcat server
    (first HTTP port ``port``, default 7000, next free one if busy); ``open`` also opens its
    page in the web browser. Otherwise the scene is built offline (no server, no process).

    ``camera``: None frames the robot (:meth:`Viewer.frame`, for a picture of aspect
    ``width`` / ``height``, with a ground grid); a position (3,) keeps the framed target;
    a :class:`~dualkin.viz.scene.camera.Camera` or (position, target) sets both.

    Output paths, ``camera`` and Chromium are checked before anything is computed. Returns
    the :class:`Viewer` (its ``dual_geometry`` attribute holds the DualGeometry); close it
    (or ``with``).
    """
    if html is not None:
        html = check_output_path(html, "HTML")
    if png is not None:
        png = check_output_path(png, "PNG")
        from ..transport.png import find_chromium

        chromium = find_chromium(chromium)
    camera = _camera(camera)
    geo = compute_dual_geometry(robot, q, v=v, animate=animate, n=n, fps=fps,
                                amplitude=amplitude, frame=frame, cayley=cayley,
                                substeps=substeps, switch_margin=switch_margin,
                                visual_model=visual_model, collision_model=collision_model,
                                ghost_geometry=ghost_geometry)
    if viewer is not None:
        vw = viewer
    elif live or open:
        vw = Viewer(http_port=port, timeout=timeout)
    else:
        vw = Viewer(offline=True)
    try:
        draw_dual_geometry(vw, geo, ghost=ghost, overlays=overlays, play=play)
        # the robot and its ghost (collision meshes: they may reach further), every key frame
        outline = [vw.robots["robot"].bounding_points(geo.joint_placements)]
        if "ghost" in vw.robots:
            outline.append(vw.robots["ghost"].bounding_points(geo.ghost_placements))
        framed = vw.frame(np.concatenate(outline, axis=-2), aspect=width / height)
        if isinstance(camera, Camera):
            vw.set_camera(camera.position, target=camera.target)
        elif camera is not None:
            vw.set_camera(camera, target=framed.target)
        vw.dual_geometry = geo
        if html is not None:
            vw.export_html(html)
        if png is not None:
            vw.render_png(png, width, height, timeout, executable=chromium,
                          animation_time=0.0 if geo.animated else None)
        if open:
            vw.open()
    except BaseException:
        if viewer is None:
            vw.close()
        raise
    return vw
