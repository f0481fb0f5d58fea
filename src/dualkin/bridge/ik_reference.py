"""Pinocchio's side of inverse kinematics: the recipe a user writes from Pinocchio's
inverse-geometry example, and the judge of a solution (``dualkin ik --bench``,
``benchmarks/ik.py``, tests).

* :func:`recipe`, looped in Python over the targets: the ``log6`` error of
  target⁻¹·current, ``Jlog6`` × the LOCAL frame Jacobian, damped least squares with
  λ = max(1e-12, 1e-3·min(1, ‖err‖²)), ``pin.integrate`` with dt = 1, clamped to the
  limits, stop at ‖err‖ < tol; ``max_iterations`` per attempt and ``restarts`` new random
  seeds within the limits.
* :func:`judge`: Pinocchio's ``framesForwardKinematics`` of each q, the position error and
  the rotation angle to the target, and whether every coordinate is within
  [lowerPositionLimit, upperPositionLimit].
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = ["judge", "pose_errors", "recipe"]


def _se3(targets) -> list:
    """A list of ``pin.SE3`` from ``(N, 4, 4)`` matrices or a list of SE3."""
    if isinstance(targets, np.ndarray):
        return [pin.SE3(np.asarray(h, dtype=float)) for h in targets.reshape(-1, 4, 4)]
    return list(targets)


def recipe(model, frame_id: int, targets, q0, *, restarts: int, max_iterations: int = 100,
           tol: float = 1e-10, seed=0) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's recipe (module docstring) for N targets (``(N, 4, 4)`` or ``pin.SE3``s)
    from seeds ``q0 (N, nq)``; returns ``(q (N, nq), attempts (N,))``."""
    from ..robots import random_configurations

    targets = _se3(targets)
    data = model.createData()
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    rng = np.random.default_rng(seed)
    out = np.array(q0, dtype=np.float64).reshape(len(targets), model.nq)
    attempts = np.zeros(len(targets), dtype=np.int64)
    eye = np.eye(6)
    for i, T in enumerate(targets):
        q = out[i].copy()
        for attempt in range(restarts + 1):
            if attempt:
                q = random_configurations(model, 1, rng=rng)[0]
            attempts[i] += 1
            done = False
            for _ in range(max_iterations):
                pin.framesForwardKinematics(model, data, q)
                dM = T.actInv(data.oMf[frame_id])
                err = pin.log6(dM).vector
                e2 = float(err @ err)
                if e2 < tol * tol:
                    done = True
                    break
                J = pin.Jlog6(dM) @ pin.computeFrameJacobian(model, data, q, frame_id, pin.LOCAL)
                lam = max(1e-12, 1e-3 * min(1.0, e2))
                dq = -J.T @ np.linalg.solve(J @ J.T + lam * eye, err)
                q = np.clip(pin.integrate(model, q, dq), lo, hi)
            if done:
                break
        out[i] = q
    return out, attempts


def pose_errors(model, frame_id: int, targets, q) -> tuple[np.ndarray, np.ndarray]:
    """``(position error (N,) in m, rotation angle (N,) in rad)`` of the frame at each q by
    Pinocchio's ``framesForwardKinematics``, to the targets."""
    targets = _se3(targets)
    q = np.asarray(q, dtype=float).reshape(len(targets), model.nq)
    data = model.createData()
    pos, ang = np.empty(len(targets)), np.empty(len(targets))
    for i, T in enumerate(targets):
        pin.framesForwardKinematics(model, data, q[i])
        M = data.oMf[frame_id]
        pos[i] = np.linalg.norm(M.translation - T.translation)
        ang[i] = np.linalg.norm(pin.log3(T.rotation.T @ M.rotation))
    return pos, ang


def judge(model, frame_id: int, targets, q, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """``(success (N,), error (N,))``: error = max(position error, angle) by Pinocchio's FK
    (:func:`pose_errors`), success = error ≤ ``tol`` and q within the limits."""
    pos, ang = pose_errors(model, frame_id, targets, q)
    err = np.maximum(pos, ang)
    lo, hi = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    inside = np.all((np.asarray(q) >= lo) & (np.asarray(q) <= hi), axis=1)
    return (err <= tol) & inside, err
