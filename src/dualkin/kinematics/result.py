"""The result of :func:`dualkin.kinematics.integrate`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..algebra import DualTensor, DualVector
from ..quaternion import DualQuaternion

__all__ = ["IntegrationResult", "SwitchEvent"]


@dataclass(frozen=True)
class SwitchEvent:
    """One chart switch of one batch element.

    Attributes:
        time: the time of the switch (end of an accepted step).
        index: the batch index of the element (``()`` when unbatched).
        kind: ``"branch"``, ``"reflect"`` or ``"recenter"``.
        branch_from, branch_to: branch labels before and after (the member's ``branch_of``).
        margin_from, margin_to: singularity margins before and after (pose-angle radians).
    """

    time: float
    index: tuple
    kind: str
    branch_from: int
    branch_to: int
    margin_from: float
    margin_to: float


@dataclass
class IntegrationResult:
    """Times, poses and states of one integration (time is the leading axis everywhere).

    Attributes:
        form: the form's name (``"dual_tensor"``, ``"dual_quaternion"``, ``"euler"``,
            ``"cayley3"``, ``"lambert"``, …).
        frame: ``"spatial"`` or ``"body"`` (the frame of the twist function).
        method: ``"rk4"`` or ``"dopri5"``.
        times: ``(T,)`` accepted step times, from t0 to t1.
        poses: DualQuaternion, batch ``(T, *B)``: the unit dual quaternions of the poses, with
            a sign continuous in time (q̂ and −q̂ are one pose).
        states: the integrated objects, batch ``(T, *B)``: DualTensor (dual tensor form),
            DualQuaternion (dual quaternion form) or DualVector (coordinates of minimal forms).
        coordinates: minimal forms: the coordinates (= ``states``), else ``None``.
        branches: minimal forms: int array ``(T, *B)`` of branch labels, else ``None``.
        references: ``"recenter"`` charts: the chart centres, DualQuaternion ``(T, *B)``, with
            pose = to_dual_quaternion(v)·ref (spatial) or ref·to_dual_quaternion(v) (body).
        switches: every chart switch, in time order.
        n_steps, n_rejected, n_evaluations: accepted steps, rejected steps, twist evaluations.
        max_drift: non-minimal forms: the largest constraint defect a step produced before its
            projection (0 if ``project=False``), else ``None``.
        constraint: non-minimal forms: the constraint defect of every stored state, ``(T, *B)``
            (|r|² − 1 and ⟨r, s⟩ for dual quaternions, **R****R**ᵀ − I and det − 1 for dual
            tensors), else ``None``; see :meth:`constraint_defect`.
    """

    form: str
    frame: str
    method: str
    times: np.ndarray
    poses: DualQuaternion
    states: DualTensor | DualQuaternion | DualVector
    coordinates: DualVector | None
    branches: np.ndarray | None
    references: DualQuaternion | None
    switches: list[SwitchEvent] = field(default_factory=list)
    n_steps: int = 0
    n_rejected: int = 0
    n_evaluations: int = 0
    max_drift: float | None = None
    constraint: np.ndarray | None = None

    @property
    def final_pose(self) -> DualQuaternion:
        """The pose at t1, batch ``B``."""
        return self.poses[-1]

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return self.poses.batch_shape[1:]

    def constraint_defect(self) -> np.ndarray:
        """Constraint defect of the stored states, ``(T, *B)`` (zeros for minimal forms)."""
        if self.constraint is None:
            return np.zeros(self.poses.batch_shape)
        return self.constraint

    def __repr__(self) -> str:
        return (
            f"IntegrationResult(form={self.form!r}, frame={self.frame!r}, method={self.method!r},"
            f" t=[{self.times[0]:g}, {self.times[-1]:g}], steps={self.n_steps},"
            f" rejected={self.n_rejected}, switches={len(self.switches)},"
            f" batch_shape={self.batch_shape})"
        )
