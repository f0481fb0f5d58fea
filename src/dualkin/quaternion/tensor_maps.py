"""Δ (Eq. 24) between unit dual quaternions and orthogonal dual tensors, and back
(Theorem 5); the natural invariants of a pose (Theorems 3–4); exp/log of orthogonal
dual tensors (Eq. 17, 25, 26); conversions to and from homogeneous matrices.

Orthogonal dual tensor of a pose (R, p): **R** = (I + εp̃)Q (Theorem 2), real part Q
and dual part p̃Q; ρ = vect(Du(**R**) Qᵀ) = p.
"""

from __future__ import annotations

import numpy as np

from .._validation import as_float_array
from ..algebra import DualNumber, DualTensor, DualVector
from . import real as rq
from .dual_quaternion import UNIT_TOLERANCE, DualQuaternion, _require_homogeneous, check_unit

__all__ = [
    "dual_tensor_from_dual_quaternion",
    "dual_quaternion_from_dual_tensor",
    "dual_tensor_from_matrix",
    "matrix_from_dual_tensor",
    "dual_quaternion_from_matrix",
    "matrix_from_dual_quaternion",
    "dual_tensor_from_rotation_translation",
    "structural_invariants",
    "natural_invariants",
    "natural_invariants_from_euler_vector",
    "euler_vector_from_dual_tensor",
    "dual_tensor_from_euler_vector",
    "dual_tensor_from_natural_invariants",
    "check_orthogonal",
]


def dual_tensor_from_dual_quaternion(q: DualQuaternion) -> DualTensor:
    """Δ(q + **q**) = I + 2q **q̃** + 2**q̃**² (Eq. 24), in dual arithmetic.

    Δ(q̂₂q̂₁) = Δ(q̂₂)Δ(q̂₁) and Δ(−q̂) = Δ(q̂); for a unit q̂ the result is orthogonal.
    """
    if not isinstance(q, DualQuaternion):
        raise TypeError(f"q must be a DualQuaternion, got {type(q).__name__}")
    Qv = ~q.vector
    I = DualTensor.identity(q.batch_shape)
    return I + Qv * (q.scalar * 2.0) + (Qv @ Qv) * 2.0


def check_orthogonal(R: DualTensor, name: str = "R", tol: float = UNIT_TOLERANCE) -> None:
    """``ValueError`` naming ``name`` unless R Rᵀ = I and det R = 1 within ``tol``."""
    if not isinstance(R, DualTensor):
        raise TypeError(f"{name} must be a DualTensor, got {type(R).__name__}")
    scale = np.maximum(1.0, np.max(np.abs(R.dual), axis=(-2, -1)))
    defect = R.orthogonality_defect() / scale
    if np.any(defect > tol):
        raise ValueError(
            f"{name} must be an orthogonal dual tensor (R Rᵀ = I, det R = 1) to be a pose, but"
            f" its defect is {float(np.max(defect)):.3g} > {tol:g}"
        )


def structural_invariants(R: DualTensor) -> tuple[np.ndarray, np.ndarray]:
    """(Q, ρ) with **R** = (I + ερ̃)Q (Theorem 1, Eq. 14–16): Q = Re **R**, ρ = vect(Du(**R**)Qᵀ)."""
    Q = R.real
    M = R.dual @ np.swapaxes(Q, -1, -2)
    rho = 0.5 * np.stack(
        [M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0], M[..., 1, 0] - M[..., 0, 1]], -1
    )
    return Q, rho


def dual_quaternion_from_dual_tensor(R: DualTensor, *, check: bool = True) -> DualQuaternion:
    """The unit dual quaternion q̂ = r + ε½ρr with Δ(q̂) = **R** (Theorem 5).

    The sign of the double cover follows :func:`dualkin.quaternion.real.canonical_sign`
    (w > 0; at w = 0 the first non-zero of x, y, z positive). ``check`` rejects
    non-orthogonal tensors with a ``ValueError``.
    """
    if check:
        check_orthogonal(R, "R")
    Q, rho = structural_invariants(R)
    return DualQuaternion.from_rotation_translation(rq.from_rotation_matrix(Q), rho)


def dual_tensor_from_rotation_translation(Q, p) -> DualTensor:
    """**R** = (I + εp̃)Q from rotation matrices ``(…, 3, 3)`` and translations ``(…, 3)``."""
    Q = as_float_array(Q, "Q", (3, 3))
    p = as_float_array(p, "p", (3,))
    P = (~DualVector._new(p, np.zeros_like(p))).real
    Q, P = np.broadcast_arrays(Q, P)
    return DualTensor._new(np.array(Q), P @ Q)


