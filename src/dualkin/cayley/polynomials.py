"""The polynomials p_n, q_n of Theorem 13 / Lemma 2, evaluated on Y = **v**·**v**.

p_n(X) = Re (1 + iX)ⁿ and q_n(X) = Im (1 + iX)ⁿ / X (Eq. 51–52) are polynomials in
X² = Y. The recursion is p_{n+1} = p_n − Y q_n, q_{n+1} = p_n + q_n, from p_1 = q_1 = 1
(Lemma 2 *corrected*: the paper prints q_{n+1} = q_n + q_n; docs/errata.md (formulas wrong as printed)).

For large n or large |v| the raw polynomials overflow (docs/maths.md §3.7), so poses use the
normalised pair p̃_n = p_n/N^{n/2}, q̃_n = q_n/N^{n/2} with N = 1 + Y: each step of the
recursion is then a rotation of (p̃, |v| q̃) by arctan|v| and stays bounded
(p̃² + Y q̃² = 1 exactly in exact arithmetic).

All functions take a :class:`~dualkin.algebra.DualNumber` (or a real array) Y and
return dual numbers of the same batch shape.
"""

from __future__ import annotations

import numpy as np

from ..algebra import DualNumber
from ..algebra.functions import sqrt
from ..algebra.number import as_dual_number

__all__ = ["check_order", "pq", "pq_normalized", "pq_normalized_power", "binomial_coefficients"]


def check_order(n, name: str = "n") -> int:
    """Return ``n`` as an int, or raise: the order must be an integer ≥ 1."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise TypeError(f"{name} must be an integer ≥ 1, got {n!r} ({type(n).__name__})")
    if n < 1:
        raise ValueError(f"{name} must be an integer ≥ 1, got {n}")
    return int(n)


def binomial_coefficients(n: int) -> tuple[list[int], list[int]]:
    """Coefficients (in powers of Y) of p_n and q_n from Eq. (51)–(52), exact integers."""
    from math import comb

    n = check_order(n)
    p = [(-1) ** k * comb(n, 2 * k) for k in range(n // 2 + 1)]
    q = [(-1) ** k * comb(n, 2 * k + 1) for k in range((n - 1) // 2 + 1)]
    return p, q


def pq(Y, n: int) -> tuple[DualNumber, DualNumber]:
    """(p_n(Y), q_n(Y)) by the corrected recursion (Lemma 2). Overflows for large n·|v|."""
    n = check_order(n)
    Y = as_dual_number(Y, "Y")
    one = DualNumber._new(np.ones_like(Y.real), np.zeros_like(Y.real))
    p, q = one, one
    for _ in range(n - 1):
        p, q = p - Y * q, p + q
    return p, q


def pq_normalized(Y, n: int) -> tuple[DualNumber, DualNumber]:
    """(p_n/N^{n/2}, q_n/N^{n/2}) with N = 1 + Y, by the normalised recursion (bounded)."""
    n = check_order(n)
    Y = as_dual_number(Y, "Y")
    inv_root = 1.0 / sqrt(1.0 + Y)
    p, q = inv_root, inv_root
    for _ in range(n - 1):
        p, q = (p - Y * q) * inv_root, (p + q) * inv_root
    return p, q


def pq_normalized_power(Y, n: int) -> tuple[DualNumber, DualNumber]:
    """(p_n/N^{n/2}, q_n/N^{n/2}) by binary powering: O(log n) products, bounded for any n.

    (p̃, |v| q̃) is the unit complex number ((1 + i|v|)/√N)ⁿ, so pairs multiply like complex
    numbers written in Y = |v|²: (p_a, q_a)·(p_b, q_b) = (p_a p_b − Y q_a q_b, p_a q_b + q_a p_b)
    (the doubling case is p_{2n} = p_n² − Y q_n², q_{2n} = 2 p_n q_n, docs/maths.md §1.5). Rounding
    grows like log₂ n instead of n, and nothing overflows (n = 1000, |v| = 10³ is fine).
    """
    n = check_order(n)
    Y = as_dual_number(Y, "Y")
    inv_root = 1.0 / sqrt(1.0 + Y)
    base_p, base_q = inv_root, inv_root
    p = q = None
    k = n
    while True:
        if k & 1:
            if p is None:
                p, q = base_p, base_q
            else:
                p, q = p * base_p - Y * (q * base_q), p * base_q + q * base_p
        k >>= 1
        if not k:
            return p, q
        base_p, base_q = base_p * base_p - Y * (base_q * base_q), 2.0 * (base_p * base_q)
