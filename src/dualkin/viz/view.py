"""``view``: a robot with its dual geometry in meshcat — what ``dualkin view`` runs.

:func:`view` computes a :class:`~dualkin.viz.dualscene.DualScene` (batched dual FK, joint
screw axes, the Mozzi–Chasles axis of the end-effector pose, its twist axis, and for an
animation the end-effector pose integrated in Cayley-n coordinates with its chart
switches; a Pinocchio ghost) and :func:`draw_scene` puts it in a
:class:`~dualkin.viz.viewer.Viewer`. Scene nodes (``/dualkin/...``)::

    robots/robot        the robot, placed by dual FK (animated: one track per mesh)
    robots/ghost        translucent copy placed by Pinocchio (collision meshes by default)
    overlays/joint_axes/<joint>   joint screw axes (drawn in the joint frame, node = oMi)
    overlays/joint_frames/<joint> joint frames from the dual quaternions (hidden at first)
    overlays/displacement_axis    Mozzi–Chasles axis of the end-effector pose, helix = pitch
    overlays/twist                instantaneous screw axis of the end-effector spatial twist
    overlays/ee                   end-effector frame from dual FK (animated)
    overlays/ee_cayley            end-effector frame integrated in Cayley-n (animated)
    overlays/ee_path              the integrated end-effector path (every RK4 step)
    overlays/branch_switches      markers where the integrator switched chart

The displacement and twist axes are those of key frame 0. Helpers kept from the first
version: :func:`pinocchio_placements` (Pinocchio FK as a callable, the ghost's and the
tests' reference), :func:`sweep`, :func:`frame_placements`, :func:`joint_screw_axes`
(from Pinocchio's joint models: the tests' independent reference), :func:`auto_camera`.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .dualscene import DEFAULT_SWITCH_MARGIN, DualScene, compute_scene
from .geometry import unit
from .viewer import Viewer

__all__ = ["HIDDEN_OVERLAYS", "OVERLAY_COLORS", "OVERLAYS", "auto_camera", "check_output_path",
           "default_ee_frame", "draw_scene", "frame_placements", "joint_screw_axes",
           "pinocchio_placements", "sweep", "view"]


def pinocchio_placements(model) -> Callable[[np.ndarray], np.ndarray]:
    """A placements callable from Pinocchio's ``forwardKinematics`` (reference/tests)."""
    import pinocchio as pin

    data = model.createData()

    def fk(q):
        q = np.atleast_2d(np.asarray(q, dtype=float))
        out = np.empty((len(q), model.njoints, 4, 4))
        for t, qt in enumerate(q):
            pin.forwardKinematics(model, data, qt)
            for i in range(model.njoints):
                out[t, i] = data.oMi[i].homogeneous
        return out

    return fk


def sweep(model, q0=None, n: int = 60, amplitude: float = 0.6) -> np.ndarray:
    """(n, nq) key frames of the default trajectory: :class:`~dualkin.viz.trajectory.SmoothSweep`
    about ``q0`` (default neutral), one period, inside finite position limits, frame 0 = q0."""
    from .trajectory import SmoothSweep

    return SmoothSweep(model, q0, n=n, amplitude=amplitude).configurations


def frame_placements(model, joint_placements, frame) -> np.ndarray:
    """Placements (..., 4, 4) of a frame (name or index) from joint placements
    (..., njoints, 4, 4): oMf = oMi[parentJoint] · frame.placement."""
    fid = model.getFrameId(frame) if isinstance(frame, str) else int(frame)
    if not 0 <= fid < model.nframes:
        raise ValueError(f"no frame {frame!r} in the model")
    f = model.frames[fid]
    oMi = np.asarray(joint_placements, dtype=float)
    return oMi[..., int(f.parentJoint), :, :] @ np.asarray(f.placement.homogeneous)


