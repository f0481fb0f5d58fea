"""Dual twists ↔ Pinocchio ``Motion`` in its three reference frames (docs/maths.md §2).

With a placement M = (Q, p) of a moving frame and its motion:

* ``pin.WORLD``: vee(Ṁ M⁻¹) = [ṗ − ω×p, ω] *is* the paper's spatial dual twist
  **ω** = vect(Ṙ**R**ᵀ) = ω + ε(ρ̇ − ω×ρ) (Eq. 69), read in the order [v, ω];
* ``pin.LOCAL``: vee(M⁻¹Ṁ) = [Qᵀṗ, Qᵀω] *is* the body dual twist **ω**_B = **R**ᵀ**ω**;
* ``pin.LOCAL_WORLD_ALIGNED``: [ṗ, ω] — the velocity of the frame's origin and the
  angular velocity, both in world axes — is **not** a dual twist: its linear part differs
  from the spatial twist's by ω×p, so converting it needs the placement's translation.

Every function takes one ``pin.Motion`` (returning a :class:`~dualkin.DualVector`, or a
``pin.Motion`` for the reverse direction) or batches: ``(*batch, 6)`` arrays in
Pinocchio's [v, ω] order (the reverse direction then returns such arrays). A placement
(needed except for WORLD↔spatial and LOCAL↔body) is a ``pin.SE3``, ``(*batch, 4, 4)``
homogeneous matrices, a unit :class:`~dualkin.DualQuaternion` or an orthogonal
:class:`~dualkin.DualTensor`; it broadcasts with the motion batch.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..algebra import DualTensor, DualVector
from ..quaternion import DualQuaternion, dual_tensor_from_dual_quaternion
from .conversions import dual_tensor_from_se3, dual_vector_from_motion, motion_from_dual_vector

__all__ = [
    "spatial_twist_from_motion",
    "body_twist_from_motion",
    "twist_from_motion",
    "motion_from_spatial_twist",
    "motion_from_body_twist",
    "motion_from_twist",
    "reference_frame",
]

_NAMES = {
    "world": pin.ReferenceFrame.WORLD,
    "local": pin.ReferenceFrame.LOCAL,
    "local_world_aligned": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
}


def reference_frame(reference) -> pin.ReferenceFrame:
    """A ``pin.ReferenceFrame`` from itself or from ``"world"``, ``"local"``,
    ``"local_world_aligned"`` (case-insensitive); ``ValueError`` otherwise."""
    if isinstance(reference, pin.ReferenceFrame):
        return reference
    if isinstance(reference, str) and reference.lower() in _NAMES:
        return _NAMES[reference.lower()]
    raise ValueError(
        "reference must be pin.WORLD, pin.LOCAL, pin.LOCAL_WORLD_ALIGNED or one of"
        f" {sorted(_NAMES)}, got {reference!r}"
    )


def _placement_tensor(placement, reference) -> DualTensor:
    if placement is None:
        raise ValueError(
            f"placement is required to convert a {reference.name} motion: pass the frame's"
            " placement (pin.SE3, (*batch, 4, 4) array, DualQuaternion or DualTensor)"
        )
    if isinstance(placement, DualTensor):
        return placement
    if isinstance(placement, DualQuaternion):
        return dual_tensor_from_dual_quaternion(placement)
    return dual_tensor_from_se3(placement)


def _rotate(R: DualTensor, x: DualVector, transpose: bool = False) -> DualVector:
    """Q x or Qᵀ x on both parts (the rotation only, no translation)."""
    Q = np.swapaxes(R.real, -1, -2) if transpose else R.real
    mv = lambda a: np.einsum("...ij,...j->...i", Q, a)  # noqa: E731
    return DualVector._new(mv(x.real), mv(x.dual))


def _translation(R: DualTensor) -> np.ndarray:
    from ..quaternion import structural_invariants

    return structural_invariants(R)[1]


def _from_world_aligned(x: DualVector, R: DualTensor) -> DualVector:
    """[ṗ, ω] (as ω + εṗ) → spatial ω + ε(ṗ − ω×p)."""
    p = _translation(R)
    real, dual = np.broadcast_arrays(x.real, x.dual - np.cross(x.real, p))
    return DualVector._new(np.array(real), np.array(dual))


def _to_world_aligned(w: DualVector, R: DualTensor) -> DualVector:
    """spatial ω + εv → [ṗ, ω] = [v + ω×p, ω] (as ω + εṗ)."""
    p = _translation(R)
    real, dual = np.broadcast_arrays(w.real, w.dual + np.cross(w.real, p))
    return DualVector._new(np.array(real), np.array(dual))


def spatial_twist_from_motion(motion, reference=pin.WORLD, placement=None) -> DualVector:
    """The spatial dual twist **ω** = ω + εv of a Pinocchio motion expressed in ``reference``.

    Args:
        motion: ``pin.Motion`` or ``(*batch, 6)`` [v, ω].
        reference: ``pin.WORLD`` (no placement needed), ``pin.LOCAL`` (**ω** = **R**·x) or
            ``pin.LOCAL_WORLD_ALIGNED`` (**ω** = ω + ε(ṗ − ω×p)), or their lower-case names.
        placement: the moving frame's placement (see module docstring).

    Returns:
        DualVector, batch shape of the motion broadcast with the placement.
    """
    ref = reference_frame(reference)
    x = dual_vector_from_motion(motion)
    if ref == pin.WORLD:
        return x
    R = _placement_tensor(placement, ref)
    if ref == pin.LOCAL:
        return R @ x
    return _from_world_aligned(x, R)


def body_twist_from_motion(motion, reference=pin.LOCAL, placement=None) -> DualVector:
    """The body dual twist **ω**_B = **R**ᵀ**ω** of a motion expressed in ``reference``.

    ``pin.LOCAL`` needs no placement; ``pin.WORLD`` gives **R**ᵀx; for
    ``pin.LOCAL_WORLD_ALIGNED`` [ṗ, ω] it is Qᵀω + εQᵀṗ.
    """
    ref = reference_frame(reference)
    x = dual_vector_from_motion(motion)
    if ref == pin.LOCAL:
        return x
    R = _placement_tensor(placement, ref)
    if ref == pin.WORLD:
        return R.T @ x
    return _rotate(R, x, transpose=True)


def twist_from_motion(motion, reference, frame: str = "spatial", placement=None) -> DualVector:
    """:func:`spatial_twist_from_motion` or :func:`body_twist_from_motion` by ``frame``."""
    from ..kinematics.frames import check_frame

    if check_frame(frame) == "spatial":
        return spatial_twist_from_motion(motion, reference, placement)
    return body_twist_from_motion(motion, reference, placement)


def _require_twist(w, name):
    if not isinstance(w, DualVector):
        raise TypeError(f"{name} must be a DualVector ω + εv, got {type(w).__name__}")
    return w


def motion_from_spatial_twist(twist: DualVector, reference=pin.WORLD, placement=None):
    """The Pinocchio motion in ``reference`` of a spatial dual twist (inverse of
    :func:`spatial_twist_from_motion`): ``pin.Motion`` when unbatched, else ``(*batch, 6)``."""
    ref = reference_frame(reference)
    w = _require_twist(twist, "twist")
    if ref != pin.WORLD:
        R = _placement_tensor(placement, ref)
        w = R.T @ w if ref == pin.LOCAL else _to_world_aligned(w, R)
    return motion_from_dual_vector(w)


def motion_from_body_twist(twist: DualVector, reference=pin.LOCAL, placement=None):
    """The Pinocchio motion in ``reference`` of a body dual twist (inverse of
    :func:`body_twist_from_motion`): ``pin.Motion`` when unbatched, else ``(*batch, 6)``."""
    ref = reference_frame(reference)
    w = _require_twist(twist, "twist")
    if ref != pin.LOCAL:
        R = _placement_tensor(placement, ref)
        w = R @ w if ref == pin.WORLD else _rotate(R, w)
    return motion_from_dual_vector(w)


def motion_from_twist(twist: DualVector, reference, frame: str = "spatial", placement=None):
    """:func:`motion_from_spatial_twist` or :func:`motion_from_body_twist` by ``frame``."""
    from ..kinematics.frames import check_frame

    if check_frame(frame) == "spatial":
        return motion_from_spatial_twist(twist, reference, placement)
    return motion_from_body_twist(twist, reference, placement)
