"""The numbers behind a dual-kinematics view: batched dual FK, screws, twists, Cayley-n.

:func:`compute_dual_geometry` turns a robot and a joint trajectory (or one configuration) into a
:class:`DualGeometry` of plain numpy arrays, everything the viewer draws:

* joint placements (K, njoints, 4, 4) and the end-effector frame's placements (K, 4, 4)
  from **batched dual FK** (:class:`dualkin.bridge.model.DualModel`, unit dual quaternions
  → matrices);
* the **joint screw axes** of the 1-DoF joints: the columns of the dual FK world Jacobian
  (unit joint twists ω + εv, v at the world origin) at the first key frame, each turned into
  a Plücker line (point, direction) and a pitch, and expressed in its own joint frame —
  a joint axis is fixed in its joint, so the drawing moves rigidly with oMᵢ;
* the **displacement screw** (Mozzi–Chasles axis) of the end-effector pose: its natural
  invariants (Theorems 3–4): dual angle α + εd and unit line u + εu⁰, so the axis passes
  through u × u⁰ along u with pitch d / α;
* the **instantaneous screw axis** of the end-effector's spatial twist (WORLD: ω and the
  velocity v of the point at the world origin) from dual FK with velocities;
* animated scenes only: the end-effector pose **integrated in Cayley-n coordinates**
  (:func:`dualkin.kinematics.integrate`, RK4, form ``cayley<n>``) from its dual-FK twist
  ω(t) — the twist at every RK4 stage time comes from one batched dual FK call on the
  trajectory's q(t), v(t) (:mod:`dualkin.bridge.trajectory`) — with the branch labels at the
  key frames and the chart switches (time, position, branch before → after);
* a **ghost**: the same joint placements from Pinocchio's ``forwardKinematics``, the
  independent cross-check (``errors["dual_fk_vs_pinocchio"]``).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ...algebra import DualVector
from ..scene.geometry import screw_from_twist

if TYPE_CHECKING:  # (the bridge imports Pinocchio: loaded when a geometry is computed)
    from ...bridge.trajectory import JointTrajectory

__all__ = ["DEFAULT_SWITCH_MARGIN", "MAX_STEP_ANGLE", "DualGeometry", "JointAxis", "SwitchMarker",
           "auto_substeps", "compute_dual_geometry", "pinocchio_placements", "resolve_robot"]

#: the integrator's chart-switch threshold (radians; :func:`dualkin.kinematics.integrate`'s
#: default): a chart switch when the Cayley-n margin falls below it
DEFAULT_SWITCH_MARGIN = 0.5 * np.pi


@dataclass(frozen=True)
class JointAxis:
    """The screw axis of a 1-DoF joint, in its own joint frame and in the world at key
    frame 0: a line through ``point`` along unit ``direction``; ``pitch`` (m/rad) is 0 for a
    revolute joint, ``inf`` for a prismatic one."""

    joint: int
    name: str
    local_point: np.ndarray
    local_direction: np.ndarray
    pitch: float
    point: np.ndarray
    direction: np.ndarray


@dataclass(frozen=True)
class SwitchMarker:
    """A change of the branch label of the integrated Cayley-n coordinates: at ``time`` the
    end effector was at ``position`` and the label went ``branch_from`` → ``branch_to``.

    ``kind``: ``"branch"`` / ``"recenter"`` when the integrator switched chart there (the
    coordinates jumped to another branch, or a chart centred on the pose), ``"crossing"``
    when the coordinates moved continuously into another branch's domain (the rotation angle
    crossed a multiple of π: ``cayley_inverse(pose, n, branch_to)`` is then the state)."""

    time: float
    position: np.ndarray
    kind: str
    branch_from: int
    branch_to: int


@dataclass(eq=False)
class DualGeometry:
    """Everything a dual-kinematics view draws (see the module docstring). Arrays are float64;
    K = number of key frames (1 for a static view). Placements are homogeneous 4x4."""

    name: str
    model: object
    visual_model: object
    ghost_model: object
    animated: bool
    fps: float
    ee_frame: int
    ee_name: str
    times: np.ndarray                 # (K,)
    q: np.ndarray                     # (K, nq)
    v: np.ndarray                     # (K, nv)
    joint_placements: np.ndarray      # (K, njoints, 4, 4) dual FK
    ee_placements: np.ndarray         # (K, 4, 4) dual FK
    ee_omega: np.ndarray              # (K, 3) spatial twist, angular
    ee_velocity: np.ndarray           # (K, 3) spatial twist, linear (point at the origin)
    ee_origin_velocity: np.ndarray    # (K, 3) velocity of the frame's origin (LOCAL_WORLD_ALIGNED)
    ee_angle: np.ndarray              # (K,) dual angle, real part α
    ee_distance: np.ndarray           # (K,) dual angle, dual part d
    ee_axis: np.ndarray               # (K, 3) Mozzi–Chasles axis direction u
    ee_moment: np.ndarray             # (K, 3) its moment u⁰
    joint_axes: list[JointAxis]
    ghost_placements: np.ndarray      # (K, njoints, 4, 4) Pinocchio
    trajectory: JointTrajectory | None = None
    cayley_n: int | None = None
    substeps: int | None = None
    integration: object = None        # dualkin.kinematics.IntegrationResult
    cayley_placements: np.ndarray | None = None   # (K, 4, 4)
    cayley_path: np.ndarray | None = None          # (S, 3) every RK4 step
    branches: np.ndarray | None = None             # (K,) branch labels at the key frames
    switches: list[SwitchMarker] = field(default_factory=list)
    errors: dict[str, float] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return len(self.times)

    def displacement_screw(self, k: int = 0):
        """``(point, direction, pitch)`` of the end effector's Mozzi–Chasles axis at key frame
        ``k``, or None for the identity pose. A pure translation has pitch ``inf`` (its axis
        is the line through the origin along the translation)."""
        alpha, d = float(self.ee_angle[k]), float(self.ee_distance[k])
        u, u0 = self.ee_axis[k], self.ee_moment[k]
        if abs(alpha) < 1e-9:
            if abs(d) < 1e-12:
                return None
            return np.zeros(3), u * np.sign(d), float("inf")
        return DualVector(u, u0).foot_point(), u, d / alpha

    def twist_screw(self, k: int = 0):
        """``(point, direction, angular, linear)`` of the end effector's instantaneous screw at
        key frame ``k`` (:func:`dualkin.viz.scene.geometry.screw_from_twist`), or None if at rest."""
        try:
            return screw_from_twist(self.ee_omega[k], self.ee_velocity[k])
        except ValueError:
            return None

    def summary(self) -> list[str]:
        """Human-readable lines (what ``dualkin view`` prints)."""
        out = [f"robot '{self.name}': nq = {self.model.nq}, nv = {self.model.nv}, "
               f"end effector frame {self.ee_frame} '{self.ee_name}'",
               f"{self.n_frames} key frame{'s' if self.n_frames != 1 else ''}"
               + (f" at {self.fps:g} fps ({self.times[-1]:.3g} s)" if self.animated else ""),
               f"dual FK vs Pinocchio (joint placements, max abs): "
               f"{self.errors['dual_fk_vs_pinocchio']:.1e}",
               f"joint screw axes: {len(self.joint_axes)}"]
        ds = self.displacement_screw(0)
        if ds is not None:
            p, u, h = ds
            out.append(f"displacement screw (frame 0): angle {self.ee_angle[0]:.4f} rad, "
                       f"pitch {h:.4g} m/rad, axis through {np.round(p, 4).tolist()} "
                       f"along {np.round(u, 4).tolist()}")
        ts = self.twist_screw(0)
        if ts is not None:
            p, u, w, lin = ts
            out.append(f"twist axis (frame 0): |ω| = {w:.4f} rad/s, v along axis = {lin:.4f} m/s, "
                       f"through {np.round(p, 4).tolist()} along {np.round(u, 4).tolist()}")
        if self.integration is not None:
            jumps = sum(m.kind != "crossing" for m in self.switches)
            out.append(f"Cayley-{self.cayley_n} integration of the end-effector twist (RK4, "
                       f"{self.integration.n_steps} steps): pose vs dual FK max abs "
                       f"{self.errors['cayley_vs_dual_fk']:.1e}; {len(self.switches)} branch "
                       f"changes ({jumps} chart switches, {len(self.switches) - jumps} "
                       f"crossings); branches visited "
                       f"{sorted(set(np.asarray(self.integration.branches).ravel().tolist()))}")
        return out


def pinocchio_placements(model) -> Callable[[np.ndarray], np.ndarray]:
    """Pinocchio's ``forwardKinematics`` as a callable q (K, nq) → oMi (K, njoints, 4, 4):
    the ghost, the one place viz calls Pinocchio's kinematics (its point is to be
    Pinocchio's own FK, the independent check drawn over the dual-FK robot)."""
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


