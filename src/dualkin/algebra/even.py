"""Even functions of an angle, evaluated on its square s = θ² (a real or dual number).

Formulas of the paper divide by |v| or |α| (Eq. 31, 82, 84, 88, 89), which is not
differentiable at Re = 0 (pure translations) and cancels catastrophically as the angle
goes to 0 (docs/maths.md §3.1–3.2). dualkin therefore writes every coefficient as an even,
analytic function f(s) of s = θ² = v·v and evaluates it

* by its Taylor series in s for |s| below the function's ``series_below`` (1 unless
  stated; term-by-term derivative for the dual part), and
* by the closed form otherwise, with safe dummy arguments in the branch not taken so
  that ``np.where`` never sees a warning or NaN.

The dual extension is f(s + εs⁰) = f(s) + ε s⁰ f'(s).

Each function below is an :class:`EvenFunction`; call it on a float array or on a
:class:`~dualkin.algebra.DualNumber`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction

import numpy as np

__all__ = [
    "EvenFunction",
    "SERIES_BELOW",
    "cos_sqrt",
    "sinc_sqrt",
    "one_minus_cos_over_s",
    "theta_minus_sin_over_theta3",
    "half_cot_coefficient",
    "arcsin_sqrt_over_sqrt",
]

#: default |s| below which the Taylor series is used (see module docstring).
SERIES_BELOW = 1.0

#: number of Taylor terms: the neglected term is below 1e-20 for |s| < 1 for every function here.
_TERMS = 18


class EvenFunction:
    """An analytic even function of θ, as a function f(s) of s = θ².

    Args:
        name: the function's name (for repr and errors).
        coefficients: Taylor coefficients a_k of f(s) = Σ a_k s^k.
        closed: f(s) for s ≥ ``series_below`` (real numpy function).
        closed_derivative: f'(s) = df/ds for s ≥ ``series_below``.
        doc: what the function is (becomes its docstring).
        series_below: |s| below which the series is used.
    """

    def __init__(
        self,
        name: str,
        coefficients: list[float],
        closed: Callable[[np.ndarray], np.ndarray],
        closed_derivative: Callable[[np.ndarray], np.ndarray],
        doc: str,
        series_below: float = SERIES_BELOW,
    ):
        self.__name__ = name
        self.series_below = series_below
        self.coefficients = np.asarray(coefficients, dtype=np.float64)
        self._closed = closed
        self._closed_derivative = closed_derivative
        self.__doc__ = doc

    def __repr__(self) -> str:
        return f"<even function {self.__name__}>"

    def _series(self, s: np.ndarray) -> np.ndarray:
        out = np.full_like(s, self.coefficients[-1])
        for c in self.coefficients[-2::-1]:
            out = out * s + c
        return out

    def _series_derivative(self, s: np.ndarray) -> np.ndarray:
        k = np.arange(1, len(self.coefficients))
        d = self.coefficients[1:] * k
        out = np.full_like(s, d[-1])
        for c in d[-2::-1]:
            out = out * s + c
        return out

    def value(self, s) -> np.ndarray:
        """f(s) on a real array ``s``."""
        s = np.asarray(s, dtype=np.float64)
        small = np.abs(s) < self.series_below
        if small.all():
            return self._series(s)
        safe_big = np.where(small, 2.0 * self.series_below, s)
        safe_small = np.where(small, s, 0.0)
        return np.where(small, self._series(safe_small), self._closed(safe_big))

    def derivative(self, s) -> np.ndarray:
        """f'(s) = df/ds on a real array ``s``."""
        s = np.asarray(s, dtype=np.float64)
        small = np.abs(s) < self.series_below
        if small.all():
            return self._series_derivative(s)
        safe_big = np.where(small, 2.0 * self.series_below, s)
        safe_small = np.where(small, s, 0.0)
        return np.where(
            small, self._series_derivative(safe_small), self._closed_derivative(safe_big)
        )

    def __call__(self, s):
        """f(s) for a float array, or f(s) + ε s⁰ f'(s) for a DualNumber."""
        from .number import DualNumber

        if isinstance(s, DualNumber):
            return DualNumber._new(self.value(s.real), s.dual * self.derivative(s.real))
        return self.value(s)


def _coeffs(term: Callable[[int], Fraction], terms: int = _TERMS) -> list[float]:
    return [float(term(k)) for k in range(terms)]


def _fact(n: int) -> int:
    return math.factorial(n)


