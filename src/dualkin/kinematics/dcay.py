"""Tangent operators of the Cayley-n coordinates, Theorem 20 (Eq. 86–89), for any n ≥ 1.

For **R** = cay_n(**v**) := Δ(cay_{n/2}(**v**)) with Y = **v**·**v**, N = 1 + Y and p = p_n(Y),
q = q_n(Y) (Theorem 13, corrected Lemma 2):

* dcay_n = N⁻ⁿ [ 2pq I + 2q² ṽ + 2 r_n **v**⊗**v** ]   (Eq. 88), r_n = (nNⁿ⁻¹ − pq)/Y;
* dcay_n⁻¹ = (p/2q) I − ½ṽ + (s_n/(2nq)) **v**⊗**v**   (Eq. 89), s_n = (Nq − np)/Y;

r_n and s_n are polynomials (docs/maths.md §1.8; :mod:`dualkin.kinematics.polynomials`), so
both operators are exact at pure translations (Re **v** = 0) and stable at **v** = 0; they are
evaluated through the bounded scalars of :func:`~dualkin.kinematics.polynomials.cayley_scalars`.

Conventions (docs/maths.md §1.8, checked by finite differences in the tests):
spatial **ω** = dcay_n **v̇** (Eq. 86), body **ω**_B = dcay_nᵀ **v̇**;
**v̇** = dcay_n⁻¹ **ω** = dcay_n^{−T} **ω**_B (Eq. 87, 90, 91). The 6×6 block
[[A, A⁰], [0, A]] of dcay_n maps [v̇⁰; v̇] to the Pinocchio WORLD velocity [v; ω].

dcay_n⁻¹ is singular where q_n = 0 with **v** ≠ 0 — for n ≥ 3 at |Re **v**| = tan(π/n), the
rotation angle 2π (docs/maths.md §3.6) — and a ``ValueError`` says so.
"""

from __future__ import annotations

import numpy as np

from ..algebra import DualNumber, DualTensor, DualVector
from ..cayley.polynomials import check_order
from .axial import AxialTensor, apply_arrays, constant
from .frames import check_frame
from .polynomials import cayley_scalars, scalar_arrays

__all__ = [
    "check_dcay_invertible",
    "dcay",
    "dcay_inv",
    "dcay_body",
    "dcay_inv_body",
    "dcay_axial",
    "dcay_inv_axial",
    "dcay_inv_apply",
    "dcay_inv_kernel",
    "chart_margin_from_phi",
]

#: |nφ − mπ| (φ = arctan|Re v|) below which dcay_n⁻¹ is reported singular
_SINGULAR_ANGLE = 1e-13


def _require_vector(v, name: str = "v") -> DualVector:
    if not isinstance(v, DualVector):
        raise TypeError(f"{name} must be a DualVector (Cayley-n coordinates), got {type(v).__name__}")
    return v


def _singular_phi(phi: np.ndarray, n: int) -> np.ndarray:
    """Where nφ = mπ with 1 ≤ m < n/2 (φ = arctan|Re v|): q_n(|v|) = 0."""
    m = np.round(n * phi / np.pi)
    return (m >= 1) & (2 * m < n) & (np.abs(n * phi - m * np.pi) <= _SINGULAR_ANGLE)


def _raise_singular(phi, bad, n, name="v"):
    worst = float(np.max(np.where(bad, np.tan(phi), 0.0)))
    raise ValueError(
        f"dcay_{n}^-1 is singular at |Re {name}| = {worst:.17g}: q_{n}(|{name}|) = 0, the"
        f" rotation angle 2n·arctan|{name}| is a multiple of 2π (for n ≥ 3 first at"
        f" |{name}| = tan(π/n)); use another branch"
    )


def check_dcay_invertible(v: DualVector, n: int, name: str = "v") -> None:
    """``ValueError`` where dcay_n(**v**) is singular: q_n(|v|) = 0 with **v** ≠ 0.

    With φ = arctan|Re **v**| ∈ [0, π/2), q_n(|v|) ∝ sin(nφ), so the singular set is
    nφ = mπ with 1 ≤ m < n/2: the rotation angle 2nφ is 2mπ (for n ≥ 3 first at
    |v| = tan(π/n)). For n = 1, 2 there is no singular point at finite **v**.
    """
    phi = np.arctan(np.linalg.norm(v.real, axis=-1))
    bad = _singular_phi(phi, n)
    if np.any(bad):
        _raise_singular(phi, bad, n, name)


