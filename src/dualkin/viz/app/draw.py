"""Draw a :class:`~dualkin.viz.app.dual_geometry.DualGeometry` into a Viewer.

Scene nodes (``/dualkin/...``)::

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

The displacement and twist axes are those of key frame 0.
"""

from __future__ import annotations

import re

import numpy as np

from ..scene.viewer import Viewer
from .dual_geometry import DualGeometry

__all__ = ["GHOST_COLOR", "HIDDEN_OVERLAYS", "OVERLAYS", "OVERLAY_COLORS", "draw_dual_geometry"]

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
#: every overlay :func:`draw_dual_geometry` can draw, in drawing order
OVERLAYS = ("joint_axes", "joint_frames", "displacement_axis", "twist", "ee", "ee_cayley",
            "ee_path", "branch_switches")
#: overlays drawn hidden (toggle them in meshcat's scene tree or with set_overlay_visible)
HIDDEN_OVERLAYS = ("joint_frames",)

_UNSAFE = re.compile(r"[^A-Za-z0-9_.\-]")



def _extent(geo: DualGeometry) -> float:
    p = geo.joint_placements[0, :, :3, 3]
    return float(np.clip(np.max(np.linalg.norm(p - p[0], axis=1), initial=0.0), 0.25, 5.0))


def draw_dual_geometry(viewer: Viewer, geo: DualGeometry, *, ghost: bool = True,
                       overlays=None, play: bool = True,
                       repetitions: int = 1) -> dict[str, str]:
    """Draw a :class:`DualGeometry` (robot, ghost, overlays; animated when it is) into
    ``viewer``. ``overlays``: names from :data:`OVERLAYS` (default all that apply, those of
    :data:`HIDDEN_OVERLAYS` drawn hidden; named explicitly, they are shown).
    Returns ``{name: meshcat path}`` of the robots and overlays drawn."""
    wanted = set(OVERLAYS if overlays is None else overlays)
    unknown = wanted - set(OVERLAYS)
    if unknown:
        raise ValueError(f"unknown overlays {sorted(unknown)}; known: {list(OVERLAYS)}")
    s = _extent(geo)
    oMi = geo.joint_placements
    paths: dict[str, str] = {}
    robot = viewer.add_robot(geo.model, geo.visual_model, name="robot",
                             joint_placements=oMi[0])
    paths["robot"] = robot.path
    ghost_visual = None
    if ghost:
        ghost_visual = viewer.add_robot(geo.model, geo.ghost_model, name="ghost",
                                        color=GHOST_COLOR, opacity=0.35,
                                        joint_placements=geo.ghost_placements[0])
        paths["ghost"] = ghost_visual.path
    tracks: dict[str, np.ndarray] = {}
    if "joint_axes" in wanted:
        for ax in geo.joint_axes:
            name = f"joint_axes/{_UNSAFE.sub('_', ax.name)}"
            pitch = ax.pitch if np.isfinite(ax.pitch) else np.inf
            paths[name] = viewer.draw_screw_axis(
                name, ax.local_point, ax.local_direction, pitch, length=0.45 * s,
                radius=0.008 * s, helix_radius=0.035 * s, turns=1.0,
                color=OVERLAY_COLORS["joint_axes"])
            viewer.set_overlay_pose(name, oMi[0, ax.joint])
            if geo.animated:
                tracks[paths[name]] = oMi[:, ax.joint]
    if "joint_frames" in wanted:
        # every joint's frame, the unit dual quaternion of dual FK as a triad; by default the
        # group is hidden (one toggle shows them all)
        for j in range(1, geo.model.njoints):
            name = f"joint_frames/{_UNSAFE.sub('_', str(geo.model.names[j]))}"
            paths[name] = viewer.draw_triad(name, oMi[0, j], 0.08 * s)
            if geo.animated:
                tracks[paths[name]] = oMi[:, j]
        if "joint_frames" in HIDDEN_OVERLAYS and overlays is None and geo.model.njoints > 1:
            viewer.set_overlay_visible("joint_frames", False)
    if "displacement_axis" in wanted:
        ds = geo.displacement_screw(0)
        if ds is not None:
            point, u, pitch = ds
            paths["displacement_axis"] = viewer.draw_screw_axis(
                "displacement_axis", point, u, pitch, length=1.6 * s, radius=0.009 * s,
                helix_radius=0.06 * s, turns=1.5, color=OVERLAY_COLORS["displacement_axis"])
    if "twist" in wanted:
        ts = geo.twist_screw(0)
        if ts is not None:
            point, u, angular, linear = ts
            paths["twist"] = viewer.draw_twist(
                "twist", point, u, angular, linear, length=1.6 * s, radius=0.009 * s,
                scale_angular=1.0, scale_linear=0.3, arc_radius=0.08 * s,
                color=OVERLAY_COLORS["twist"])
    triad = 0.16 * s
    if geo.animated:
        if "ee_cayley" in wanted and geo.cayley_placements is not None:
            paths["ee_cayley"] = viewer.draw_triad("ee_cayley", geo.cayley_placements[0],
                                                   1.6 * triad, radius=0.012 * triad)
            tracks[paths["ee_cayley"]] = geo.cayley_placements
        if "ee_path" in wanted and geo.cayley_path is not None:
            paths["ee_path"] = viewer.draw_path("ee_path", geo.cayley_path,
                                                color=OVERLAY_COLORS["ee_path"],
                                                radius=0.006 * s)
        if "branch_switches" in wanted and geo.switches:
            paths["branch_switches"] = viewer.draw_markers(
                "branch_switches", np.array([m.position for m in geo.switches]),
                color=OVERLAY_COLORS["branch_switches"], radius=0.035 * s)
        viewer.animate(robot, oMi, fps=geo.fps, ghost=ghost_visual,
                       ghost_joint_placements=geo.ghost_placements if ghost else None,
                       ee_placements=geo.ee_placements if "ee" in wanted else None,
                       ee_name="ee", ee_scale=triad, extra_tracks=tracks, play=play,
                       repetitions=repetitions)
        if "ee" in wanted:
            paths["ee"] = viewer.overlay_path("ee")
    elif "ee" in wanted:
        paths["ee"] = viewer.draw_triad("ee", geo.ee_placements[0], triad)
    return paths



