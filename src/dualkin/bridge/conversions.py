"""Pinocchio ↔ dual objects: SE3, Motion, Force, XYZQUAT and 6×6 action matrices.

The correspondence (docs/maths.md §2, checked against Pinocchio 4.1):

* ``pin.SE3(Q, p)`` ↔ unit dual quaternion q̂ = r + ε½pr (r from ``pin.Quaternion``,
  reordered from Eigen's (x, y, z, w) to (w, x, y, z)) ↔ orthogonal dual tensor
  **R** = (I + εp̃)Q, whose 6×6 block [[Q, p̃Q], [0, Q]] is ``M.action``.
* ``pin.Motion`` with vector [v, ω] ↔ dual vector ω + εv; **R**(ω + εv) is
  ``M.act(motion)`` and **R**ᵀ(ω + εv) is ``M.actInv(motion)``.
* ``pin.Force`` with vector [f, τ] ↔ dual vector f + ετ; it transforms by the same **R**
  (``M.act(force)``), whose block in Pinocchio's [f; τ] order is ``M.dualAction``.

Every function takes one Pinocchio object (and returns one) or numpy batches:
``(*batch, 4, 4)`` homogeneous matrices, ``(*batch, 7)`` XYZQUAT ``[x, y, z, qx, qy, qz, qw]``,
``(*batch, 6)`` motion/force vectors in Pinocchio's order, ``(*batch, 6, 6)`` actions.
The reverse functions return a Pinocchio object for an unbatched input and arrays for
batches.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._validation import as_float_array
from ..algebra import DualTensor, DualVector
from ..quaternion import (
    DualQuaternion,
    check_orthogonal,
    check_unit,
    dual_tensor_from_matrix,
    matrix_from_dual_tensor,
)

__all__ = [
    "dual_quaternion_from_se3",
    "se3_from_dual_quaternion",
    "dual_tensor_from_se3",
    "se3_from_dual_tensor",
    "dual_quaternion_from_xyzquat",
    "xyzquat_from_dual_quaternion",
    "dual_vector_from_motion",
    "motion_from_dual_vector",
    "dual_vector_from_force",
    "force_from_dual_vector",
    "dual_tensor_from_action",
    "action_from_dual_tensor",
    "dual_action_from_dual_tensor",
]


def _homogeneous(M, name: str) -> np.ndarray:
    if isinstance(M, pin.SE3):
        return np.asarray(M.homogeneous)
    if isinstance(M, (list, tuple)) and M and isinstance(M[0], pin.SE3):
        raise TypeError(
            f"{name}: pass a batch as a (*batch, 4, 4) array, e.g."
            " np.stack([m.homogeneous for m in placements])"
        )
    return as_float_array(M, name, (4, 4))


def dual_quaternion_from_se3(M) -> DualQuaternion:
    """q̂ = r + ε½pr from a ``pin.SE3`` or homogeneous matrices ``(*batch, 4, 4)``.

    The sign of r follows the rule of :func:`dualkin.quaternion.real.canonical_sign`
    (w > 0); ``pin.Quaternion(M.rotation)`` agrees up to that sign.
    """
    return DualQuaternion.from_matrix(_homogeneous(M, "M"), "M")


def se3_from_dual_quaternion(q: DualQuaternion):
    """``pin.SE3`` (unbatched q̂) or homogeneous matrices ``(*batch, 4, 4)``; q̂ must be unit."""
    check_unit(q, "q")
    T = q.matrix()
    return pin.SE3(T) if q.ndim == 0 else T


def dual_tensor_from_se3(M) -> DualTensor:
    """**R** = (I + εp̃)Q (Theorem 2) from a ``pin.SE3`` or ``(*batch, 4, 4)`` matrices."""
    return dual_tensor_from_matrix(_homogeneous(M, "M"), "M")


def se3_from_dual_tensor(R: DualTensor):
    """φ⁻¹(**R**) (Eq. 16): ``pin.SE3`` (unbatched) or ``(*batch, 4, 4)``; **R** must be orthogonal."""
    check_orthogonal(R, "R")
    T = matrix_from_dual_tensor(R)
    return pin.SE3(T) if R.ndim == 0 else T


def dual_quaternion_from_xyzquat(x) -> DualQuaternion:
    """From Pinocchio's XYZQUAT ``(*batch, 7)`` = [x, y, z, qx, qy, qz, qw] (unit quaternion)."""
    x = as_float_array(x, "xyzquat", (7,))
    r = np.concatenate([x[..., 6:7], x[..., 3:6]], -1)
    return DualQuaternion.from_rotation_translation(r, x[..., :3])


def xyzquat_from_dual_quaternion(q: DualQuaternion) -> np.ndarray:
    """Pinocchio's XYZQUAT ``(*batch, 7)`` of unit dual quaternions (qw ≥ 0)."""
    check_unit(q, "q")
    q = q.canonical()
    r = q.real
    return np.concatenate([q.translation(), r[..., 1:4], r[..., 0:1]], -1)


def _six(m, name: str, cls) -> np.ndarray:
    if isinstance(m, cls):
        return np.asarray(m.vector)
    return as_float_array(m, name, (6,))


def dual_vector_from_motion(m) -> DualVector:
    """ω + εv from a ``pin.Motion`` or ``(*batch, 6)`` vectors [v, ω] (Pinocchio order)."""
    x = _six(m, "motion", pin.Motion)
    return DualVector._new(np.array(x[..., 3:]), np.array(x[..., :3]))


def motion_from_dual_vector(x: DualVector):
    """``pin.Motion(v, ω)`` (unbatched) or ``(*batch, 6)`` arrays [v, ω] from ω + εv."""
    _require_dual_vector(x, "x")
    out = np.concatenate([x.dual, x.real], -1)
    return pin.Motion(out) if x.ndim == 0 else out


def dual_vector_from_force(f) -> DualVector:
    """f + ετ from a ``pin.Force`` or ``(*batch, 6)`` vectors [f, τ] (Pinocchio order)."""
    x = _six(f, "force", pin.Force)
    return DualVector._new(np.array(x[..., :3]), np.array(x[..., 3:]))


def force_from_dual_vector(x: DualVector):
    """``pin.Force(f, τ)`` (unbatched) or ``(*batch, 6)`` arrays [f, τ] from f + ετ."""
    _require_dual_vector(x, "x")
    out = np.concatenate([x.real, x.dual], -1)
    return pin.Force(out) if x.ndim == 0 else out


def dual_tensor_from_action(A) -> DualTensor:
    """The dual tensor whose block [[A, A⁰], [0, A]] is the 6×6 ``A`` (e.g. ``M.action``)."""
    return DualTensor.from_block_matrix(A, "A")


def action_from_dual_tensor(R: DualTensor) -> np.ndarray:
    """6×6 block [[R, R⁰], [0, R]] ``(*batch, 6, 6)``: ``M.action`` for the tensor of M."""
    return R.block_matrix()


def dual_action_from_dual_tensor(R: DualTensor) -> np.ndarray:
    """6×6 [[R, 0], [R⁰, R]] ``(*batch, 6, 6)``: ``M.dualAction`` (forces in [f; τ] order)."""
    out = np.zeros(R.batch_shape + (6, 6))
    out[..., :3, :3] = R.real
    out[..., 3:, :3] = R.dual
    out[..., 3:, 3:] = R.real
    return out


def _require_dual_vector(x, name):
    if not isinstance(x, DualVector):
        raise TypeError(f"{name} must be a DualVector, got {type(x).__name__}")