def resolve_robot(robot, visual_model=None, collision_model=None):
    """``(name, model, visual_model, collision_model, end_effector)`` from a
    :class:`dualkin.robots.Robot`, a robot name or path (:func:`dualkin.robots.load`), or a
    ``pin.Model`` (then ``visual_model`` is required)."""
    if isinstance(robot, (str, os.PathLike)):
        from ...robots import load

        robot = load(robot)
    if hasattr(robot, "model") and hasattr(robot, "visual_model"):
        vm = robot.visual_model if visual_model is None else visual_model
        cm = robot.collision_model if collision_model is None else collision_model
        return robot.name, robot.model, vm, cm, getattr(robot, "end_effector", None)
    if hasattr(robot, "njoints") and hasattr(robot, "nq"):
        if visual_model is None:
            raise ValueError("a pin.Model needs visual_model= (a pin.GeometryModel)")
        return (getattr(robot, "name", "") or "robot"), robot, visual_model, collision_model, None
    raise TypeError(f"robot must be a dualkin.robots.Robot, a robot name or path, or a "
                    f"pin.Model, got {type(robot).__name__}")


def _frame_index(dm, model, frame, default) -> int:
    if frame is None:
        if default is not None:
            frame = default
        else:
            from ...robots import default_end_effector

            frame = default_end_effector(model)
    if isinstance(frame, str) and frame.isdigit():
        frame = int(frame)
    try:
        return dm.frame_id(frame)
    except (KeyError, IndexError) as exc:
        msg = exc.args[0] if exc.args else str(exc)
        raise ValueError(f"unknown end-effector frame: {msg}") from None


