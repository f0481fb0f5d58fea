"""Dual numbers a = a + εa⁰ (ε² = 0), batched; paper §2.1, Eq. (1)–(2)."""

from __future__ import annotations

import numbers

import numpy as np

from .base import DualBase

__all__ = ["DualNumber", "as_dual_number", "require_invertible"]


def require_invertible(real: np.ndarray, what: str) -> None:
    """Raise ``ZeroDivisionError`` when some real part is 0 (a zero divisor, paper §2.1)."""
    zero = real == 0
    if np.any(zero):
        where = tuple(np.argwhere(np.atleast_1d(zero))[0].tolist()) if np.ndim(real) else ()
        raise ZeroDivisionError(
            f"{what}: the dual number has real part 0 (a zero divisor, no inverse)"
            + (f" at batch index {where}" if where else "")
        )


class DualNumber(DualBase):
    """A batch of dual numbers a + εa⁰.

    ``real`` and ``dual`` have shape ``batch``. Arithmetic ``+ − × ÷ **`` works with dual
    numbers, Python scalars and numpy arrays (taken as real numbers, dual part 0),
    broadcasting over the batch. Comparisons ``< <= > >=`` compare real parts and return
    boolean arrays. Functions extend by f(a + εa⁰) = f(a) + εa⁰f′(a) (Eq. 2): see
    :mod:`dualkin.algebra.functions`.
    """

    __slots__ = ()
    component_shape = ()

    # --- construction -----------------------------------------------------------
    @classmethod
    def constant(cls, value) -> DualNumber:
        """A dual number with dual part 0."""
        r = np.asarray(value, dtype=np.float64)
        return cls(r, np.zeros_like(r))

    @classmethod
    def variable(cls, value) -> DualNumber:
        """a + ε·1: the seed of forward-mode differentiation."""
        r = np.asarray(value, dtype=np.float64)
        return cls(r, np.ones_like(r))

    # --- arithmetic --------------------------------------------------------------
    def __neg__(self) -> DualNumber:
        return DualNumber._new(-self.real, -self.dual)

    def __pos__(self) -> DualNumber:
        return self

    def __add__(self, other):
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return DualNumber._new(self.real + o.real, self.dual + o.dual)

    __radd__ = __add__

    def __sub__(self, other):
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return DualNumber._new(self.real - o.real, self.dual - o.dual)

    def __rsub__(self, other):
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return DualNumber._new(o.real - self.real, o.dual - self.dual)

    def __mul__(self, other):
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return DualNumber._new(self.real * o.real, self.real * o.dual + self.dual * o.real)

    __rmul__ = __mul__

    def __truediv__(self, other):
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return self * o.inverse()

    def __rtruediv__(self, other):
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return o * self.inverse()

    def inverse(self) -> DualNumber:
        """1/a = 1/a − εa⁰/a²; ``ZeroDivisionError`` where Re a = 0."""
        require_invertible(self.real, "DualNumber.inverse")
        inv = 1.0 / self.real
        return DualNumber._new(inv, -self.dual * inv * inv)

    def __pow__(self, exponent):
        """a**p for a real (or integer) exponent p: aᵖ + ε p aᵖ⁻¹ a⁰.

        Integer p ≥ 0 works for every a (with a⁰ = 1 for p = 0); a negative integer p
        needs Re a ≠ 0; a non-integer p needs Re a > 0.
        """
        if isinstance(exponent, DualNumber):
            raise TypeError("dual exponents are not supported; use exp(p * log(a))")
        p = np.asarray(exponent, dtype=np.float64)
        is_int = bool(np.all(p == np.round(p)))
        if is_int and np.all(p >= 0):
            pm1 = np.where(p == 0, 0.0, p - 1.0)
            real = self.real**p
            dual = np.where(p == 0, 0.0, p * self.real**pm1 * self.dual)
            return DualNumber._new(real, dual)
        if is_int:
            require_invertible(self.real, "DualNumber ** negative integer")
        elif np.any(self.real <= 0):
            raise ValueError(
                f"DualNumber ** {exponent!r}: a non-integer power needs a positive real part"
            )
        real = self.real**p
        return DualNumber._new(real, p * real / self.real * self.dual)

    def __rpow__(self, base):
        raise TypeError("dual exponents are not supported; use exp(p * log(a))")

    def __abs__(self) -> DualNumber:
        """|a| = |a| + ε sgn(a) a⁰ (paper §2.1)."""
        return DualNumber._new(np.abs(self.real), np.sign(self.real) * self.dual)

    # --- comparisons of real parts -----------------------------------------------------
    def __lt__(self, other):
        return self.real < _real_of(other)

    def __le__(self, other):
        return self.real <= _real_of(other)

    def __gt__(self, other):
        return self.real > _real_of(other)

    def __ge__(self, other):
        return self.real >= _real_of(other)

    def __float__(self) -> float:
        if self.real.ndim:
            raise TypeError("float() of a batched DualNumber")
        return float(self.real)

    def is_zero_divisor(self) -> np.ndarray:
        """Re a = 0 (paper §2.1: every dual number is invertible or a zero divisor)."""
        return self.real == 0


def _real_of(x):
    return x.real if isinstance(x, DualNumber) else np.asarray(x, dtype=np.float64)


def _coerce(x) -> DualNumber | None:
    if isinstance(x, DualNumber):
        return x
    if isinstance(x, (numbers.Real, np.ndarray, np.generic)) and not isinstance(x, bool):
        r = np.asarray(x, dtype=np.float64)
        return DualNumber._new(r, np.zeros_like(r))
    if isinstance(x, bool):
        return None
    return None


def as_dual_number(x, name: str = "value") -> DualNumber:
    """A DualNumber from a DualNumber, a scalar or an array (dual part 0)."""
    if isinstance(x, DualNumber):
        return x
    d = _coerce(x)
    if d is None:
        raise TypeError(f"{name} must be a DualNumber, a real number or an array, got {type(x)!r}")
    return DualNumber(d.real, d.dual)