def dual_tensor_from_matrix(T, name: str = "T") -> DualTensor:
    """φ(g) = (I + εp̃)Q for homogeneous matrices ``(…, 4, 4)`` (Theorem 2, Eq. 15)."""
    T = as_float_array(T, name, (4, 4))
    _require_homogeneous(T, name)
    from .dual_quaternion import _require_rotation_matrix

    _require_rotation_matrix(T[..., :3, :3], f"{name}[..., :3, :3]")
    return dual_tensor_from_rotation_translation(T[..., :3, :3], T[..., :3, 3])


def matrix_from_dual_tensor(R: DualTensor) -> np.ndarray:
    """φ⁻¹(**R**) = [[Q, ρ], [0, 1]] (Eq. 16), ``(…, 4, 4)``."""
    Q, rho = structural_invariants(R)
    out = np.zeros(R.batch_shape + (4, 4))
    out[..., :3, :3] = Q
    out[..., :3, 3] = rho
    out[..., 3, 3] = 1.0
    return out


def dual_quaternion_from_matrix(T, name: str = "T") -> DualQuaternion:
    """Unit dual quaternions of homogeneous matrices ``(…, 4, 4)``."""
    return DualQuaternion.from_matrix(T, name)


def matrix_from_dual_quaternion(q: DualQuaternion) -> np.ndarray:
    """Homogeneous matrices ``(…, 4, 4)`` of unit dual quaternions."""
    return q.matrix()


def euler_vector_from_dual_tensor(R: DualTensor, *, check: bool = True) -> DualVector:
    """The principal log: **α** with exp(**α̃**) = **R**, rotation angle in [0, π] (Eq. 26)."""
    return dual_quaternion_from_dual_tensor(R, check=check).euler_vector()


def dual_tensor_from_euler_vector(alpha: DualVector) -> DualTensor:
    """exp(**α̃**) (Eq. 17, 25): see :meth:`DualTensor.exp`."""
    return DualTensor.exp(alpha)


def natural_invariants_from_euler_vector(alpha: DualVector) -> tuple[DualNumber, DualVector]:
    """(α + εd, u + εu⁰) from the dual Euler vector **α** = θu + ε(d u + θu⁰) (Theorem 3).

    Edge cases (docs/maths.md §1, §4.2): for θ = 0 and ρ ≠ 0 (pure translation) u = ρ/‖ρ‖,
    d = ‖ρ‖, u⁰ = 0; for the identity u = (0, 0, 1) by convention and d = 0. At θ = π
    either sign of u is valid; the one returned comes from the canonical quaternion sign.
    u⁰ grows like |ρ⊥|/θ as θ → 0 (the axis runs off to infinity; docs/maths.md §3.5).
    """
    a, a0 = alpha.real, alpha.dual
    theta = np.linalg.norm(a, axis=-1)
    rot = theta > 0
    n0 = np.linalg.norm(a0, axis=-1)
    safe_t = np.where(rot, theta, 1.0)[..., None]
    u_rot = a / safe_t
    trans = (~rot) & (n0 > 0)
    u_trans = a0 / np.where(trans, n0, 1.0)[..., None]
    ez = np.broadcast_to(np.array([0.0, 0.0, 1.0]), a.shape)
    u = np.where(rot[..., None], u_rot, np.where(trans[..., None], u_trans, ez))
    d = np.einsum("...i,...i->...", a0, u)
    u0 = np.where(rot[..., None], (a0 - d[..., None] * u) / safe_t, 0.0)
    # a principal log can exceed π by an ulp at half-turns: snap those to π exactly
    theta = np.where((theta > np.pi) & (theta <= np.pi * (1 + 1e-14)), np.pi, theta)
    return DualNumber._new(theta, d), DualVector._new(u, u0)


def natural_invariants(pose) -> tuple[DualNumber, DualVector]:
    """(dual angle α + εd, Mozzi–Chasles axis u + εu⁰) of a pose (Theorems 3–4).

    ``pose`` is a unit :class:`DualQuaternion` or an orthogonal :class:`DualTensor`
    (``ValueError`` otherwise, as ``cayley_inverse``); batch ``(*batch,)``. Returns a
    ``DualNumber`` ``(*batch,)`` and a ``DualVector`` ``(*batch, 3)``.
    α ∈ [0, π]; d is the translation along the axis (the pitch distance).
    """
    if isinstance(pose, DualTensor):
        alpha = euler_vector_from_dual_tensor(pose)
    elif isinstance(pose, DualQuaternion):
        check_unit(pose, "natural_invariants: q")
        alpha = pose._euler_vector()
    else:
        raise TypeError(f"pose must be a DualQuaternion or DualTensor, got {type(pose).__name__}")
    return natural_invariants_from_euler_vector(alpha)


def dual_tensor_from_natural_invariants(angle: DualNumber, axis: DualVector) -> DualTensor:
    """**R**(α, u) = I + sin α ũ + (1 − cos α) ũ² (Eq. 17), in dual arithmetic."""
    from ..algebra import functions as F

    U = ~axis
    return DualTensor.identity(axis.batch_shape) + U * F.sin(angle) + (U @ U) * (1.0 - F.cos(angle))
