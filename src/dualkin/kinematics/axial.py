"""Axial dual tensors T = a I + b ṽ + c **v**⊗**v**: the shape of every tangent operator.

dexp (Eq. 82, with α̃² = **α**⊗**α** − Y I), dexp⁻¹ (Eq. 84), dcay_n (Eq. 88), dcay_n⁻¹
(Eq. 89) and the caym operators all have this form with dual-number coefficients a, b,
c of batch shape ``B`` and a dual vector **v** of batch shape ``B``. Keeping the three
coefficients lets the integrators apply an operator, its transpose (the body version)
and its inverse with a few vector operations, without building 3×3 tensors.
"""

from __future__ import annotations

import numpy as np

from ..algebra import DualNumber, DualTensor, DualVector

__all__ = ["AxialTensor", "apply_arrays", "constant"]


#: the Levi-Civita symbol ε_ijk: (a × b)_i = ε_ijk a_j b_k
_LEVI_CIVITA = np.zeros((3, 3, 3))
_LEVI_CIVITA[0, 1, 2] = _LEVI_CIVITA[1, 2, 0] = _LEVI_CIVITA[2, 0, 1] = 1.0
_LEVI_CIVITA[0, 2, 1] = _LEVI_CIVITA[2, 1, 0] = _LEVI_CIVITA[1, 0, 2] = -1.0


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b on arrays (…, 3) broadcasting (one einsum: much faster than np.cross on small
    batches)."""
    return np.einsum("ijk,...j,...k->...i", _LEVI_CIVITA, a, b)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)


def apply_arrays(ar, ad, br, bd, cr, cd, vr, vd, xr, xd):
    """(a I + b ṽ + c **v**⊗**v**) **x** on raw arrays: coefficients of batch shape, vectors
    ``(…, 3)``; returns (real, dual) arrays. The hot path of the integrators."""
    c_r = _cross(vr, xr)
    c_d = _cross(vr, xd) + _cross(vd, xr)
    dr = _dot(vr, xr)
    dd = _dot(vr, xd) + _dot(vd, xr)
    a_r, a_d, b_r, b_d = ar[..., None], ad[..., None], br[..., None], bd[..., None]
    k_r = (cr * dr)[..., None]
    k_d = (cr * dd + cd * dr)[..., None]
    real = a_r * xr + b_r * c_r + k_r * vr
    dual = a_r * xd + a_d * xr + b_r * c_d + b_d * c_r + k_r * vd + k_d * vr
    return real, dual


def constant(value: float, like: DualNumber) -> DualNumber:
    """The dual number ``value`` + ε0 with the batch shape of ``like``."""
    return DualNumber._new(np.full_like(like.real, float(value)), np.zeros_like(like.real))


class AxialTensor:
    """T = a I + b ṽ + c **v**⊗**v**, with Tᵀ = a I − b ṽ + c **v**⊗**v**.

    Attributes:
        a, b, c: DualNumber coefficients, batch shape ``B``.
        v: DualVector, batch shape ``B``.

    T **x** = a **x** + b **v**×**x** + c (**v**·**x**) **v**.
    """

    __slots__ = ("a", "b", "c", "v")

    def __init__(self, a: DualNumber, b: DualNumber, c: DualNumber, v: DualVector):
        self.a, self.b, self.c, self.v = a, b, c, v

    @property
    def T(self) -> AxialTensor:
        """The transpose a I − b ṽ + c **v**⊗**v**."""
        return AxialTensor(self.a, -self.b, self.c, self.v)

    def transpose(self) -> AxialTensor:
        return self.T

    def tensor(self) -> DualTensor:
        """The dual tensor, batch shape ``B`` (real/dual arrays ``(*B, 3, 3)``)."""
        v = self.v
        I = DualTensor.identity(v.batch_shape)
        return I * self.a + (~v) * self.b + v.outer(v) * self.c

    def apply(self, x: DualVector) -> DualVector:
        """T **x** for a dual vector **x** broadcasting with ``B``."""
        return self._apply(x, 1.0)

    def apply_transpose(self, x: DualVector) -> DualVector:
        """Tᵀ **x**."""
        return self._apply(x, -1.0)

    def _apply(self, x: DualVector, sign: float) -> DualVector:
        a, b, c, v = self.a, self.b, self.c, self.v
        real, dual = apply_arrays(
            a.real, a.dual, sign * b.real, sign * b.dual, c.real, c.dual,
            v.real, v.dual, x.real, x.dual,
        )  # fmt: skip
        return DualVector._new(real, dual)

    def inverse(self) -> AxialTensor:
        """T⁻¹ = α I + β ṽ + γ **v**⊗**v** in closed form (no division by Y = **v**·**v**).

        α = a/(a² + b²Y), β = −b/(a² + b²Y), γ = (b² − ac)/((a + cY)(a² + b²Y)):
        a + cY is the eigenvalue along **v**, a ± i b |v| the pair across it.
        ``ZeroDivisionError`` where T is singular (a zero divisor).
        """
        Y = self.v.squared_norm()
        a, b, c = self.a, self.b, self.c
        across = a * a + b * b * Y
        along = a + c * Y
        return AxialTensor(a / across, -b / across, (b * b - a * c) / (along * across), self.v)

    def rescaled(self, scale: DualNumber, v: DualVector) -> AxialTensor:
        """The same tensor written with **v** = ``scale``·**w** where self is in **w**.

        a I + b w̃ + c **w**⊗**w** = a I + (b/s) ṽ + (c/s²) **v**⊗**v** for **w** = **v**/s.
        """
        inv = 1.0 / scale
        return AxialTensor(self.a, self.b * inv, self.c * inv * inv, v)

    def __matmul__(self, other: AxialTensor) -> AxialTensor:
        """Product of two axial tensors on the same **v** (ṽ² = **v**⊗**v** − Y I):
        (a₁a₂ − b₁b₂Y) I + (a₁b₂ + a₂b₁) ṽ + (a₁c₂ + a₂c₁ + c₁c₂Y + b₁b₂) **v**⊗**v**."""
        if not isinstance(other, AxialTensor):
            return NotImplemented
        Y = self.v.squared_norm()
        a1, b1, c1 = self.a, self.b, self.c
        a2, b2, c2 = other.a, other.b, other.c
        return AxialTensor(
            a1 * a2 - b1 * b2 * Y,
            a1 * b2 + a2 * b1,
            a1 * c2 + a2 * c1 + c1 * c2 * Y + b1 * b2,
            self.v,
        )
