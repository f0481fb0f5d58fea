"""Dual tensors A = A + εA⁰ ∈ L(V₃, V₃), batched; paper §2.3, Eq. (7)–(12).

The 6×6 real image of A acting on [dual part; real part] is [[A, A⁰], [0, A]]: with
Pinocchio's [linear; angular] motion ordering that is exactly ``SE3.action`` for the
tensor of a placement (docs/maths.md §2).
"""

from __future__ import annotations

import numpy as np

from .base import DualBase
from .even import one_minus_cos_over_s, sinc_sqrt
from .number import DualNumber
from .vector import DualVector, scalar_parts

__all__ = ["DualTensor"]


def _mm(a, b):
    return np.matmul(a, b)


def _mv(a, v):
    return np.einsum("...ij,...j->...i", a, v)


def _adjugate(a: np.ndarray) -> np.ndarray:
    """Transpose of the cofactor matrix of 3×3 matrices (…, 3, 3)."""
    c = np.empty_like(a)
    c[..., 0, 0] = a[..., 1, 1] * a[..., 2, 2] - a[..., 1, 2] * a[..., 2, 1]
    c[..., 0, 1] = a[..., 0, 2] * a[..., 2, 1] - a[..., 0, 1] * a[..., 2, 2]
    c[..., 0, 2] = a[..., 0, 1] * a[..., 1, 2] - a[..., 0, 2] * a[..., 1, 1]
    c[..., 1, 0] = a[..., 1, 2] * a[..., 2, 0] - a[..., 1, 0] * a[..., 2, 2]
    c[..., 1, 1] = a[..., 0, 0] * a[..., 2, 2] - a[..., 0, 2] * a[..., 2, 0]
    c[..., 1, 2] = a[..., 0, 2] * a[..., 1, 0] - a[..., 0, 0] * a[..., 1, 2]
    c[..., 2, 0] = a[..., 1, 0] * a[..., 2, 1] - a[..., 1, 1] * a[..., 2, 0]
    c[..., 2, 1] = a[..., 0, 1] * a[..., 2, 0] - a[..., 0, 0] * a[..., 2, 1]
    c[..., 2, 2] = a[..., 0, 0] * a[..., 1, 1] - a[..., 0, 1] * a[..., 1, 0]
    return c