def _bernoulli(n: int) -> Fraction:
    """Bernoulli numbers B_n (B_1 = -1/2) by the Akiyama–Tanigawa algorithm."""
    a = [Fraction(0)] * (n + 1)
    for m in range(n + 1):
        a[m] = Fraction(1, m + 1)
        for j in range(m, 0, -1):
            a[j - 1] = j * (a[j - 1] - a[j])
    return a[0] if n != 1 else Fraction(-1, 2)


def _sqrt(s):
    return np.sqrt(s)


cos_sqrt = EvenFunction(
    "cos_sqrt",
    _coeffs(lambda k: Fraction((-1) ** k, _fact(2 * k))),
    lambda s: np.cos(_sqrt(s)),
    lambda s: -np.sin(_sqrt(s)) / (2.0 * _sqrt(s)),
    "cos θ as a function of s = θ².",
)

sinc_sqrt = EvenFunction(
    "sinc_sqrt",
    _coeffs(lambda k: Fraction((-1) ** k, _fact(2 * k + 1))),
    lambda s: np.sin(_sqrt(s)) / _sqrt(s),
    lambda s: (np.cos(_sqrt(s)) - np.sin(_sqrt(s)) / _sqrt(s)) / (2.0 * s),
    "sin θ / θ as a function of s = θ² (1 at s = 0).",
)

one_minus_cos_over_s = EvenFunction(
    "one_minus_cos_over_s",
    _coeffs(lambda k: Fraction((-1) ** k, _fact(2 * k + 2))),
    lambda s: (1.0 - np.cos(_sqrt(s))) / s,
    lambda s: (np.sin(_sqrt(s)) / _sqrt(s) - 2.0 * (1.0 - np.cos(_sqrt(s))) / s) / (2.0 * s),
    "c₁ = (1 − cos θ)/θ² = ½ sinc²(θ/2) as a function of s = θ² (½ at s = 0); Eq. (82).",
)

theta_minus_sin_over_theta3 = EvenFunction(
    "theta_minus_sin_over_theta3",
    _coeffs(lambda k: Fraction((-1) ** k, _fact(2 * k + 3))),
    lambda s: (1.0 - np.sin(_sqrt(s)) / _sqrt(s)) / s,
    lambda s: (
        (np.sin(_sqrt(s)) / _sqrt(s) - np.cos(_sqrt(s))) / (2.0 * s * s)
        - 2.0 * (1.0 - np.sin(_sqrt(s)) / _sqrt(s)) / (2.0 * s * s)
    ),
    "c₂ = (θ − sin θ)/θ³ = (1 − sinc θ)/θ² as a function of s = θ² (1/6 at s = 0); Eq. (82).",
)


def _half_cot_closed(s):
    t = _sqrt(s)
    return (1.0 - 0.5 * t / np.tan(0.5 * t)) / s


def _half_cot_closed_derivative(s):
    # g(θ) = 1 − (θ/2)cot(θ/2); f = g/s; g'(θ) = −½cot(θ/2) + (θ/4)csc²(θ/2)
    t = _sqrt(s)
    half = 0.5 * t
    g = 1.0 - half / np.tan(half)
    dg_dtheta = -0.5 / np.tan(half) + 0.25 * t / np.sin(half) ** 2
    return (dg_dtheta / (2.0 * t)) / s - g / (s * s)


half_cot_coefficient = EvenFunction(
    "half_cot_coefficient",
    _coeffs(
        lambda k: (-1) ** k * _bernoulli(2 * k + 2) / _fact(2 * k + 2)
    ),
    _half_cot_closed,
    _half_cot_closed_derivative,
    "c₃ = (1 − (θ/2)cot(θ/2))/θ² as a function of s = θ² (1/12 at s = 0); Eq. (84)."
    " Singular at θ = 2π (s = 4π²).",
)


def _asin_closed(s):
    t = _sqrt(s)
    return np.arcsin(np.minimum(t, 1.0)) / t


def _asin_closed_derivative(s):
    t = _sqrt(s)
    return (1.0 / np.sqrt(np.maximum(1.0 - s, 1e-300)) - np.arcsin(np.minimum(t, 1.0)) / t) / (
        2.0 * s
    )


arcsin_sqrt_over_sqrt = EvenFunction(
    "arcsin_sqrt_over_sqrt",
    _coeffs(
        lambda k: Fraction(_fact(2 * k), 4**k * _fact(k) ** 2 * (2 * k + 1)), terms=40
    ),
    _asin_closed,
    _asin_closed_derivative,
    "arcsin(√s)/√s for 0 ≤ s < 1 (1 at s = 0); used by the dual-quaternion log.",
    series_below=0.25,
)
