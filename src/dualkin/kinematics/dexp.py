"""Tangent operators of the exponential coordinates (dual Euler vector), Eq. (81)–(85).

For **R** = exp(α̃) with the dual Euler vector **α** = θu + εα⁰ (Eq. 25) and θ² = **α**·**α**
(a dual number, so no |**α**| is needed):

* dexp_**α** = I + c₁(θ²) α̃ + c₂(θ²) α̃²  (Eq. 82), spatial: **ω** = dexp_**α** **α̇** (Eq. 81),
  body: **ω**_B = dexp_**α**ᵀ **α̇**;
* dexp_**α**⁻¹ = I − ½α̃ + c₃(θ²) α̃²  (Eq. 84): **α̇** = dexp⁻¹ **ω** (Eq. 83) =
  dexp^{−T} **ω**_B (Eq. 85);

with c₁ = (1 − cos θ)/θ², c₂ = (θ − sin θ)/θ³, c₃ = (1 − (θ/2)cot(θ/2))/θ², each an even
function of θ² evaluated by its Taylor series near 0 (docs/maths.md §3.2). At a pure
translation (Re **α** = 0) c₂ = 1/6 and c₃ = 1/12 exactly and α̃² = 0, so
dexp = I + ½α̃ and dexp⁻¹ = I − ½α̃ (the limits the paper's (82)/(84) leave as 0/0,
docs/errata.md (statements that need a qualification)).

Pinocchio (docs/maths.md §2): ``pin.Jexp6(Motion(α⁰, α))`` is the 6×6 block of dexp_**α**ᵀ,
``M.action @ pin.Jexp6`` that of dexp_**α**, and ``pin.Jlog6(M)`` that of dexp_**α**^{−T}.
"""

from __future__ import annotations

import numpy as np

from ..algebra import DualTensor, DualVector
from ..algebra.even import (
    half_cot_coefficient,
    one_minus_cos_over_s,
    sinc_sqrt,
    theta_minus_sin_over_theta3,
)
from .axial import AxialTensor, constant

__all__ = [
    "dexp",
    "dexp_inv",
    "dexp_body",
    "dexp_inv_body",
    "dexp_axial",
    "dexp_inv_axial",
    "check_dexp_invertible",
]


def _require_vector(a, name: str) -> DualVector:
    if not isinstance(a, DualVector):
        raise TypeError(f"{name} must be a DualVector (dual Euler vector), got {type(a).__name__}")
    return a


def dexp_axial(a: DualVector) -> AxialTensor:
    """dexp_**a** = sinc θ I + c₁ ã + c₂ **a**⊗**a** (Eq. 82 with ã² = **a**⊗**a** − θ² I)."""
    a = _require_vector(a, "a")
    Y = a.squared_norm()
    return AxialTensor(sinc_sqrt(Y), one_minus_cos_over_s(Y), theta_minus_sin_over_theta3(Y), a)


def check_dexp_invertible(a: DualVector, name: str = "a") -> None:
    """``ValueError`` where dexp_**a** is singular: Re θ = 2kπ, k ≥ 1 (Eq. 84)."""
    theta = np.linalg.norm(a.real, axis=-1)
    k = np.round(theta / (2.0 * np.pi))
    bad = (k >= 1) & (np.abs(theta - 2.0 * np.pi * k) <= 1e-12 * np.maximum(1.0, theta))
    if np.any(bad):
        worst = float(np.max(np.where(bad, theta, 0.0)))
        raise ValueError(
            f"dexp^-1 is singular at |Re {name}| = 2kπ (k ≥ 1), got |Re {name}| = {worst!r};"
            " use the equivalent Euler vector of norm 2π − |α| (the principal log)"
        )


def dexp_inv_axial(a: DualVector) -> AxialTensor:
    """dexp_**a**⁻¹ = (θ/2)cot(θ/2) I − ½ã + c₃ **a**⊗**a** (Eq. 84); singular at θ = 2kπ, k ≥ 1."""
    a = _require_vector(a, "a")
    check_dexp_invertible(a)
    Y = a.squared_norm()
    c3 = half_cot_coefficient(Y)
    return AxialTensor(1.0 - c3 * Y, constant(-0.5, Y), c3, a)


def dexp(a: DualVector) -> DualTensor:
    """dexp_**a** (Eq. 82), spatial convention: **ω** = dexp_**a** **ȧ** (Eq. 81).

    Args:
        a: the dual Euler vector **α** = θu + εα⁰, batch shape ``B``.

    Returns:
        DualTensor of batch shape ``B``. Its 6×6 block [[A, A⁰], [0, A]] acts on
        Pinocchio's [linear; angular] order and equals ``M.action @ pin.Jexp6(ν)``.
    """
    return dexp_axial(a).tensor()


def dexp_inv(a: DualVector) -> DualTensor:
    """dexp_**a**⁻¹ (Eq. 84): **ȧ** = dexp_**a**⁻¹ **ω** (Eq. 83). ``ValueError`` at θ = 2kπ."""
    return dexp_inv_axial(a).tensor()


def dexp_body(a: DualVector) -> DualTensor:
    """dexp_**a**ᵀ = dexp_{−**a**}: **ω**_B = dexp_**a**ᵀ **ȧ**; block = ``pin.Jexp6``."""
    return dexp_axial(a).T.tensor()


def dexp_inv_body(a: DualVector) -> DualTensor:
    """dexp_**a**^{−T}: **ȧ** = dexp^{−T} **ω**_B (Eq. 85); block = ``pin.Jlog6``."""
    return dexp_inv_axial(a).T.tensor()
