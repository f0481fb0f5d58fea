"""The polynomials of the Cayley-n tangent operators, evaluated without overflow.

Theorem 20 (Eq. 88/89) divides by |**v**|², which is a zero divisor at pure translations
(Re **v** = 0) and cancels catastrophically as **v** → 0 (MATH.md §3.1, §3.3). With
Y = **v**·**v** (a dual number) and N = 1 + Y the two quotients are *polynomials*:

* r_n(Y) = (n N^{n−1} − p_n q_n) / Y   (the **v**⊗**v** coefficient of dcay_n, Eq. 88),
* s_n(Y) = (N q_n − n p_n) / Y         (the **v**⊗**v** coefficient of dcay_n⁻¹, Eq. 89),

with p_n, q_n of Theorem 13 (corrected Lemma 2). Their exact integer coefficients are
computed here once per n (:func:`tangent_coefficients`), and every coefficient of the
tangent operators is evaluated as P(Y)/N^m by :func:`poly_over_power`, which writes
P(Y)/N^m = Σ c_k t^k u^{m−k} with u = 1/N ∈ (0, 1] and t = Y/N ∈ [0, 1): every term is
bounded by |c_k|, so nothing overflows for large n or |**v**| (MATH.md §3.7).
"""

from __future__ import annotations

from functools import lru_cache
from math import comb

import numpy as np

from ..algebra import DualNumber
from ..cayley.polynomials import binomial_coefficients, check_order

__all__ = ["tangent_coefficients", "poly_over_power", "TangentCoefficients"]


def _mul(a: list[int], b: list[int]) -> list[int]:
    out = [0] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] += x * y
    return out


def _sub(a: list[int], b: list[int]) -> list[int]:
    k = max(len(a), len(b))
    a = a + [0] * (k - len(a))
    b = b + [0] * (k - len(b))
    return [x - y for x, y in zip(a, b)]


def _trim(a: list[int]) -> list[int]:
    while len(a) > 1 and a[-1] == 0:
        a = a[:-1]
    return a


def _divide_by_y(a: list[int], what: str) -> list[int]:
    if a[0] != 0:  # pragma: no cover - an identity of Theorem 13
        raise ArithmeticError(f"{what} is not divisible by Y (constant term {a[0]})")
    return _trim(a[1:]) if len(a) > 1 else [0]


class TangentCoefficients:
    """Exact integer coefficients (ascending powers of Y) of the Cayley-n polynomials.

    Attributes:
        n: the order.
        p, q: p_n and q_n (Eq. 51–52).
        q2n: q_{2n} = 2 p_n q_n, the I coefficient numerator of dcay_n (Eq. 88).
        q_squared: q_n², the ṽ coefficient numerator of dcay_n is 2 q_n².
        r: r_n = (n Nⁿ⁻¹ − p_n q_n)/Y, the **v**⊗**v** numerator of dcay_n is 2 r_n.
        s: s_n = (N q_n − n p_n)/Y, the **v**⊗**v** coefficient of dcay_n⁻¹ is s_n/(2n q_n).
    """

    def __init__(self, n: int):
        self.n = n
        p, q = binomial_coefficients(n)
        self.p, self.q = p, q
        pq = _mul(p, q)
        self.q2n = _trim([2 * c for c in pq])
        self.q_squared = _trim(_mul(q, q))
        n_pow = [n * comb(n - 1, k) for k in range(n)]  # n N^{n-1}
        self.r = _divide_by_y(_trim(_sub(n_pow, pq)), f"n N^(n-1) - p_n q_n (n = {n})")
        self.s = _divide_by_y(
            _trim(_sub(_mul([1, 1], q), [n * c for c in p])), f"N q_n - n p_n (n = {n})"
        )

    def __repr__(self) -> str:
        return f"TangentCoefficients(n={self.n}, r={self.r}, s={self.s})"


@lru_cache(maxsize=128)
def tangent_coefficients(n: int) -> TangentCoefficients:
    """The exact polynomials of dcay_n and dcay_n⁻¹ for order ``n`` (cached)."""
    return TangentCoefficients(check_order(n))


def poly_over_power(coefficients, Y: DualNumber, power: float) -> DualNumber:
    """P(Y) / N^power with N = 1 + Y, for P = Σ c_k Y^k of degree ≤ ``power``.

    Evaluated as Σ c_k t^k u^{power−k} with u = 1/N and t = Y/N = 1 − u (dual numbers),
    so every term is bounded by |c_k| for Re Y ≥ 0: no overflow for large n or large Y.

    Args:
        coefficients: integer or float coefficients in ascending powers of Y.
        Y: the dual number **v**·**v**, batch shape ``B`` (Re Y ≥ 0).
        power: the (integer or half-integer) power m of N; must be ≥ deg P.

    Returns:
        DualNumber of batch shape ``B``.
    """
    d = len(coefficients) - 1
    if d > power:  # pragma: no cover - internal use only
        raise ValueError(f"poly_over_power: degree {d} exceeds the power {power}")
    u = 1.0 / (1.0 + Y)
    t = Y * u
    zero = np.zeros_like(Y.real)
    total = DualNumber._new(zero, zero.copy())
    t_k = None  # t**k, None for k = 0
    for k, c in enumerate(coefficients):
        if k:
            t_k = t if k == 1 else t_k * t
        if c == 0:
            continue
        term = u ** (d - k) if d > k else None
        if t_k is not None:
            term = t_k if term is None else term * t_k
        if term is None:
            total = total + float(c)
        else:
            total = total + term * float(c)
    return total if power == d else total * u ** (power - d)
