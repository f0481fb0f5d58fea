"""Explicit Runge–Kutta steps on batched real state arrays ``(*batch, m)``.

* :data:`RK4`: the classical fourth-order method (fixed step);
* :data:`DOPRI5`: Dormand–Prince 5(4) (Hairer, Nørsett & Wanner, *Solving ODEs I*,
  §II.5): fifth-order solution, embedded fourth-order error estimate, used with the
  error control of :func:`error_norm` / :func:`next_step`.

The right-hand side ``f(t, y)`` takes a float time and a state array and returns an
array of the same shape. Nothing here knows about poses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Tableau", "RK4", "DOPRI5", "rk_step", "error_norm", "next_step"]


@dataclass(frozen=True)
class Tableau:
    """Butcher tableau: nodes ``c``, matrix ``a`` (rows), weights ``b``, embedded ``b_hat``."""

    name: str
    order: int
    c: tuple[float, ...]
    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    b_hat: tuple[float, ...] | None = None
    #: the last stage is f(t + h, y_new) (first same as last)
    fsal: bool = False

    @property
    def stages(self) -> int:
        return len(self.c)

    @property
    def adaptive(self) -> bool:
        return self.b_hat is not None


RK4 = Tableau(
    "rk4",
    4,
    (0.0, 0.5, 0.5, 1.0),
    ((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)),
    (1 / 6, 1 / 3, 1 / 3, 1 / 6),
)

DOPRI5 = Tableau(
    "dopri5",
    5,
    (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0),
    (
        (),
        (1 / 5,),
        (3 / 40, 9 / 40),
        (44 / 45, -56 / 15, 32 / 9),
        (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
        (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
        (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84),
    ),
    (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0),
    (5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40),
    fsal=True,
)


def rk_step(f, t: float, y: np.ndarray, h: float, tableau: Tableau, k1=None):
    """One explicit RK step from (t, y) with step h.

    Returns:
        (y_new, error, k_last): ``error`` = h Σ (b − b̂)_i k_i (``None`` without an
        embedded pair); ``k_last`` = the last stage (f(t + h, y_new) for FSAL tableaux).
    """
    ks = [f(t, y) if k1 is None else k1]
    for i in range(1, tableau.stages):
        yi = y
        for j, aij in enumerate(tableau.a[i]):
            if aij:
                yi = yi + (h * aij) * ks[j]
        ks.append(f(t + tableau.c[i] * h, yi))
    if tableau.fsal:
        y_new = yi  # the last row of a equals b
    else:
        y_new = y
        for bi, k in zip(tableau.b, ks):
            if bi:
                y_new = y_new + (h * bi) * k
    err = None
    if tableau.b_hat is not None:
        err = np.zeros_like(y)
        for bi, bh, k in zip(tableau.b, tableau.b_hat, ks):
            if bi != bh:
                err = err + (h * (bi - bh)) * k
    return y_new, err, ks[-1]


def error_norm(err: np.ndarray, y: np.ndarray, y_new: np.ndarray, rtol: float, atol: float):
    """Per batch element RMS of err/(atol + rtol·max(|y|, |y_new|)); shape ``batch``."""
    scale = atol + rtol * np.maximum(np.abs(y), np.abs(y_new))
    return np.sqrt(np.mean((err / scale) ** 2, axis=-1))


def next_step(h: float, norm: float, order: int, accepted: bool) -> float:
    """Standard step-size update h·clip(0.9·norm^(−1/order), 0.2, 5); the factor is capped at 1
    when ``accepted`` is False (after or at a rejection)."""
    if norm == 0.0:
        factor = 5.0
    else:
        factor = 0.9 * norm ** (-1.0 / order)
    factor = min(5.0, max(0.2, factor))
    if not accepted:
        factor = min(factor, 1.0)
    return h * factor