def _joint_axes(model, res, oMi0: np.ndarray) -> list[JointAxis]:
    """Screw axes of the 1-DoF joints from the dual-FK world Jacobian (first batch element)."""
    J = np.asarray(res.joint_jacobians())[0]          # (6, nv), [v, ω] columns, WORLD
    out = []
    for i in range(1, model.njoints):
        jm = model.joints[i]
        if jm.nv != 1 or jm.idx_v < 0:
            continue
        col = J[:, jm.idx_v]
        v, w = col[:3], col[3:]
        try:
            point, u, angular, linear = screw_from_twist(w, v)
        except ValueError:
            continue
        pitch = linear / angular if angular > 0 else float("inf")
        R, p = oMi0[i, :3, :3], oMi0[i, :3, 3]
        if angular == 0:
            # a translation has a direction only (a line at infinity): draw it through the
            # joint origin
            point = p
        out.append(JointAxis(i, str(model.names[i]), R.T @ (point - p), R.T @ u, float(pitch),
                             point, u))
    return out


def compute_dual_geometry(robot, q=None, *, v=None, animate: bool = False, n: int = 60,
                  fps: float = 30.0, amplitude: float = 0.6, frame=None, cayley: int = 3,
                  substeps: int | None = None,
                  switch_margin: float = DEFAULT_SWITCH_MARGIN,
                  visual_model=None, collision_model=None,
                  ghost_geometry: str = "collision") -> DualGeometry:
    """The :class:`DualGeometry` of a robot (see the module docstring).

    Args:
        robot: :class:`dualkin.robots.Robot`, a name/path for :func:`dualkin.robots.load`, or
            a ``pin.Model`` with ``visual_model=``.
        q: one configuration (nq,) — a static view, or with ``animate`` the centre of the
            default :class:`~dualkin.bridge.trajectory.SmoothSweep`; a trajectory (K, nq) of
            key frames (animated); or a :class:`~dualkin.bridge.trajectory.JointTrajectory`.
            Default: the robot's first reference configuration, else neutral.
        v: velocity (nv,) of a static view (default: the default sweep's velocity at q), for
            the twist axis. Animated views take v from the trajectory.
        n, fps, amplitude: key frames, frame rate and amplitude of the default sweep.
        frame: end-effector frame (name or index; default the robot's end effector).
        cayley: order n of the Cayley-n coordinates the end-effector twist is integrated in.
        substeps: RK4 steps per key-frame interval; default: at least 8, and enough that
            one step turns the end effector by at most :data:`MAX_STEP_ANGLE` (its twist
            at the key frames bounds the rate).
        switch_margin: the integrator's chart-switch threshold (radians, in (0, π)).
        ghost_geometry: ``"collision"`` (default, light meshes; falls back to visual when the
            robot has none) or ``"visual"``: the geometry the Pinocchio ghost is drawn with.

    Raises ``ValueError`` for an unknown frame, a wrong q/v shape or a bad option.
    """

    from ...bridge.model import DualModel
    from ...bridge.trajectory import JointTrajectory, SmoothSweep, as_trajectory
    from ...robots import named_configuration

    name, model, vmodel, cmodel, default_ee = resolve_robot(robot, visual_model,
                                                            collision_model)
    if ghost_geometry not in ("collision", "visual"):
        raise ValueError(f"ghost_geometry must be 'collision' or 'visual', got {ghost_geometry!r}")
    gmodel = cmodel if ghost_geometry == "collision" and cmodel is not None else vmodel
    if int(cayley) != cayley or cayley < 1:
        raise ValueError(f"cayley (the order n) must be an integer >= 1, got {cayley!r}")
    if substeps is not None and (int(substeps) != substeps or substeps < 1):
        raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
    dm = DualModel(model, name)
    fid = _frame_index(dm, model, frame, default_ee)

    if q is None:
        q = named_configuration(model, "reference")
    animated = bool(animate) or isinstance(q, JointTrajectory) or np.ndim(q) == 2
    if not isinstance(q, JointTrajectory):
        q = np.asarray(q, dtype=float)
        if q.ndim not in (1, 2) or q.shape[-1] != model.nq:
            raise ValueError(f"q must be (nq,) or (K, nq) with nq = {model.nq} for robot "
                             f"'{name}', got shape {q.shape}")
        if q.ndim == 1:
            q = dm.check_configuration(q)
    if animated:
        traj = as_trajectory(model, q, n=n, fps=fps, amplitude=amplitude)
        Q = traj.configurations
        V = traj.v(traj.times)
        times = traj.times
        if v is not None:
            raise ValueError("v is for a static view; an animated view takes v from q(t)")
    else:
        traj = None
        Q = q[None]
        times = np.zeros(1)
        if v is None:
            V = SmoothSweep(model, q, n=max(int(n), 2), fps=fps, amplitude=amplitude).v(0.0)[None]
        else:
            V = np.asarray(dm.check_velocity(v), dtype=float).reshape(1, model.nv)

    res = dm.forward_kinematics(Q, V)
    oMi = res.placements.matrix()                                  # (K, njoints, 4, 4)
    oMee = res.frame_placement(fid).matrix()                       # (K, 4, 4)
    tw = res.frame_twist(fid, "world")
    angle, axis = res.frame_placement(fid).natural_invariants()
    ghost = pinocchio_placements(model)(Q)
    scene = DualGeometry(
        name=name, model=model, visual_model=vmodel, ghost_model=gmodel, animated=animated,
        fps=float(fps), ee_frame=fid, ee_name=str(model.frames[fid].name), times=times,
        q=np.asarray(Q, dtype=float), v=np.asarray(V, dtype=float), joint_placements=oMi,
        ee_placements=oMee, ee_omega=np.array(tw.real), ee_velocity=np.array(tw.dual),
        ee_origin_velocity=np.array(res.frame_twist(fid, "local_world_aligned").dual),
        ee_angle=np.array(angle.real), ee_distance=np.array(angle.dual),
        ee_axis=np.array(axis.real), ee_moment=np.array(axis.dual),
        joint_axes=_joint_axes(model, res, oMi[0]), ghost_placements=ghost,
        trajectory=traj)
    scene.errors["dual_fk_vs_pinocchio"] = float(np.max(np.abs(oMi - ghost)))
    if animated:
        if substeps is None:
            substeps = auto_substeps(scene)
        _integrate_cayley(scene, dm, fid, traj, int(cayley), int(substeps), switch_margin)
    return scene


