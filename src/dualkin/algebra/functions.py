"""Functions of dual numbers by the dual extension f(a + εa⁰) = f(a) + εa⁰ f′(a), Eq. (2).

Every function accepts a :class:`DualNumber` (or a real array, returned as a
DualNumber with dual part 0) and is batched. Where f′ is singular the error names
the function: ``sqrt`` and ``root`` need Re a > 0 for a finite dual part (Re a = 0 is
allowed when a⁰ = 0 there too, giving dual part 0), ``log`` needs Re a > 0.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from . import even
from .number import DualNumber, as_dual_number

__all__ = [
    "lift",
    "sin",
    "cos",
    "tan",
    "arctan",
    "arctan2",
    "sqrt",
    "root",
    "exp",
    "log",
    "absolute",
    "cos_sqrt",
    "sinc_sqrt",
    "one_minus_cos_over_s",
    "theta_minus_sin_over_theta3",
    "half_cot_coefficient",
]


def lift(f: Callable, df: Callable) -> Callable[[DualNumber], DualNumber]:
    """Dual extension of a real function f with derivative df (Eq. 2)."""

    def lifted(a):
        a = as_dual_number(a, "a")
        return DualNumber._new(f(a.real), a.dual * df(a.real))

    lifted.__name__ = getattr(f, "__name__", "lifted")
    lifted.__doc__ = f"Dual extension of {lifted.__name__}: f(a) + εa⁰f′(a)."
    return lifted


def sin(a) -> DualNumber:
    """sin a = sin a + εa⁰ cos a."""
    a = as_dual_number(a, "a")
    return DualNumber._new(np.sin(a.real), a.dual * np.cos(a.real))


def cos(a) -> DualNumber:
    """cos a = cos a − εa⁰ sin a."""
    a = as_dual_number(a, "a")
    return DualNumber._new(np.cos(a.real), -a.dual * np.sin(a.real))


def tan(a) -> DualNumber:
    """tan a = tan a + εa⁰/cos²a."""
    a = as_dual_number(a, "a")
    c = np.cos(a.real)
    return DualNumber._new(np.tan(a.real), a.dual / (c * c))


def arctan(a) -> DualNumber:
    """arctan a = arctan a + εa⁰/(1 + a²)."""
    a = as_dual_number(a, "a")
    return DualNumber._new(np.arctan(a.real), a.dual / (1.0 + a.real * a.real))


def arctan2(y, x) -> DualNumber:
    """atan2(y, x) with dual part (x y⁰ − y x⁰)/(x² + y²); needs (x, y) ≠ (0, 0)."""
    y = as_dual_number(y, "y")
    x = as_dual_number(x, "x")
    r2 = x.real * x.real + y.real * y.real
    if np.any(r2 == 0):
        raise ZeroDivisionError("arctan2: x and y are both 0 (angle undefined)")
    return DualNumber._new(np.arctan2(y.real, x.real), (x.real * y.dual - y.real * x.dual) / r2)


def _root_dual(a: DualNumber, value: np.ndarray, n: float, name: str) -> np.ndarray:
    if np.any(a.real < 0):
        raise ValueError(f"{name}: needs a non-negative real part")
    zero = a.real == 0
    if np.any(zero & (a.dual != 0)):
        raise ZeroDivisionError(
            f"{name}: real part 0 with a non-zero dual part has no dual root"
            " (the derivative is infinite)"
        )
    safe = np.where(zero, 1.0, value)
    safe_a = np.where(zero, 1.0, a.real)
    return np.where(zero, 0.0, a.dual * safe / (n * safe_a))


def sqrt(a) -> DualNumber:
    """√a = √a + εa⁰/(2√a)."""
    a = as_dual_number(a, "a")
    if np.any(a.real < 0):
        raise ValueError("sqrt: needs a non-negative real part")
    v = np.sqrt(a.real)
    return DualNumber._new(v, _root_dual(a, v, 2.0, "sqrt"))


def root(a, n: int) -> DualNumber:
    """ⁿ√a = ⁿ√a + εa⁰/(n ⁿ√(aⁿ⁻¹)) (paper §2.1); odd n also accepts a < 0."""
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"root: n must be an integer ≥ 1, got {n!r}")
    a = as_dual_number(a, "a")
    if n % 2 == 1:
        v = np.cbrt(a.real) if n == 3 else np.sign(a.real) * np.abs(a.real) ** (1.0 / n)
        zero = a.real == 0
        if np.any(zero & (a.dual != 0)):
            raise ZeroDivisionError("root: real part 0 with a non-zero dual part")
        safe_v = np.where(zero, 1.0, v)
        safe_a = np.where(zero, 1.0, a.real)
        return DualNumber._new(v, np.where(zero, 0.0, a.dual * safe_v / (n * safe_a)))
    if np.any(a.real < 0):
        raise ValueError(f"root: an even root (n = {n}) needs a non-negative real part")
    v = a.real ** (1.0 / n)
    return DualNumber._new(v, _root_dual(a, v, float(n), "root"))


def exp(a) -> DualNumber:
    """exp a = eᵃ(1 + εa⁰)."""
    a = as_dual_number(a, "a")
    e = np.exp(a.real)
    return DualNumber._new(e, a.dual * e)


def log(a) -> DualNumber:
    """log a = log a + εa⁰/a, Re a > 0."""
    a = as_dual_number(a, "a")
    if np.any(a.real <= 0):
        raise ValueError("log: needs a positive real part")
    return DualNumber._new(np.log(a.real), a.dual / a.real)


def absolute(a) -> DualNumber:
    """|a| = |a| + ε sgn(a) a⁰ (same as ``abs(a)``)."""
    return abs(as_dual_number(a, "a"))


cos_sqrt = even.cos_sqrt
sinc_sqrt = even.sinc_sqrt
one_minus_cos_over_s = even.one_minus_cos_over_s
theta_minus_sin_over_theta3 = even.theta_minus_sin_over_theta3
half_cot_coefficient = even.half_cot_coefficient
