"""Targets of inverse kinematics as one batch of unit dual quaternions.

One job: turn what a user passes as ``targets`` into ``(real, dual)`` arrays ``(N, 4)``
(components (w, x, y, z), pose q̂ = r + ε½pr), or raise a ``ValueError`` that names
``targets``, says what was expected and what came. Accepted:

* a :class:`~dualkin.quaternion.DualQuaternion` (batch ``(N,)`` or a single pose), unit;
* an array of homogeneous matrices ``(N, 4, 4)`` or one ``(4, 4)``, rotation orthogonal;
* a list (or tuple) of objects with a ``.homogeneous`` ``(4, 4)`` attribute, such as
  ``pin.SE3`` (duck typing: this layer does not import Pinocchio), or a single such object.

For K frames at once (:func:`as_frame_targets`) the same with a frame axis: ``(N, K)``,
``(N, K, 4, 4)``, or N sequences of K objects; arrays ``(N, K, 4)``.
"""

from __future__ import annotations

import numpy as np

from .._validation import shape_text
from ..quaternion import UNIT_TOLERANCE, DualQuaternion

__all__ = ["as_targets", "as_frame_targets"]


def as_frame_targets(targets, K: int) -> tuple[np.ndarray, np.ndarray]:
    """``(real, dual)`` ``(N, K, 4)``: targets of K frames at once. Accepted: a
    ``DualQuaternion`` batch ``(N, K)`` (or ``(K,)`` for N = 1), homogeneous matrices
    ``(N, K, 4, 4)`` (or ``(K, 4, 4)``), or a list of N sequences of K ``pin.SE3``."""
    if isinstance(targets, DualQuaternion):
        real = np.asarray(targets.real, dtype=np.float64)
        if real.ndim == 2:
            real, dual = real[None], np.asarray(targets.dual, dtype=np.float64)[None]
        else:
            dual = np.asarray(targets.dual, dtype=np.float64)
        if real.ndim != 3 or real.shape[1] != K:
            raise ValueError(f"targets for {K} frames must be a DualQuaternion batch (N, {K}),"
                             f" got batch shape {shape_text(real.shape[:-1])}")
        r, d = _from_dual_quaternion(DualQuaternion._new(real.reshape(-1, 4), dual.reshape(-1, 4)))
        return r.reshape(-1, K, 4), d.reshape(-1, K, 4)
    if isinstance(targets, (list, tuple)) and targets and all(
            isinstance(t, (list, tuple)) for t in targets):
        if any(len(t) != K or not all(hasattr(x, "homogeneous") for x in t) for t in targets):
            raise ValueError(f"targets for {K} frames as a list must hold N sequences of {K} "
                             "pin.SE3 (objects with .homogeneous)")
        H = np.stack([np.stack([np.asarray(x.homogeneous, dtype=np.float64) for x in t])
                      for t in targets])
    else:
        try:
            H = np.asarray(targets, dtype=np.float64)
        except (TypeError, ValueError):
            raise TypeError(f"targets for {K} frames must be a DualQuaternion batch (N, {K}), "
                            f"an (N, {K}, 4, 4) array or a list of N sequences of {K} pin.SE3, "
                            f"got {type(targets).__name__}") from None
    if H.ndim == 3:
        H = H[None]
    if H.ndim != 4 or H.shape[1:] != (K, 4, 4):
        raise ValueError(f"targets for {K} frames must have shape (N, {K}, 4, 4), got shape "
                         f"{shape_text(H.shape)}")
    r, d = _from_matrices(H.reshape(-1, 4, 4), "targets")
    return r.reshape(-1, K, 4), d.reshape(-1, K, 4)


def as_targets(targets) -> tuple[np.ndarray, np.ndarray]:
    """``(real, dual)`` ``(N, 4)`` float64 arrays of the target poses (module docstring)."""
    if isinstance(targets, DualQuaternion):
        return _from_dual_quaternion(targets)
    if hasattr(targets, "homogeneous"):
        targets = [targets]
    if isinstance(targets, (list, tuple)) and targets and all(
            hasattr(t, "homogeneous") for t in targets):
        H = np.stack([np.asarray(t.homogeneous, dtype=np.float64) for t in targets])
        return _from_matrices(H, "targets (list of SE3 .homogeneous)")
    try:
        H = np.asarray(targets, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(
            "targets must be a DualQuaternion batch, an (N, 4, 4) array of homogeneous matrices"
            f" or a list of pin.SE3, got {type(targets).__name__}") from None
    return _from_matrices(H, "targets")


def _from_dual_quaternion(q: DualQuaternion):
    real = np.asarray(q.real, dtype=np.float64)
    dual = np.asarray(q.dual, dtype=np.float64)
    if real.ndim > 2:
        raise ValueError(f"targets: a DualQuaternion batch must be (N,) or (), got batch shape "
                         f"{shape_text(real.shape[:-1])}")
    real, dual = real.reshape(-1, 4), dual.reshape(-1, 4)
    _finite(np.concatenate([real, dual], -1), "targets (DualQuaternion)")
    defect = _unit_defect(real, dual)
    if np.any(defect > UNIT_TOLERANCE):
        k = int(np.argmax(defect))
        raise ValueError(
            f"targets must be unit dual quaternions (|r| = 1, <r, s> = 0), but target {k} has "
            f"defect {float(defect[k]):.3g} > {UNIT_TOLERANCE:g}; call .normalize() to project it")
    return np.ascontiguousarray(real), np.ascontiguousarray(dual)


def _unit_defect(real, dual):
    return np.maximum(np.abs(np.einsum("ni,ni->n", real, real) - 1.0),
                      np.abs(np.einsum("ni,ni->n", real, dual)))


def _finite(a: np.ndarray, name: str) -> None:
    ok = np.isfinite(a).all(axis=1)
    if not ok.all():
        k = int(np.argmin(ok))
        raise ValueError(f"{name} must be finite, but target {k} holds NaN or inf")


def _from_matrices(H: np.ndarray, name: str):
    if H.ndim == 2:
        H = H[None]
    if H.ndim != 3 or H.shape[1:] != (4, 4):
        raise ValueError(f"{name} must have shape (N, 4, 4) (homogeneous matrices) or be a "
                         f"DualQuaternion batch, got shape {shape_text(H.shape)}")
    if H.shape[0] == 0:
        raise ValueError(f"{name} must hold at least one target, got shape {shape_text(H.shape)}")
    _finite(H.reshape(H.shape[0], 16), name)
    bottom = np.max(np.abs(H[:, 3, :] - np.array([0.0, 0.0, 0.0, 1.0])), axis=-1)
    if np.any(bottom > 1e-12):
        k = int(np.argmax(bottom > 1e-12))
        raise ValueError(f"{name} must be homogeneous matrices: the last row of target {k} is "
                         f"{H[k, 3].tolist()}, expected [0, 0, 0, 1]")
    R = H[:, :3, :3]
    ortho = np.max(np.abs(np.einsum("nji,njk->nik", R, R) - np.eye(3)), axis=(1, 2))
    det = np.linalg.det(R)
    bad = (ortho > UNIT_TOLERANCE) | (det < 0)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise ValueError(
            f"{name} must have rotation blocks (the upper-left 3×3) that are rotations "
            f"(RᵀR = I, det R = +1): target {k} has |RᵀR − I| = {float(ortho[k]):.3g} and "
            f"det R = {float(det[k]):.6g}")
    q = DualQuaternion.from_rotation_translation(R, H[:, :3, 3])
    return np.ascontiguousarray(q.real), np.ascontiguousarray(q.dual)
