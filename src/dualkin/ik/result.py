"""What :func:`dualkin.ik.solve` returns."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["IKResult"]


@dataclass(frozen=True, eq=False)
class IKResult:
    """Solutions of a batch of N inverse-kinematics targets.

    For K frames solved together, ``error`` is the largest over the frames, and
    ``position_error``, ``rotation_error`` are ``(N, K)``, ``residual`` ``(N, K, 6)``.

    Attributes:
        q: ``(N, nq)`` the configurations (Pinocchio's layout), each the best one found for
            its target (the lowest error over all attempts), within the joint limits.
        success: ``(N,)`` bool, ``error ≤ tol`` and q within the limits.
        iterations: ``(N,)`` int, steps taken (one forward kinematics each), summed over
            the attempts.
        attempts: ``(N,)`` int, 1 + the restarts (new random seeds) this target used.
        bounces: ``(N,)`` int, how often an attempt of this target stalled with coordinates
            at their limits and moved them off (deterministic, inside the attempt's
            iterations; docs/ik.md §4).
        flips: ``(N,)`` int, how often a stalled attempt of this target moved on by a flip
            (wrist, elbow or shoulder; :mod:`dualkin.ik.flips`), also inside the attempt's
            iterations.
        error: ``(N,)`` the error of q by the dual forward kinematics: for ``mode="pose"``
            max(position error in m, rotation angle in rad), for ``"position"`` the
            position error, for ``"orientation"`` the angle.
        position_error, rotation_error: ``(N,)`` ‖p − p_target‖ (m) and the angle of
            target⁻¹·current (rad, in [0, π]).
        residual: ``(N, 6)`` the Cayley-n coordinates of target⁻¹·current on the automatic
            branch, rows [e⁰; e] (dual part x, y, z, then real part x, y, z: the
            [linear; angular] order of Pinocchio's Jacobians).
        frame, n, mode, tol: the frame index (a tuple of K for several frames) and the
            options of the solve.
        trace: ``(T + 1, N, nq)`` the iterates (``solve(..., trace=True)``), else None.
    """

    q: np.ndarray
    success: np.ndarray
    iterations: np.ndarray
    attempts: np.ndarray
    bounces: np.ndarray
    flips: np.ndarray
    error: np.ndarray
    position_error: np.ndarray
    rotation_error: np.ndarray
    residual: np.ndarray
    frame: int | tuple
    n: int
    mode: str
    tol: float
    trace: np.ndarray | None = None

    @property
    def success_rate(self) -> float:
        """Fraction of the targets solved."""
        return float(np.mean(self.success)) if self.success.size else 1.0

    def __repr__(self) -> str:
        N = self.success.size
        return (f"IKResult(N={N}, solved={int(self.success.sum())}, mode='{self.mode}', n={self.n},"
                f" tol={self.tol:g}, mean iterations={float(np.mean(self.iterations)):.1f})")