#: the automatic RK4 step turns the end effector by at most this (radians, or the equivalent
#: translation over the robot's size): RK4's error then stays ~1e-8 of the pose
MAX_STEP_ANGLE = 0.02


def auto_substeps(scene: DualGeometry, minimum: int = 8, maximum: int = 400) -> int:
    """RK4 steps per key-frame interval such that a step moves the end effector by at most
    :data:`MAX_STEP_ANGLE`: rate = max |ω| + max |ṗ| / size over the key frames (ṗ the
    velocity of the end-effector origin, size = the largest distance of a joint from the
    base, at least 0.1 m)."""
    pdot = scene.ee_origin_velocity
    base = scene.joint_placements[0, :, :3, 3]
    size = max(0.1, float(np.max(np.linalg.norm(base - base[0], axis=1))))
    rate = (float(np.max(np.linalg.norm(scene.ee_omega, axis=1)))
            + float(np.max(np.linalg.norm(pdot, axis=1))) / size)
    need = int(np.ceil(rate / (scene.fps * MAX_STEP_ANGLE)))
    return int(np.clip(need, minimum, maximum))


def _integrate_cayley(scene: DualGeometry, dm, fid: int, traj: JointTrajectory, n: int,
                      substeps: int, switch_margin: float) -> None:
    """Integrate the end-effector twist in Cayley-n coordinates over the trajectory."""
    from ...kinematics import integrate

    K = traj.n_frames
    h = 1.0 / (traj.fps * substeps)
    t0 = float(traj.times[0])
    t_end = float(traj.times[-1])
    # RK4 evaluates the twist at t0 + (j/2) h: one batched dual FK on that grid
    grid = t0 + np.arange(2 * (K - 1) * substeps + 1) * (h / 2)
    grid[-1] = t_end
    res = dm.forward_kinematics(traj.q(grid), traj.v(grid))
    tw = res.frame_twist(fid, "world")
    real, dual = np.array(tw.real), np.array(tw.dual)

    def twist(t: float):
        j = int(round((t - t0) / (h / 2)))
        if 0 <= j < len(grid) and abs(grid[j] - t) <= 1e-9 * max(1.0, abs(t)):
            return DualVector._new(real[j], dual[j])
        one = dm.forward_kinematics(traj.q(t), traj.v(t)).frame_twist(fid, "world")
        return DualVector._new(np.array(one.real), np.array(one.dual))

    pose0 = res.frame_placement(fid)[0]
    out = integrate(twist, pose0, (t0, t_end), f"cayley{n}", frame="spatial", method="rk4",
                    step=h, switch_margin=switch_margin, branch="auto")
    if len(out.times) != (K - 1) * substeps + 1:  # pragma: no cover - integrator contract
        raise RuntimeError(f"the integrator took {len(out.times) - 1} steps, expected "
                           f"{(K - 1) * substeps}")
    P = out.poses.matrix()                                        # (S, 4, 4)
    scene.cayley_n = n
    scene.substeps = substeps
    scene.integration = out
    scene.cayley_placements = P[::substeps]
    scene.cayley_path = P[:, :3, 3]
    scene.branches = np.asarray(out.branches)[::substeps].astype(int)
    labels = np.asarray(out.branches).reshape(len(out.times))
    events = {}
    for ev in out.switches:
        events[int(np.argmin(np.abs(out.times - ev.time)))] = ev
    for j in range(len(out.times)):
        ev = events.get(j)
        before = int(ev.branch_from) if ev is not None else int(labels[j - 1]) if j else None
        if ev is None and (j == 0 or labels[j] == labels[j - 1]):
            continue
        scene.switches.append(SwitchMarker(float(out.times[j]), P[j, :3, 3].copy(),
                                           ev.kind if ev is not None else "crossing",
                                           before, int(labels[j])))
    scene.errors["cayley_vs_dual_fk"] = float(np.max(np.abs(scene.cayley_placements
                                                            - scene.ee_placements)))