def chart_margin_from_phi(phi: np.ndarray, n: int) -> np.ndarray:
    """2n·dist(φ, {π/2} ∪ {mπ/n : m ≥ 1}): the rotation angle left before the Cayley-n chart
    degenerates (|v| → ∞ or q_n = 0), as :func:`dualkin.cayley.cayley_margin` defines it."""
    step = np.pi / n
    m = np.maximum(np.rint(phi / step), 1.0)
    return np.maximum(2.0 * n * np.minimum(np.abs(phi - m * step), np.pi / 2 - phi), 0.0)


def dcay_axial(v: DualVector, n: int) -> AxialTensor:
    """dcay_n(**v**) (Eq. 88) as a I + b ṽ + c **v**⊗**v** (see :class:`AxialTensor`).

    a = 2PQ = q_{2n}/Nⁿ, b = 2Q² = 2q_n²/Nⁿ, c = 2r_n/Nⁿ with the normalised scalars of
    :func:`~dualkin.kinematics.polynomials.cayley_scalars`.
    """
    v = _require_vector(v)
    n = check_order(n)
    S = cayley_scalars(v.squared_norm(), n)
    P, Q = S["P"], S["Q"]
    return AxialTensor(P * Q * 2.0, Q * Q * 2.0, S["r"] * 2.0, v)


def dcay_inv_axial(v: DualVector, n: int) -> AxialTensor:
    """dcay_n⁻¹(**v**) (Eq. 89) as a I + b ṽ + c **v**⊗**v**; ``ValueError`` where q_n = 0.

    a = p_n/(2q_n) = P/(2Q), b = −½, c = s_n/(2n q_n) = s/(2nQ) (:func:`cayley_scalars`).
    """
    v = _require_vector(v)
    n = check_order(n)
    check_dcay_invertible(v, n)
    Y = v.squared_norm()
    S = cayley_scalars(Y, n)
    inv_q = _reciprocal(S["Q"])
    return AxialTensor(S["P"] * inv_q * 0.5, constant(-0.5, Y), S["s"] * inv_q * (0.5 / n), v)


def dcay_inv_apply(v: DualVector, n: int, twist: DualVector, frame: str = "spatial") -> DualVector:
    """**v̇** = dcay_n⁻¹(**v**) **ω** (spatial) or dcay_n^{−T}(**v**) **ω**_B (body), Eq. (87).

    The same coefficients as :func:`dcay_inv_axial`, fused on raw arrays (the integrators'
    right-hand side). ``ValueError`` where q_n = 0.
    """
    v = _require_vector(v)
    n = check_order(n)
    if not isinstance(twist, DualVector):
        raise TypeError(f"twist must be a DualVector ω + εv, got {type(twist).__name__}")
    body = check_frame(frame) == "body"
    real, dual, _ = dcay_inv_kernel(v.real, v.dual, twist.real, twist.dual, n, body)
    return DualVector._new(real, dual)


def dcay_inv_kernel(vr, vd, xr, xd, n: int, body: bool):
    """(real, dual, margin) of dcay_n^{−1}(**v**)**x** (or dcay_n^{−T}**x** if ``body``) on raw
    arrays, with the chart margin :func:`chart_margin_from_phi` of **v**. ``ValueError`` where
    q_n = 0 (margin 0)."""
    y = np.einsum("...i,...i->...", vr, vr)
    yd = 2.0 * np.einsum("...i,...i->...", vr, vd)
    phi = np.arctan(np.sqrt(y))
    margin = chart_margin_from_phi(phi, n)
    if not np.all(margin > 2.0 * n * _SINGULAR_ANGLE):  # q_n = 0 (or |v| overflowing)
        bad = _singular_phi(phi, n) | ~(margin > 2.0 * n * _SINGULAR_ANGLE)
        _raise_singular(phi, bad, n)
    S = scalar_arrays(y, n, r=False, phi=phi)
    P, Q, s = S["P"], S["Q"], S["s"]
    iq = 1.0 / Q
    a = 0.5 * P * iq
    c = (0.5 / n) * s * iq
    a_d = yd * (0.5 * S["dP"] * iq - a * S["dQ"] * iq)
    c_d = yd * ((0.5 / n) * S["ds"] * iq - c * S["dQ"] * iq)
    b = np.full_like(y, 0.5 if body else -0.5)
    real, dual = apply_arrays(a, a_d, b, np.zeros_like(y), c, c_d, vr, vd, xr, xd)
    return real, dual, margin


def _reciprocal(x: DualNumber) -> DualNumber:
    """1/x for a dual number with non-zero real part (checked by the caller)."""
    inv = 1.0 / x.real
    return DualNumber._new(inv, -x.dual * inv * inv)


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
