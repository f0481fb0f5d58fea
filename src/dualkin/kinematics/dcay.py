"""Tangent operators of the Cayley-n coordinates, Theorem 20 (Eq. 86–89), for any n ≥ 1.

For **R** = cay_n(**v**) := Δ(cay_{n/2}(**v**)) with Y = **v**·**v**, N = 1 + Y and p = p_n(Y),
q = q_n(Y) (Theorem 13, corrected Lemma 2):

* dcay_n = N⁻ⁿ [ 2pq I + 2q² ṽ + 2 r_n **v**⊗**v** ]   (Eq. 88), r_n = (nNⁿ⁻¹ − pq)/Y;
* dcay_n⁻¹ = (p/2q) I − ½ṽ + (s_n/(2nq)) **v**⊗**v**   (Eq. 89), s_n = (Nq − np)/Y;

r_n and s_n are polynomials (MATH.md §1.8; :mod:`dualkin.kinematics.polynomials`), so
both operators are exact at pure translations (Re **v** = 0) and stable at **v** = 0.

Conventions (MATH.md §1.8, checked by finite differences in the tests):
spatial **ω** = dcay_n **v̇** (Eq. 86), body **ω**_B = dcay_nᵀ **v̇**;
**v̇** = dcay_n⁻¹ **ω** = dcay_n^{−T} **ω**_B (Eq. 87, 90, 91). The 6×6 block
[[A, A⁰], [0, A]] of dcay_n maps [v̇⁰; v̇] to the Pinocchio WORLD velocity [v; ω].

dcay_n⁻¹ is singular where q_n = 0 with **v** ≠ 0 — for n ≥ 3 at |Re **v**| = tan(π/n), the
rotation angle 2π (MATH.md §3.6) — and a ``ValueError`` says so.
"""

from __future__ import annotations

import numpy as np

from ..algebra import DualNumber, DualTensor, DualVector
from ..cayley.polynomials import check_order, pq_normalized
from .axial import AxialTensor, constant
from .polynomials import poly_over_power, tangent_coefficients

__all__ = [
    "check_dcay_invertible",
    "dcay",
    "dcay_inv",
    "dcay_body",
    "dcay_inv_body",
    "dcay_axial",
    "dcay_inv_axial",
]

#: |nφ − mπ| (φ = arctan|Re v|) below which dcay_n⁻¹ is reported singular
_SINGULAR_ANGLE = 1e-13
#: Y below which r_n, s_n are evaluated as polynomials (above: as quotients, no cancellation)
_POLY_BELOW = 0.1


def _require_vector(v, name: str = "v") -> DualVector:
    if not isinstance(v, DualVector):
        raise TypeError(f"{name} must be a DualVector (Cayley-n coordinates), got {type(v).__name__}")
    return v


def check_dcay_invertible(v: DualVector, n: int, name: str = "v") -> None:
    """``ValueError`` where dcay_n(**v**) is singular: q_n(|v|) = 0 with **v** ≠ 0.

    With φ = arctan|Re **v**| ∈ [0, π/2), q_n(|v|) ∝ sin(nφ), so the singular set is
    nφ = mπ with 1 ≤ m < n/2: the rotation angle 2nφ is 2mπ (for n ≥ 3 first at
    |v| = tan(π/n)). For n = 1, 2 there is no singular point at finite **v**.
    """
    phi = np.arctan(np.linalg.norm(v.real, axis=-1))
    m = np.round(n * phi / np.pi)
    bad = (m >= 1) & (2 * m < n) & (np.abs(n * phi - m * np.pi) <= _SINGULAR_ANGLE)
    if np.any(bad):
        worst = float(np.max(np.where(bad, np.tan(phi), 0.0)))
        raise ValueError(
            f"dcay_{n}^-1 is singular at |Re {name}| = {worst:.17g}: q_{n}(|{name}|) = 0, the"
            f" rotation angle 2n·arctan|{name}| is a multiple of 2π (for n ≥ 3 first at"
            f" |{name}| = tan(π/n)); use another branch"
        )


def _select(small: np.ndarray, a: DualNumber, b: DualNumber) -> DualNumber:
    return DualNumber._new(np.where(small, a.real, b.real), np.where(small, a.dual, b.dual))


