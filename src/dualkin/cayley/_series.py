"""Even functions of the half-angle θ used by the Cayley inverses (exact Taylor coefficients).

h_n(θ²) = tan(θ/n)/sin θ is the factor of the principal inverse v₀ = h_n(θ²) **q** of a
canonical unit dual quaternion q̂ = (cos θ, **q**), **q** = u sin θ (Eq. 49 with k = 0):
it is analytic for |θ| < π (n ≥ 2), equals 1/n at θ = 0 and is evaluated on the dual
number θ² (no |**q**|), so pure translations come out exact.
"""

from __future__ import annotations

from fractions import Fraction
from functools import cache

import numpy as np

from ..algebra.even import EvenFunction

__all__ = ["tan_over_sin"]

_TERMS = 24


def _tan_coefficients(count: int) -> list[Fraction]:
    """a_m with tan x = Σ a_m x^m, m < count, from tan' = 1 + tan²."""
    a = [Fraction(0)] * (count + 1)
    for m in range(count):
        acc = Fraction(1) if m == 0 else Fraction(0)
        acc += sum((a[i] * a[m - i] for i in range(m + 1)), Fraction(0))
        a[m + 1] = acc / (m + 1)
    return a[:count]


def _series_divide(num: list[Fraction], den: list[Fraction], terms: int) -> list[Fraction]:
    out: list[Fraction] = []
    for k in range(terms):
        acc = num[k] - sum((out[i] * den[k - i] for i in range(k)), Fraction(0))
        out.append(acc / den[0])
    return out


@cache
def tan_over_sin(n: int) -> EvenFunction:
    """h_n(s) = tan(√s/n)/sin(√s) as an :class:`EvenFunction` of s = θ² (n ≥ 2)."""
    if n < 2:
        raise ValueError("tan_over_sin needs n ≥ 2 (for n = 1 use the Gibbs form q/w)")
    tan = _tan_coefficients(2 * _TERMS + 2)
    num = [tan[2 * j + 1] / Fraction(n) ** (2 * j + 1) for j in range(_TERMS)]
    den = [Fraction((-1) ** j, _factorial(2 * j + 1)) for j in range(_TERMS)]
    coefficients = [float(c) for c in _series_divide(num, den, _TERMS)]

    def closed(s):
        t = np.sqrt(s)
        return np.tan(t / n) / np.sin(t)

    def closed_derivative(s):
        t = np.sqrt(s)
        sn = np.sin(t)
        c = np.cos(t / n)
        dt = 1.0 / (n * c * c * sn) - np.tan(t / n) * np.cos(t) / (sn * sn)
        return dt / (2.0 * t)

    return EvenFunction(
        f"tan_over_sin_{n}",
        coefficients,
        closed,
        closed_derivative,
        f"tan(θ/{n})/sin θ as a function of s = θ² (1/{n} at s = 0).",
        series_below=1.0,
    )


def _factorial(k: int) -> int:
    out = 1
    for i in range(2, k + 1):
        out *= i
    return out