def default_ee_frame(model) -> int:
    """The last BODY frame (panda: ``panda_hand_tcp``, ur5: ``tool0``), else the last frame."""
    import pinocchio as pin

    bodies = [i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY]
    return bodies[-1] if bodies else model.nframes - 1


def joint_screw_axes(model, joint_placements) -> list[tuple[int, np.ndarray, np.ndarray, float]]:
    """World screw axes ``(joint index, point, direction, pitch)`` of the 1-DoF joints at
    one configuration's joint placements (njoints, 4, 4): revolute pitch 0, prismatic
    pitch inf, helical its pitch. The joint's motion subspace gives the local axis."""
    oMi = np.asarray(joint_placements, dtype=float)
    out = []
    for i in range(1, model.njoints):
        jm = model.joints[i]
        if jm.nv != 1:
            continue
        jd = jm.createData()
        S = np.asarray(jd.S, dtype=float).reshape(6, -1)[:, 0]     # [v, ω] local
        if not np.any(S):
            import pinocchio as pin

            jm.calc(jd, pin.neutral(model)[jm.idx_q:jm.idx_q + jm.nq])
            S = np.asarray(jd.S, dtype=float).reshape(6, -1)[:, 0]
        R, p = oMi[i, :3, :3], oMi[i, :3, 3]
        v, w = R @ S[:3], R @ S[3:]
        nw = np.linalg.norm(w)
        if nw > 1e-12:
            pitch = float(w @ v) / nw**2
            # the local axis passes through the joint origin, offset by w × v_perp / |w|²
            point = p + np.cross(w, v - pitch * w) / nw**2
            out.append((i, point, w / nw, pitch))
        elif np.linalg.norm(v) > 1e-12:
            out.append((i, p, unit(v), float("inf")))
    return out


def auto_camera(points, direction=(1.0, 0.75, 0.6), half_angle: float = 0.45) -> np.ndarray:
    """A camera position seeing ``points`` (N, 3) from ``direction`` (front-right, above),
    looking at the world origin (meshcat 0.3.2's fixed orbit target): the nearest distance
    at which every point is within ``half_angle`` radians of the view axis (meshcat's
    vertical field of view is 75°, so 0.45 rad leaves a margin)."""
    d = unit(direction)
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(P) == 0:
        return 2.0 * d
    reach = float(np.max(np.linalg.norm(P, axis=1)))
    cos_max = np.cos(half_angle)

    def fits(L: float) -> bool:
        rel = P - L * d
        cosines = (rel @ -d) / np.maximum(np.linalg.norm(rel, axis=1), 1e-12)
        return bool(np.all(cosines >= cos_max))

    lo, hi = max(reach, 0.1), max(reach, 0.1) * 2
    while not fits(hi) and hi < 1e3:
        hi *= 2
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if fits(mid) else (mid, hi)
    return hi * d


#: overlay name → colour (distinct hues, so the browser tests can find each one)
OVERLAY_COLORS = {
    "joint_axes": 0xFFD700,          # gold, hue 51°
    "displacement_axis": 0xFF00FF,   # magenta, 300°
    "twist": 0x00E0E0,               # cyan, 180°
    "ee_path": 0xFF7000,             # orange, 26°
    "branch_switches": 0x80FF00,     # chartreuse, 90°
}
#: the ghost's colour (a translucent blue: Pinocchio placements, drawn over the dual-FK robot)
GHOST_COLOR = 0x2090FF
#: every overlay :func:`draw_scene` can draw, in drawing order
OVERLAYS = ("joint_axes", "joint_frames", "displacement_axis", "twist", "ee", "ee_cayley",
            "ee_path", "branch_switches")
#: overlays drawn hidden (toggle them in meshcat's scene tree or with set_overlay_visible)
HIDDEN_OVERLAYS = ("joint_frames",)

_UNSAFE = re.compile(r"[^A-Za-z0-9_.\-]")


