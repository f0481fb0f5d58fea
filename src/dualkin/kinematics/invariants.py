"""Rates of the natural invariants (dual angle, dual axis) of a motion, Eq. (77)–(80).

For **R**(t) = exp(**α** ũ) with the dual angle **α** = α + εd and the unit dual axis
**u** = u + εu⁰ (Mozzi–Chasles axis, Theorem 3):

* α̇ = **ω**·**u** = **ω**_B·**u**                          (Eq. 77);
* **u̇** = Θ**ω** = Θᵀ**ω**_B, Θ = −½[ũ + cot(**α**/2) ũ²]   (Eq. 78);
* **ω** = α̇**u** + sin**α** **u̇** + (1 − cos**α**) **u**×**u̇**   (Eq. 79);
* **ω**_B = α̇**u** + sin**α** **u̇** − (1 − cos**α**) **u**×**u̇**  (Eq. 80).

Θ is singular where the axis is undefined, Re α ∈ 2πℤ (identity, pure translations and
full turns, docs/errata.md (statements that need a qualification)): :func:`natural_invariant_rates` raises a ``ValueError`` there.
"""

from __future__ import annotations

import numpy as np

from ..algebra import DualNumber, DualVector
from ..algebra import functions as F
from .frames import check_frame

__all__ = ["natural_invariant_rates", "twist_from_natural_invariant_rates"]


def _check(angle, axis):
    if not isinstance(angle, DualNumber):
        raise TypeError(f"angle must be a DualNumber α + εd, got {type(angle).__name__}")
    if not isinstance(axis, DualVector):
        raise TypeError(f"axis must be a unit DualVector u + εu⁰, got {type(axis).__name__}")


def natural_invariant_rates(
    angle: DualNumber, axis: DualVector, twist: DualVector, frame: str = "spatial"
) -> tuple[DualNumber, DualVector]:
    """(α̇, **u̇**) from the twist, Eq. (77)–(78).

    Args:
        angle: dual angle α + εd, batch shape ``B``; Re α must not be a multiple of 2π.
        axis: unit dual axis u + εu⁰ (u·u = 1, u·u⁰ = 0), batch shape ``B``.
        twist: DualVector (spatial **ω** or body **ω**_B by ``frame``), broadcasting with ``B``.
        frame: ``"spatial"`` or ``"body"``.

    Returns:
        (DualNumber α̇, DualVector **u̇**), batch shape ``B``.
    """
    _check(angle, axis)
    frame = check_frame(frame)
    if not isinstance(twist, DualVector):
        raise TypeError(f"twist must be a DualVector ω + εv, got {type(twist).__name__}")
    half = angle * 0.5
    s = np.sin(half.real)
    bad = np.abs(s) <= 1e-12
    if np.any(bad):
        raise ValueError(
            "natural_invariant_rates: Θ = −½[ũ + cot(α/2)ũ²] is singular at Re α = 2kπ (the"
            f" axis is undefined), got Re α = {float(np.ravel(angle.real)[np.argmax(np.ravel(bad))])!r}"
        )
    cot = F.cos(half) / F.sin(half)
    rate = twist.dot(axis)
    cross = axis.cross(twist)
    if frame == "body":
        cross = -cross
    u_rate = (cross + axis.cross(axis.cross(twist)) * cot) * -0.5
    return rate, u_rate


def twist_from_natural_invariant_rates(
    angle: DualNumber,
    axis: DualVector,
    angle_rate: DualNumber,
    axis_rate: DualVector,
    frame: str = "spatial",
) -> DualVector:
    """**ω** (Eq. 79) or **ω**_B (Eq. 80) from α̇ and **u̇** (**u̇** ⊥ **u**), batch shape ``B``."""
    _check(angle, axis)
    frame = check_frame(frame)
    if not isinstance(angle_rate, DualNumber):
        raise TypeError(f"angle_rate must be a DualNumber, got {type(angle_rate).__name__}")
    if not isinstance(axis_rate, DualVector):
        raise TypeError(f"axis_rate must be a DualVector, got {type(axis_rate).__name__}")
    sign = 1.0 if frame == "spatial" else -1.0
    return (
        axis * angle_rate
        + axis_rate * F.sin(angle)
        + axis.cross(axis_rate) * ((1.0 - F.cos(angle)) * sign)
    )
