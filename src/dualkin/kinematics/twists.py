"""Dual twists from a pose and its rate, and the pose rate of a twist (paper §8, Eq. 66–76).

* spatial twist **ω** = vect(Ṙ**R**ᵀ) = ω + ε(ρ̇ − ω×ρ) (Eq. 68–69) = 2 q̂̇ q̂* (Eq. 75);
* body twist **ω**_B = **R**ᵀ**ω** = vect(**R**ᵀṘ) = 2 q̂* q̂̇ (Eq. 74, 76);
* pose rates: Ṙ = ω̃**R** = **R** ω̃_B (Eq. 70, 74) and q̂̇ = ½**ω**q̂ = ½q̂**ω**_B (Eq. 75–76).

A pose is a unit :class:`~dualkin.DualQuaternion` or an orthogonal
:class:`~dualkin.DualTensor`; its rate is an object of the same type and batch shape.
Twists are :class:`~dualkin.DualVector` ω + εv (angular + ε·linear). In Pinocchio's
terms the spatial twist is the WORLD velocity and the body twist the LOCAL velocity
(docs/maths.md §2; conversions in :mod:`dualkin.bridge.twists`).
"""

from __future__ import annotations

from ..algebra import DualTensor, DualVector
from ..quaternion import DualQuaternion, dual_tensor_from_dual_quaternion
from .frames import check_frame

__all__ = [
    "spatial_twist",
    "body_twist",
    "twist",
    "spatial_from_body",
    "body_from_spatial",
    "pose_rate",
]


def _check_pair(pose, rate):
    if isinstance(pose, DualQuaternion):
        if not isinstance(rate, DualQuaternion):
            raise TypeError(
                f"rate must be a DualQuaternion like the pose, got {type(rate).__name__}"
            )
    elif isinstance(pose, DualTensor):
        if not isinstance(rate, DualTensor):
            raise TypeError(f"rate must be a DualTensor like the pose, got {type(rate).__name__}")
    else:
        raise TypeError(
            f"pose must be a DualQuaternion or a DualTensor, got {type(pose).__name__}"
        )


def spatial_twist(pose, rate) -> DualVector:
    """**ω** = vect(Ṙ**R**ᵀ) (Eq. 69) or 2 q̂̇ q̂* (Eq. 75): Pinocchio's WORLD velocity.

    Args:
        pose: unit DualQuaternion or orthogonal DualTensor, batch shape ``B``.
        rate: its time derivative, same type, batch shape broadcasting with ``B``.

    Returns:
        DualVector ω + ε(ρ̇ − ω×ρ), batch shape ``B``.
    """
    _check_pair(pose, rate)
    if isinstance(pose, DualQuaternion):
        return (rate * pose.quaternion_conjugate()).vector * 2.0
    return (rate @ pose.T).vect()


def body_twist(pose, rate) -> DualVector:
    """**ω**_B = vect(**R**ᵀṘ) = **R**ᵀ**ω** (Eq. 74) or 2 q̂* q̂̇ (Eq. 76): Pinocchio's LOCAL."""
    _check_pair(pose, rate)
    if isinstance(pose, DualQuaternion):
        return (pose.quaternion_conjugate() * rate).vector * 2.0
    return (pose.T @ rate).vect()


def twist(pose, rate, frame: str = "spatial") -> DualVector:
    """:func:`spatial_twist` or :func:`body_twist` by ``frame``."""
    if check_frame(frame) == "spatial":
        return spatial_twist(pose, rate)
    return body_twist(pose, rate)


def _tensor(pose) -> DualTensor:
    if isinstance(pose, DualQuaternion):
        return dual_tensor_from_dual_quaternion(pose)
    if isinstance(pose, DualTensor):
        return pose
    raise TypeError(f"pose must be a DualQuaternion or a DualTensor, got {type(pose).__name__}")


def _require_twist(w, name: str) -> DualVector:
    if not isinstance(w, DualVector):
        raise TypeError(f"{name} must be a DualVector ω + εv, got {type(w).__name__}")
    return w


def spatial_from_body(pose, body: DualVector) -> DualVector:
    """**ω** = **R** **ω**_B (Corollary 6): Pinocchio's ``M.act(v_local)``."""
    return _tensor(pose) @ _require_twist(body, "body")


def body_from_spatial(pose, spatial: DualVector) -> DualVector:
    """**ω**_B = **R**ᵀ **ω** (Corollary 6): Pinocchio's ``M.actInv(v_world)``."""
    return _tensor(pose).T @ _require_twist(spatial, "spatial")


def pose_rate(pose, twist: DualVector, frame: str = "spatial"):
    """The pose rate of a twist: Ṙ = ω̃**R** or **R**ω̃_B (Eq. 70, 74); q̂̇ = ½**ω**q̂ or ½q̂**ω**_B.

    Args:
        pose: unit DualQuaternion or orthogonal DualTensor, batch shape ``B``.
        twist: DualVector broadcasting with ``B``, in the frame ``frame``.
        frame: ``"spatial"`` or ``"body"``.

    Returns:
        An object of the type of ``pose`` (not unit / not orthogonal: a tangent vector).
    """
    frame = check_frame(frame)
    twist = _require_twist(twist, "twist")
    if isinstance(pose, DualQuaternion):
        w = DualQuaternion.from_vector(twist)
        out = w * pose if frame == "spatial" else pose * w
        return DualQuaternion._new(0.5 * out.real, 0.5 * out.dual)
    if isinstance(pose, DualTensor):
        W = ~twist
        return W @ pose if frame == "spatial" else pose @ W
    raise TypeError(f"pose must be a DualQuaternion or a DualTensor, got {type(pose).__name__}")