def check_output_path(path, what: str = "output") -> Path:
    """``Path(path)`` if a file can be written there, else ``OSError`` naming it (checked
    before any work is done: a missing or read-only directory, or a directory as target)."""
    p = Path(path)
    parent = p.resolve().parent
    if p.is_dir():
        raise OSError(f"cannot write the {what} file {p}: it is a directory")
    if not parent.is_dir():
        raise OSError(f"cannot write the {what} file {p}: directory {parent} does not exist")
    if not os.access(parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise OSError(f"cannot write the {what} file {p}: permission denied")
    return p


def _extent(scene: DualScene) -> float:
    p = scene.joint_placements[0, :, :3, 3]
    return float(np.clip(np.max(np.linalg.norm(p - p[0], axis=1), initial=0.0), 0.25, 5.0))


def draw_scene(viewer: Viewer, scene: DualScene, *, ghost: bool = True, overlays=None,
               play: bool = True, repetitions: int = 1) -> dict[str, str]:
    """Draw a :class:`DualScene` (robot, ghost, overlays; animated when the scene is) into
    ``viewer``. ``overlays``: names from :data:`OVERLAYS` (default all that apply, those of
    :data:`HIDDEN_OVERLAYS` drawn hidden; named explicitly, they are shown).
    Returns ``{name: meshcat path}`` of the robots and overlays drawn."""
    wanted = set(OVERLAYS if overlays is None else overlays)
    unknown = wanted - set(OVERLAYS)
    if unknown:
        raise ValueError(f"unknown overlays {sorted(unknown)}; known: {list(OVERLAYS)}")
    s = _extent(scene)
    oMi = scene.joint_placements
    paths: dict[str, str] = {}
    robot = viewer.add_robot(scene.model, scene.visual_model, name="robot",
                             joint_placements=oMi[0])
    paths["robot"] = robot.path
    ghost_visual = None
    if ghost:
        ghost_visual = viewer.add_robot(scene.model, scene.ghost_model, name="ghost",
                                        color=GHOST_COLOR, opacity=0.35,
                                        joint_placements=scene.ghost_placements[0])
        paths["ghost"] = ghost_visual.path
    tracks: dict[str, np.ndarray] = {}
    if "joint_axes" in wanted:
        for ax in scene.joint_axes:
            name = f"joint_axes/{_UNSAFE.sub('_', ax.name)}"
            pitch = ax.pitch if np.isfinite(ax.pitch) else np.inf
            paths[name] = viewer.draw_screw_axis(
                name, ax.local_point, ax.local_direction, pitch, length=0.45 * s,
                radius=0.008 * s, helix_radius=0.035 * s, turns=1.0,
                color=OVERLAY_COLORS["joint_axes"])
            viewer.set_overlay_pose(name, oMi[0, ax.joint])
            if scene.animated:
                tracks[paths[name]] = oMi[:, ax.joint]
    if "joint_frames" in wanted:
        # every joint's frame, the unit dual quaternion of dual FK as a triad; by default the
        # group is hidden (one toggle shows them all)
        for j in range(1, scene.model.njoints):
            name = f"joint_frames/{_UNSAFE.sub('_', str(scene.model.names[j]))}"
            paths[name] = viewer.draw_triad(name, oMi[0, j], 0.08 * s)
            if scene.animated:
                tracks[paths[name]] = oMi[:, j]
        if "joint_frames" in HIDDEN_OVERLAYS and overlays is None and scene.model.njoints > 1:
            viewer.set_overlay_visible("joint_frames", False)
    if "displacement_axis" in wanted:
        ds = scene.displacement_screw(0)
        if ds is not None:
            point, u, pitch = ds
            paths["displacement_axis"] = viewer.draw_screw_axis(
                "displacement_axis", point, u, pitch, length=1.6 * s, radius=0.009 * s,
                helix_radius=0.06 * s, turns=1.5, color=OVERLAY_COLORS["displacement_axis"])
    if "twist" in wanted:
        ts = scene.twist_screw(0)
        if ts is not None:
            point, u, angular, linear = ts
            paths["twist"] = viewer.draw_twist(
                "twist", point, u, angular, linear, length=1.6 * s, radius=0.009 * s,
                scale_angular=1.0, scale_linear=0.3, arc_radius=0.08 * s,
                color=OVERLAY_COLORS["twist"])
    triad = 0.16 * s
    if scene.animated:
        if "ee_cayley" in wanted and scene.cayley_placements is not None:
            paths["ee_cayley"] = viewer.draw_triad("ee_cayley", scene.cayley_placements[0],
                                                   1.6 * triad, radius=0.012 * triad)
            tracks[paths["ee_cayley"]] = scene.cayley_placements
        if "ee_path" in wanted and scene.cayley_path is not None:
            paths["ee_path"] = viewer.draw_path("ee_path", scene.cayley_path,
                                                color=OVERLAY_COLORS["ee_path"],
                                                radius=0.006 * s)
        if "branch_switches" in wanted and scene.switches:
            paths["branch_switches"] = viewer.draw_markers(
                "branch_switches", np.array([m.position for m in scene.switches]),
                color=OVERLAY_COLORS["branch_switches"], radius=0.035 * s)
        viewer.animate(robot, oMi, fps=scene.fps, ghost=ghost_visual,
                       ghost_joint_placements=scene.ghost_placements if ghost else None,
                       ee_placements=scene.ee_placements if "ee" in wanted else None,
                       ee_name="ee", ee_scale=triad, extra_tracks=tracks, play=play,
                       repetitions=repetitions)
        if "ee" in wanted:
            paths["ee"] = viewer.overlay_path("ee")
    elif "ee" in wanted:
        paths["ee"] = viewer.draw_triad("ee", scene.ee_placements[0], triad)
    return paths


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
    :func:`dualkin.viz.dualscene.compute_scene`. ``ghost``/``overlays``: what to draw
    (:func:`draw_scene`). ``html``: write the self-contained page; ``png``: render it with
    headless Chromium (``chromium``: the executable, default ``/usr/bin/chromium``) at
    ``width`` × ``height``, showing key frame 0. ``live`` (or ``open``): a meshcat server
    (first HTTP port ``port``, default 7000, next free one if busy); ``open`` also opens its
    page in the web browser. Otherwise the scene is built offline (no server, no process).

    Output paths and Chromium are checked before anything is computed. Returns the
    :class:`Viewer` (its ``scene`` attribute holds the DualScene); close it (or ``with``).
    """
    if html is not None:
        html = check_output_path(html, "HTML")
    if png is not None:
        png = check_output_path(png, "PNG")
        from .render import find_chromium

        chromium = find_chromium(chromium)
    scene = compute_scene(robot, q, v=v, animate=animate, n=n, fps=fps, amplitude=amplitude,
                          frame=frame, cayley=cayley, substeps=substeps,
                          switch_margin=switch_margin, visual_model=visual_model,
                          collision_model=collision_model, ghost_geometry=ghost_geometry)
    if viewer is not None:
        vw = viewer
    elif live or open:
        vw = Viewer(http_port=port, timeout=timeout)
    else:
        vw = Viewer(offline=True)
    try:
        draw_scene(vw, scene, ghost=ghost, overlays=overlays, play=play)
        if camera is None:
            robot_visual = vw.robots["robot"]
            camera = auto_camera(robot_visual.geometry_placements(scene.joint_placements[0])
                                 [:, :3, 3])
        vw.set_camera(camera)
        vw.scene = scene
        if html is not None:
            vw.export_html(html)
        if png is not None:
            vw.render_png(png, width, height, timeout, executable=chromium,
                          animation_time=0.0 if scene.animated else None)
        if open:
            vw.open()
    except BaseException:
        if viewer is None:
            vw.close()
        raise
    return vw
