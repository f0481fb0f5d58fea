"""The polynomials of the Cayley-n tangent operators, evaluated without overflow.

Theorem 20 (Eq. 88/89) divides by |**v**|², which is a zero divisor at pure translations
(Re **v** = 0) and cancels catastrophically as **v** → 0 (docs/maths.md §3.1, §3.3). With
Y = **v**·**v** (a dual number) and N = 1 + Y the two quotients are *polynomials*:

* r_n(Y) = (n N^{n−1} − p_n q_n) / Y   (the **v**⊗**v** coefficient of dcay_n, Eq. 88),
* s_n(Y) = (N q_n − n p_n) / Y         (the **v**⊗**v** coefficient of dcay_n⁻¹, Eq. 89),

with p_n, q_n of Theorem 13 (corrected Lemma 2). Their exact integer coefficients are
computed here once per n (:func:`tangent_coefficients`). :func:`cayley_scalars` evaluates
the four normalised scalars P = p_n/N^{n/2}, Q = q_n/N^{n/2}, r_n/Nⁿ and s_n/N^{n/2} that the
operators need as dual functions of Y — bounded for every n and |**v**| (no overflow,
docs/maths.md §3.7), exact at Y = 0, at a cost independent of n.
"""

from __future__ import annotations

from functools import lru_cache
from math import comb

import numpy as np

from ..algebra import DualNumber
from ..cayley.polynomials import binomial_coefficients, check_order

__all__ = [
    "tangent_coefficients",
    "cayley_scalars",
    "scalar_arrays",
    "TangentCoefficients",
    "poly_below",
]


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


# --- the four scalar functions of dcay_n / dcay_n⁻¹, at constant cost in n ---------------------
def poly_below(n: int) -> float:
    """Y below which r and s are evaluated from their exact polynomials (above: the quotients).

    min(0.1, 1/n): the quotients lose ≈ n·ε/Y, the polynomials' terms grow like (nY)^k.
    """
    return min(0.1, 1.0 / n)


def _horner(coefficients, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(P(y), P'(y)) by Horner's rule, coefficients in ascending powers."""
    value = np.full_like(y, float(coefficients[-1]))
    slope = np.zeros_like(y)
    for c in coefficients[-2::-1]:
        slope = slope * y + value
        value = value * y + float(c)
    return value, slope


def _over_power(coefficients, y, m):
    """(S(y)/N^m, d/dy[S(y)/N^m]) for small y ≥ 0 (N = 1 + y)."""
    s, ds = _horner(coefficients, y)
    N = 1.0 + y
    inv = N**-m
    return s * inv, (ds - m * s / N) * inv


def scalar_arrays(
    y: np.ndarray, n: int, *, r: bool = True, s: bool = True, phi: np.ndarray | None = None
) -> dict:
    """Real arrays of :func:`cayley_scalars` and their Y-derivatives, at real y = Re Y ≥ 0.

    Keys ``P, dP, Q, dQ`` always, ``s, ds`` if ``s`` and ``r, dr`` if ``r`` (d· = d/dY);
    ``phi`` = arctan √y may be passed when already known.
    """
    x = np.sqrt(np.maximum(y, 0.0))
    if phi is None:
        phi = np.arctan(x)
    positive = x > 0
    P = np.cos(n * phi)
    Q = np.where(positive, np.sin(n * phi) / np.where(positive, x, 1.0), float(n))
    N = 1.0 + y
    dP = -n * Q / (2.0 * N)
    out = {"P": P, "dP": dP, "Q": Q}
    small = y < poly_below(n)
    c = tangent_coefficients(n)
    all_small = bool(small.all())
    any_small = all_small or bool(small.any())
    ys = y if not any_small else np.where(small, 1.0, y)  # safe divisors of the quotients
    yt = np.where(small, y, 0.0) if any_small and not all_small else y
    # s is needed for dQ = −s/(2N) in every case
    if all_small:
        sv, ds = _over_power(c.s, y, 0.5 * n)
    else:
        sv = (N * Q - n * P) / ys
        ds = (Q - 0.5 * sv - n * dP - sv) / ys  # N·dQ = −s/2
        if any_small:
            s2, ds2 = _over_power(c.s, yt, 0.5 * n)
            sv, ds = np.where(small, s2, sv), np.where(small, ds2, ds)
    dQ = -sv / (2.0 * N)
    out["dQ"] = dQ
    if s:
        out["s"], out["ds"] = sv, ds
    if r:
        if all_small:
            rv, dr = _over_power(c.r, y, n)
        else:
            rv = (n / N - P * Q) / ys
            dr = (-n / (N * N) - dP * Q - P * dQ - rv) / ys
            if any_small:
                r2, dr2 = _over_power(c.r, yt, n)
                rv, dr = np.where(small, r2, rv), np.where(small, dr2, dr)
        out["r"], out["dr"] = rv, dr
    return out


def cayley_scalars(Y: DualNumber, n: int) -> dict[str, DualNumber]:
    """The normalised scalars of Theorem 20 as dual functions of Y = **v**·**v**, N = 1 + Y:

    * P = p_n/N^{n/2} = cos nφ and Q = q_n/N^{n/2} = sin(nφ)/|v| (φ = arctan|v|): the unit
      dual quaternion cay_{n/2}(**v**) is P + Q**v** (Eq. 50);
    * r = r_n/Nⁿ = (n/N − PQ)/Y, the **v**⊗**v** coefficient of dcay_n is 2r (Eq. 88);
    * s = s_n/N^{n/2} = (NQ − nP)/Y, that of dcay_n⁻¹ is s/(2nQ) (Eq. 89).

    Real parts: P = cos nφ and Q = sin(nφ)/x (Q = n at x = 0; x = |Re v|), bounded and
    accurate for any n. Derivatives from the exact identities P′ = −nQ/(2N), Q′ = −s/(2N) and
    the quotient rule; r, s and their derivatives from the exact integer polynomials r_n, s_n
    for Y < :func:`poly_below` (where the quotients cancel) and from the quotients above. The
    cost does not grow with n. Needs Re Y ≥ 0.
    """
    n = check_order(n)
    y = np.asarray(Y.real, dtype=np.float64)
    yd = Y.dual
    a = scalar_arrays(y, n)
    return {k: DualNumber._new(a[k], yd * a["d" + k]) for k in ("P", "Q", "r", "s")}
