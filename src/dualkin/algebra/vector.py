"""Dual vectors a = a + εa⁰ ∈ V₃, batched; paper §2.2, Eq. (3)–(6).

A dual vector is also a line in Plücker form: a unit dual vector u + εu⁰ is the line
with direction u and moment u⁰ = r × u (r any point on the line), and a twist
ω + εv (angular + ε·linear, docs/design.md conventions).
"""

from __future__ import annotations

import numbers

import numpy as np

from .._validation import as_float_array
from .base import DualBase
from .number import DualNumber, require_invertible

__all__ = ["DualVector", "scalar_parts"]


def scalar_parts(x):
    """(real, dual) arrays of a scalar factor, each with a trailing axis for broadcasting.

    Accepts a DualNumber, a Python real or a numpy array of batch shape. Returns None for
    anything else (so operators can return NotImplemented).
    """
    if isinstance(x, DualNumber):
        return x.real[..., None], x.dual[..., None]
    if isinstance(x, (numbers.Real, np.ndarray, np.generic)) and not isinstance(x, bool):
        r = np.asarray(x, dtype=np.float64)[..., None]
        return r, None
    return None


def _cross(a, b):
    return np.cross(a, b)


def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)


class DualVector(DualBase):
    """A batch of dual vectors a + εa⁰; ``real`` and ``dual`` have shape ``(*batch, 3)``.

    Operators: ``+``/``−`` with dual vectors; ``*`` and ``/`` with dual numbers, Python
    reals or numpy arrays of batch shape (scalar factors); ``~a`` is the skew tensor ã
    (Eq. 10). ``a.dot(b)``, ``a.cross(b)``, ``a.triple(b, c)`` are the three products of
    §2.2; ``magnitude()`` is Eq. (4) and ``unit()`` Eq. (5)–(6).

    As a twist the convention is ω + εv (angular real part, linear dual part), so a
    Pinocchio ``Motion.vector`` ``[v, ω]`` maps to ``DualVector(ω, v)``.
    """

    __slots__ = ()
    component_shape = (3,)

    @classmethod
    def zeros(cls, batch_shape=()) -> DualVector:
        z = np.zeros(tuple(batch_shape) + (3,))
        return cls._new(z, z.copy())

    # --- arithmetic ------------------------------------------------------------------
    def __neg__(self) -> DualVector:
        return DualVector._new(-self.real, -self.dual)

    def __pos__(self) -> DualVector:
        return self

    def __add__(self, other):
        if not isinstance(other, DualVector):
            return NotImplemented
        return DualVector._new(self.real + other.real, self.dual + other.dual)

    def __sub__(self, other):
        if not isinstance(other, DualVector):
            return NotImplemented
        return DualVector._new(self.real - other.real, self.dual - other.dual)

    def __mul__(self, other):
        parts = scalar_parts(other)
        if parts is None:
            return NotImplemented
        r, d = parts
        if d is None:
            return DualVector._new(self.real * r, self.dual * r)
        return DualVector._new(self.real * r, self.real * d + self.dual * r)

    __rmul__ = __mul__

    def __truediv__(self, other):
        if isinstance(other, DualNumber):
            return self * other.inverse()
        parts = scalar_parts(other)
        if parts is None:
            return NotImplemented
        require_invertible(parts[0], "DualVector / number")
        return DualVector._new(self.real / parts[0], self.dual / parts[0])

    def __invert__(self):
        """ã, the skew-symmetric dual tensor with ã b = a × b (Eq. 10)."""
        from .tensor import DualTensor

        return DualTensor._new(_skew(self.real), _skew(self.dual))

    def skew(self):
        """Same as ``~self`` (Eq. 10)."""
        return ~self

    # --- products ----------------------------------------------------------------------
    def dot(self, other: DualVector) -> DualNumber:
        """a·b = a·b + ε(a·b⁰ + a⁰·b)."""
        _check_vector(other, "other")
        return DualNumber._new(
            _dot(self.real, other.real), _dot(self.real, other.dual) + _dot(self.dual, other.real)
        )

    def cross(self, other: DualVector) -> DualVector:
        """a × b = a × b + ε(a × b⁰ + a⁰ × b)."""
        _check_vector(other, "other")
        return DualVector._new(
            _cross(self.real, other.real),
            _cross(self.real, other.dual) + _cross(self.dual, other.real),
        )

    def triple(self, b: DualVector, c: DualVector) -> DualNumber:
        """⟨a, b, c⟩ = a·(b × c)."""
        return self.dot(b.cross(c))

    def outer(self, other: DualVector):
        """Dyadic product a ⊗ b, with (a ⊗ b)v = (v·b)a (Eq. 12)."""
        from .tensor import DualTensor

        _check_vector(other, "other")
        o = lambda x, y: x[..., :, None] * y[..., None, :]  # noqa: E731
        return DualTensor._new(
            o(self.real, other.real), o(self.real, other.dual) + o(self.dual, other.real)
        )

    def squared_norm(self) -> DualNumber:
        """a·a: a dual number, smooth everywhere (use it instead of |a| in formulas)."""
        return self.dot(self)

    # --- magnitude and unit decomposition -------------------------------------------------
    def magnitude(self) -> DualNumber:
        """|a| of Eq. (4): ‖a‖ + ε a⁰·a/‖a‖ for Re a ≠ 0, and ε‖a⁰‖ for Re a = 0.

        The Re a = 0 value is the paper's convention: any εc satisfies |a|² = a·a there
        (docs/maths.md §3.8).
        """
        n = np.linalg.norm(self.real, axis=-1)
        zero = n == 0
        safe = np.where(zero, 1.0, n)
        dual = np.where(zero, np.linalg.norm(self.dual, axis=-1), _dot(self.real, self.dual) / safe)
        return DualNumber._new(n, dual)

    def unit(self) -> tuple[DualNumber, DualVector]:
        """(α, u_a) with a = α u_a (Proposition 1, Eq. 5–6).

        For Re a ≠ 0: u_a = a/‖a‖ + ε a × (a⁰ × a)/‖a‖³ and α = |a| (Eq. 4). For a pure dual
        vector (Re a = 0, a⁰ ≠ 0) the direction is a⁰/‖a⁰‖ and the free dual part
        ε w × a⁰/‖a⁰‖ of Eq. (6) is taken with w = 0, so u_a = a⁰/‖a⁰‖ and α = ε‖a⁰‖.
        ``ValueError`` for a = 0, which has no direction.
        """
        n = np.linalg.norm(self.real, axis=-1)
        zero = n == 0
        nd = np.linalg.norm(self.dual, axis=-1)
        if np.any(zero & (nd == 0)):
            raise ValueError("DualVector.unit: the zero dual vector has no direction")
        safe = np.where(zero, 1.0, n)[..., None]
        u_real = np.where(
            zero[..., None], self.dual / np.where(zero, nd, 1.0)[..., None], self.real / safe
        )
        u_dual = np.where(
            zero[..., None], 0.0, _cross(self.real, _cross(self.dual, self.real)) / safe**3
        )
        return self.magnitude(), DualVector._new(u_real, u_dual)

    def is_unit(self, tol: float = 1e-12) -> np.ndarray:
        """a·a = 1 (real part 1, dual part 0) within ``tol``; boolean array of batch shape."""
        s = self.squared_norm()
        return (np.abs(s.real - 1.0) <= tol) & (np.abs(s.dual) <= tol)

    # --- Plücker lines -----------------------------------------------------------------
    @classmethod
    def line_through(cls, point, direction) -> DualVector:
        """The unit line through ``point`` with ``direction``: û + ε r × û.

        Args:
            point: ``(*batch, 3)`` a point r on the line.
            direction: ``(*batch, 3)`` non-zero direction (normalised here).
        """
        p = as_float_array(point, "point", (3,))
        d = as_float_array(direction, "direction", (3,))
        n = np.linalg.norm(d, axis=-1, keepdims=True)
        if np.any(n == 0):
            raise ValueError("line_through: direction must be non-zero")
        u = d / n
        u, p = np.broadcast_arrays(u, p)
        return cls._new(np.array(u), _cross(p, u))

    def direction(self) -> np.ndarray:
        """Unit direction û = a/‖a‖ of the line of a, ``(*batch, 3)`` (needs Re a ≠ 0)."""
        n = np.linalg.norm(self.real, axis=-1, keepdims=True)
        if np.any(n == 0):
            raise ValueError("direction: Re a = 0 (a pure dual vector is a line at infinity)")
        return self.real / n

    def moment(self) -> np.ndarray:
        """Moment m = r × û of the line of a, ``(*batch, 3)``: Du(u_a)."""
        return self.unit()[1].dual

    def foot_point(self) -> np.ndarray:
        """The point of the line nearest the origin, a × a⁰/‖a‖² (§2.2), ``(*batch, 3)``."""
        n2 = _dot(self.real, self.real)[..., None]
        if np.any(n2 == 0):
            raise ValueError("foot_point: Re a = 0 (a pure dual vector has no finite line)")
        return _cross(self.real, self.dual) / n2


def _skew(w: np.ndarray) -> np.ndarray:
    out = np.zeros(w.shape + (3,))
    x, y, z = w[..., 0], w[..., 1], w[..., 2]
    out[..., 0, 1] = -z
    out[..., 0, 2] = y
    out[..., 1, 0] = z
    out[..., 1, 2] = -x
    out[..., 2, 0] = -y
    out[..., 2, 1] = x
    return out


def _check_vector(x, name):
    if not isinstance(x, DualVector):
        raise TypeError(f"{name} must be a DualVector, got {type(x).__name__}")