def _quotient(coefficients, numerator, Y: DualNumber, power: float) -> DualNumber:
    """P(Y)/N^power for a polynomial P(Y) = numerator/Y: the exact polynomial below
    :data:`_POLY_BELOW`, numerator/Y above (no cancellation there, no 2ⁿ growth)."""
    small = Y.real < _POLY_BELOW
    safe = _select(small, constant(1.0, Y), Y)
    if small.all():
        return poly_over_power(coefficients, Y, power)
    trig = numerator(safe) / safe
    if not small.any():
        return trig
    tiny = _select(small, Y, constant(0.0, Y))
    return _select(small, poly_over_power(coefficients, tiny, power), trig)


def dcay_axial(v: DualVector, n: int) -> AxialTensor:
    """dcay_n(**v**) (Eq. 88) as a I + b ṽ + c **v**⊗**v** (see :class:`AxialTensor`).

    a = 2p̃q̃, b = 2q̃², c = 2r_n/Nⁿ with the normalised p̃ = p_n/N^{n/2}, q̃ = q_n/N^{n/2}
    (a bounded rotation recursion, :func:`~dualkin.cayley.polynomials.pq_normalized`) and
    r_n/Nⁿ = (n/N − p̃q̃)/Y, evaluated as the exact polynomial for small Y.
    """
    v = _require_vector(v)
    n = check_order(n)
    c = tangent_coefficients(n)
    Y = v.squared_norm()
    P, Q = pq_normalized(Y, n)
    PQ = P * Q
    r = _quotient(c.r, lambda y: n / (1.0 + y) - _pq_product(y, n), Y, n)
    return AxialTensor(PQ * 2.0, Q * Q * 2.0, r * 2.0, v)


def _pq_product(Y: DualNumber, n: int) -> DualNumber:
    P, Q = pq_normalized(Y, n)
    return P * Q


def dcay_inv_axial(v: DualVector, n: int) -> AxialTensor:
    """dcay_n⁻¹(**v**) (Eq. 89) as a I + b ṽ + c **v**⊗**v**; ``ValueError`` where q_n = 0.

    a = p̃/(2q̃), b = −½, c = s̃/(2n q̃) with s̃ = s_n/N^{n/2} = (N q̃ − n p̃)/Y, evaluated as the
    exact polynomial for small Y.
    """
    v = _require_vector(v)
    n = check_order(n)
    check_dcay_invertible(v, n)
    c = tangent_coefficients(n)
    Y = v.squared_norm()
    P, Q = pq_normalized(Y, n)

    def numerator(y):
        p, q = pq_normalized(y, n)
        return (1.0 + y) * q - n * p

    s = _quotient(c.s, numerator, Y, 0.5 * n)
    inv_q = 1.0 / Q
    return AxialTensor(P * inv_q * 0.5, constant(-0.5, Y), s * inv_q * (0.5 / n), v)


def dcay(v: DualVector, n: int) -> DualTensor:
    """The tangent operator dcay_n(**v**) of Eq. (88), spatial convention **ω** = dcay_n **v̇**.

    Args:
        v: Cayley-n coordinates (a higher-order Rodrigues dual vector), batch shape ``B``.
        n: the order, an integer ≥ 1.

    Returns:
        DualTensor of batch shape ``B``; its transpose is the body operator (Eq. 86).
    """
    return dcay_axial(v, n).tensor()


def dcay_inv(v: DualVector, n: int) -> DualTensor:
    """The kinematic tensor dcay_n⁻¹(**v**) of Eq. (89): **v̇** = dcay_n⁻¹ **ω** (Eq. 87)."""
    return dcay_inv_axial(v, n).tensor()


def dcay_body(v: DualVector, n: int) -> DualTensor:
    """dcay_n(**v**)ᵀ: **ω**_B = dcay_nᵀ **v̇** (Eq. 86); its block is Pinocchio's right Jacobian."""
    return dcay_axial(v, n).T.tensor()


def dcay_inv_body(v: DualVector, n: int) -> DualTensor:
    """dcay_n(**v**)^{−T}: **v̇** = dcay_n^{−T} **ω**_B (Eq. 87, 91)."""
    return dcay_inv_axial(v, n).T.tensor()
