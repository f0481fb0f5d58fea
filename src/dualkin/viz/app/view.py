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


#: the colour of the end-effector iterates of an IK view (white: no overlay hue is near)
IK_ITERATES_COLOR = 0xF0F0F0


def _ik_iterates(robot, q, target, frame, visual_model):
    """``(key frames (K, nq), IKResult, target (4, 4))`` of a solve for ``target``: the
    distinct iterates of one target from the seed q (None: random), at least two."""
    from ...bridge import DualModel
    from ...ik import solve
    from .dual_geometry import resolve_robot

    T = np.asarray(target, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"ik_target must be a finite (4, 4) placement, got shape {T.shape}")
    name, model, _, _, default_ee = resolve_robot(robot, visual_model)
    dm = DualModel(model, name)
    frame = default_ee if frame is None else frame
    if frame is None:
        raise ValueError("ik_target needs frame= for a pin.Model (no default end effector)")
    q0 = None if q is None else np.asarray(q, dtype=float)
    if q0 is not None and q0.shape != (model.nq,):
        raise ValueError(f"q is the seed of the solve: (nq,) = ({model.nq},), got {q0.shape}")
    ik = solve(dm, frame, T[None], q0, trace=True)
    path = ik.trace[:, 0]
    keep = np.concatenate([[True], np.any(path[1:] != path[:-1], axis=1)])
    path = path[keep]
    if len(path) < 2:
        path = np.stack([path[0], path[0]])
    return path, ik, T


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
         port: int | None = None, timeout: float = 60.0, chromium=None,
         ik_target=None) -> Viewer:
    """Show a robot and its dual geometry; optionally animate, export HTML, render a PNG.

    ``robot``: a :class:`dualkin.robots.Robot`, a robot name or path, or a ``pin.Model``
    (with ``visual_model=``). ``q``, ``v``, ``animate``, ``n``, ``fps``, ``amplitude``,
    ``frame``, ``cayley``, ``substeps``, ``switch_margin``, ``ghost_geometry``: see
    :func:`~dualkin.viz.app.dual_geometry.compute_dual_geometry`. ``ghost``/``overlays``: what to draw
    (:func:`~dualkin.viz.app.draw.draw_dual_geometry`). ``html``: write the self-contained
    page; ``png``: render it with headless Chromium (``chromium``: the executable, default
    ``/usr/bin/chromium``) at ``width`` × ``height``, showing key frame 0 (an IK view: the
    solved robot). ``live`` (or ``open``): a meshcat server (first HTTP port ``port``,
    default 7000, next free one if busy); ``open`` also opens its page in the web browser. Otherwise the scene is built offline (no server, no process).

    ``ik_target``: a target placement (4, 4) of ``frame`` (default the end effector): the
    view is then a solve (:func:`dualkin.ik.solve` from ``q``, default a random seed,
    ``trace=True``): the robot animated through the iterates, the target frame
    (``overlays/ik_target``), the end-effector iterates (``overlays/ik_iterates``) and the
    solved robot at the end; the :class:`~dualkin.ik.IKResult` is ``Viewer.ik``.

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
    ik = None
    if ik_target is not None:
        q, ik, ik_target = _ik_iterates(robot, q, ik_target, frame, visual_model)
        animate = True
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
        if ik is not None:
            size = float(np.ptp(geo.joint_placements[..., :3, 3], axis=(0, 1)).max())
            vw.draw_triad("ik_target", ik_target, 0.15 * max(size, 0.2), radius=0.01)
            vw.draw_path("ik_iterates", geo.ee_placements[:, :3, 3], color=IK_ITERATES_COLOR,
                         radius=0.003, markers=True, marker_radius=0.008)
        # the robot and its ghost (collision meshes: they may reach further), every key frame
        outline = [vw.robots["robot"].bounding_points(geo.joint_placements)]
        if "ghost" in vw.robots:
            outline.append(vw.robots["ghost"].bounding_points(geo.ghost_placements))
        if ik is not None:  # the target in every frame of the picture too
            outline.append(np.broadcast_to(ik_target[:3, 3], outline[0].shape[:-2] + (1, 3)))
        framed = vw.frame(np.concatenate(outline, axis=-2), aspect=width / height)
        if isinstance(camera, Camera):
            vw.set_camera(camera.position, target=camera.target)
        elif camera is not None:
            vw.set_camera(camera, target=framed.target)
        vw.dual_geometry = geo
        vw.ik = ik
        if html is not None:
            vw.export_html(html)
        if png is not None:
            # an IK view shows the solved robot (its last key frame), others key frame 0
            shown = float(geo.times[-1]) if ik is not None else 0.0
            vw.render_png(png, width, height, timeout, executable=chromium,
                          animation_time=shown if geo.animated else None)
        if open:
            vw.open()
    except BaseException:
        if viewer is None:
            vw.close()
        raise
    return vw
