"""``view``: everything ``dualkin view`` needs, given a model and a forward-kinematics callable.

The callable maps configurations (T, nq) to joint placements (T, njoints, 4, 4) in
Pinocchio's joint indexing (0 = universe): dualkin's dual FK (converted to matrices) or
Pinocchio's own (:func:`pinocchio_placements`, used by the tests) plug in alike.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .geometry import unit
from .viewer import Viewer

__all__ = ["auto_camera", "default_ee_frame", "frame_placements", "joint_screw_axes",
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
    """(n, nq) configurations over one period: every velocity direction oscillates around
    ``q0`` (default neutral) with its own phase, integrated on the configuration manifold
    (``pin.integrate``, so free-flyer and spherical joints stay valid). Joints whose
    coordinates are their velocities (revolute, prismatic) keep within finite position
    limits: ``q0`` is clipped into them, the amplitude is at most half the range, and the
    result is clipped."""
    import pinocchio as pin

    q0 = pin.neutral(model) if q0 is None else np.array(q0, dtype=float)
    lo = np.asarray(model.lowerPositionLimit, dtype=float)
    hi = np.asarray(model.upperPositionLimit, dtype=float)
    amp = np.full(model.nv, float(amplitude))
    limited = np.zeros(model.nq, dtype=bool)
    for j in list(model.joints)[1:]:
        if j.nq != j.nv or j.nq == 0:
            continue
        sq, sv = slice(j.idx_q, j.idx_q + j.nq), slice(j.idx_v, j.idx_v + j.nv)
        ok = np.isfinite(lo[sq]) & np.isfinite(hi[sq]) & (hi[sq] > lo[sq])
        q0[sq] = np.where(ok, np.clip(q0[sq], lo[sq], hi[sq]), q0[sq])
        amp[sv] = np.where(ok, np.minimum(amplitude, 0.5 * (hi[sq] - lo[sq])), amplitude)
        limited[sq] = ok
    t = np.arange(n) / n
    phase = np.arange(model.nv) * 2 * np.pi * 0.618 / max(model.nv, 1)
    v = amp * np.sin(2 * np.pi * t[:, None] + phase[None, :])
    Q = np.array([pin.integrate(model, q0, vt) for vt in v]).reshape(n, model.nq)
    Q[:, limited] = np.clip(Q[:, limited], lo[limited], hi[limited])
    return Q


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


def auto_camera(points) -> np.ndarray:
    """A camera position seeing ``points`` (N, 3) from the front-right, above, looking at
    the world origin (meshcat 0.3.2's fixed orbit target)."""
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    reach = float(np.max(np.linalg.norm(P, axis=1))) if len(P) else 1.0
    return unit([1.0, 0.85, 0.55]) * max(1.0, 2.2 * reach)


def view(model, visual_model, placements: Callable[[np.ndarray], np.ndarray], q=None, *,
         animate: bool = False, n: int = 60, fps: float = 30.0, amplitude: float = 0.6,
         html=None, png=None, open: bool = False, width: int = 800, height: int = 600,
         camera=None, ee_frame=None, ghost_q=None, screw_axes: bool = True,
         ee_path: bool = True, viewer: Viewer | None = None, timeout: float = 60.0) -> Viewer:
    """Show a robot, optionally animated, with dual-kinematics overlays; export / render.

    ``q``: (nq,) configuration, or (T, nq) trajectory (animated), default neutral;
    ``animate``: sweep ``n`` frames around ``q`` (:func:`sweep`) when ``q`` is not already a
    trajectory. Overlays: the end-effector triad (joint ``ee_joint``, default the last
    joint; animated), its path (when animated), the 1-DoF joints' screw axes at the first
    frame. ``ghost_q``: a translucent second copy at that configuration.
    ``html`` / ``png``: write the static page / its Chromium rendering. ``open``: a live
    viewer (server) opened in the web browser; otherwise the scene is built offline (no
    server). Returns the Viewer: close it (or use ``with``).
    """
    import pinocchio as pin

    q = pin.neutral(model) if q is None else np.asarray(q, dtype=float)
    if q.ndim == 1 and animate:
        q = sweep(model, q, n, amplitude)
    traj = q.ndim == 2
    Q = np.atleast_2d(q)
    if Q.shape[1] != model.nq:
        raise ValueError(f"q must have nq = {model.nq} columns, got {Q.shape}")
    oMi = np.asarray(placements(Q), dtype=float)
    if oMi.shape != (len(Q), model.njoints, 4, 4):
        raise ValueError(f"placements(q) must return ({len(Q)}, {model.njoints}, 4, 4), "
                         f"got {oMi.shape}")
    oMee = frame_placements(model, oMi, default_ee_frame(model) if ee_frame is None
                            else ee_frame)                              # (T, 4, 4)

    vw = viewer if viewer is not None else Viewer(offline=not open, timeout=timeout)
    try:
        robot = vw.add_robot(model, visual_model, name="robot", joint_placements=oMi[0])
        if ghost_q is not None:
            g = np.asarray(placements(np.atleast_2d(ghost_q)), dtype=float)[0]
            vw.add_robot(model, visual_model, name="ghost", color=0x80C0FF,
                                 opacity=0.3, joint_placements=g)
        if screw_axes:
            for i, point, u, pitch in joint_screw_axes(model, oMi[0]):
                vw.draw_screw_axis(f"screw_axes/{model.names[i]}", point, u, pitch,
                                   length=0.4, helix_radius=0.03, turns=1.0)
        if traj:
            if ee_path:
                vw.draw_path("ee_path", oMee[:, :3, 3], markers=False)
            vw.animate(robot, oMi, fps=fps, ee_placements=oMee, ee_scale=0.12)
        else:
            vw.draw_triad("ee", oMee[0], 0.12)
        geo = robot.geometry_placements(oMi[0])[:, :3, 3]
        vw.set_camera(auto_camera(geo) if camera is None else camera)
        if html is not None:
            vw.export_html(html)
        if png is not None:
            vw.render_png(png, width, height, timeout)
        if open:
            vw.open()
    except BaseException:
        if viewer is None:
            vw.close()
        raise
    return vw