class DualTensor(DualBase):
    """A batch of dual tensors A + εA⁰; ``real`` and ``dual`` have shape ``(*batch, 3, 3)``.

    ``A @ B`` (tensor product), ``A @ v`` (action on a :class:`DualVector`), ``A * s``
    with a dual number or real scalar, ``+``/``−``; ``A.T`` transpose (Eq. 8),
    ``trace()``, ``det()`` (Eq. 9), ``vect()`` (axial vector of the skew part),
    ``inverse()`` where Re A is invertible. ``DualTensor.exp(a)`` is exp(ã) (Eq. 17/25).
    An orthogonal dual tensor of a pose is R = (I + ερ̃)Q (Theorem 2): see
    :mod:`dualkin.quaternion` for Δ, its inverse and the log.
    """

    __slots__ = ()
    component_shape = (3, 3)

    @classmethod
    def identity(cls, batch_shape=()) -> DualTensor:
        real = np.broadcast_to(np.eye(3), tuple(batch_shape) + (3, 3)).copy()
        return cls._new(real, np.zeros_like(real))

    @classmethod
    def exp(cls, a: DualVector) -> DualTensor:
        """exp(ã) = I + sinc θ ã + ((1 − cos θ)/θ²) ã² with θ² = a·a (Eq. 17, 25).

        Evaluated on the dual number θ² (no |a|), so it is exact for pure dual vectors
        (translations: exp(ε ã⁰) = I + ε ã⁰) and stable as θ → 0.
        """
        if not isinstance(a, DualVector):
            raise TypeError(f"DualTensor.exp: a must be a DualVector, got {type(a).__name__}")
        s = a.squared_norm()
        A = ~a
        A2 = A @ A
        return DualTensor.identity(a.batch_shape) + A * sinc_sqrt(s) + A2 * one_minus_cos_over_s(s)

    # --- arithmetic ---------------------------------------------------------------------
    def __neg__(self) -> DualTensor:
        return DualTensor._new(-self.real, -self.dual)

    def __add__(self, other):
        if not isinstance(other, DualTensor):
            return NotImplemented
        return DualTensor._new(self.real + other.real, self.dual + other.dual)

    def __sub__(self, other):
        if not isinstance(other, DualTensor):
            return NotImplemented
        return DualTensor._new(self.real - other.real, self.dual - other.dual)

    def __mul__(self, other):
        parts = scalar_parts(other)
        if parts is None:
            return NotImplemented
        r, d = parts
        r = r[..., None]
        if d is None:
            return DualTensor._new(self.real * r, self.dual * r)
        d = d[..., None]
        return DualTensor._new(self.real * r, self.real * d + self.dual * r)

    __rmul__ = __mul__

    def __matmul__(self, other):
        if isinstance(other, DualTensor):
            return DualTensor._new(
                _mm(self.real, other.real),
                _mm(self.real, other.dual) + _mm(self.dual, other.real),
            )
        if isinstance(other, DualVector):
            return DualVector._new(
                _mv(self.real, other.real), _mv(self.real, other.dual) + _mv(self.dual, other.real)
            )
        return NotImplemented

    # --- linear invariants ---------------------------------------------------------------
    @property
    def T(self) -> DualTensor:
        """Transpose (Eq. 8)."""
        return DualTensor._new(np.swapaxes(self.real, -1, -2), np.swapaxes(self.dual, -1, -2))

    def transpose(self) -> DualTensor:
        return self.T

    def trace(self) -> DualNumber:
        """trace A = tr A + ε tr A⁰ (Eq. 11)."""
        return DualNumber._new(
            np.trace(self.real, axis1=-2, axis2=-1), np.trace(self.dual, axis1=-2, axis2=-1)
        )

    def det(self) -> DualNumber:
        """det A = det A + ε tr(adj(A) A⁰) (Eq. 9)."""
        adj = _adjugate(self.real)
        det = np.einsum("...ij,...ji->...", self.real, adj) / 3.0
        return DualNumber._new(det, np.einsum("...ij,...ji->...", adj, self.dual))

    def vect(self) -> DualVector:
        """vect A: the axial vector of the skew part ½(A − Aᵀ) (§2.3)."""

        def v(m):
            return 0.5 * np.stack(
                [m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]],
                axis=-1,
            )

        return DualVector._new(v(self.real), v(self.dual))

    def inverse(self) -> DualTensor:
        """(A + εA⁰)⁻¹ = A⁻¹ − ε A⁻¹A⁰A⁻¹; ``ValueError`` where Re A is singular."""
        adj = _adjugate(self.real)
        det = np.einsum("...ij,...ji->...", self.real, adj) / 3.0
        scale = np.max(np.abs(self.real), axis=(-2, -1)) ** 3
        if np.any(np.abs(det) <= 1e-14 * np.where(scale == 0, 1.0, scale)):
            raise ValueError("DualTensor.inverse: the real part is singular (det Re A ≈ 0)")
        inv = adj / det[..., None, None]
        return DualTensor._new(inv, -_mm(_mm(inv, self.dual), inv))

    def symmetric(self) -> DualTensor:
        """½(A + Aᵀ)."""
        return DualTensor._new(
            0.5 * (self.real + np.swapaxes(self.real, -1, -2)),
            0.5 * (self.dual + np.swapaxes(self.dual, -1, -2)),
        )

    def orthogonality_defect(self) -> np.ndarray:
        """max |R Rᵀ − I| over real and dual parts, plus |det Re R − 1|; batch shape."""
        P = self @ self.T
        eye = np.eye(3)
        d_real = np.max(np.abs(P.real - eye), axis=(-2, -1))
        d_dual = np.max(np.abs(P.dual), axis=(-2, -1))
        det = np.linalg.det(self.real)
        return np.maximum(np.maximum(d_real, d_dual), np.abs(det - 1.0))

    def is_orthogonal(self, tol: float = 1e-12) -> np.ndarray:
        """R Rᵀ = I and det R = 1 within ``tol`` (the dual orthogonal group, Eq. 13)."""
        return self.orthogonality_defect() <= tol

    def block_matrix(self) -> np.ndarray:
        """The 6×6 real image [[A, A⁰], [0, A]], shape ``(*batch, 6, 6)`` (docs/maths.md §2)."""
        out = np.zeros(self.batch_shape + (6, 6))
        out[..., :3, :3] = self.real
        out[..., :3, 3:] = self.dual
        out[..., 3:, 3:] = self.real
        return out

    @classmethod
    def from_block_matrix(cls, M, name: str = "M") -> DualTensor:
        """Inverse of :meth:`block_matrix`; checks the block structure [[A, A⁰], [0, A]]."""
        from .._validation import as_float_array

        M = as_float_array(M, name, (6, 6))
        A, A0 = M[..., :3, :3], M[..., :3, 3:]
        scale = max(1.0, float(np.max(np.abs(M)))) if M.size else 1.0
        defect = max(
            float(np.max(np.abs(M[..., 3:, :3]), initial=0.0)),
            float(np.max(np.abs(M[..., 3:, 3:] - A), initial=0.0)),
        )
        if defect > 1e-12 * scale:
            raise ValueError(
                f"{name} is not a dual-tensor block [[A, A0], [0, A]]: the lower blocks differ"
                f" from (0, A) by {defect:.3g}"
            )
        return cls._new(np.array(A), np.array(A0))
