"""Dual quaternions q̂ = r + εs, batched; paper §4, Eq. (20)–(23).

Conventions (docs/design.md): components (w, x, y, z); Hamilton product; active rotation.
The unit dual quaternion of a pose (R, p) is q̂ = r + ε½ p r (Theorem 5 with ρ = p, the
spatial-frame translation), so Δ(q̂) = (I + εp̃)Q (Eq. 24, Theorem 2).
"""

from __future__ import annotations

import numpy as np

from .._validation import as_float_array, shape_text
from ..algebra import DualNumber, DualVector
from ..algebra.base import DualBase
from ..algebra.even import arcsin_sqrt_over_sqrt, cos_sqrt, sinc_sqrt
from ..algebra.number import require_invertible
from . import real as rq

__all__ = ["DualQuaternion", "sclerp", "UNIT_TOLERANCE"]

#: default tolerance of :meth:`DualQuaternion.is_unit` and of the pose checks.
UNIT_TOLERANCE = 1e-9

_CONJ = np.array([1.0, -1.0, -1.0, -1.0])


class DualQuaternion(DualBase):
    """A batch of dual quaternions q̂ = r + εs; ``real`` = r and ``dual`` = s, ``(*batch, 4)``.

    Components are (w, x, y, z) (Pinocchio/Eigen's (x, y, z, w) is converted only in
    ``dualkin.bridge``). ``q1 * q2`` and ``q1 @ q2`` are the product (Eq. 21); ``*`` also
    scales by a dual number or a real. A pose (R, p) is the unit dual quaternion
    q̂ = r + ε½ p r, acting on points as x ↦ R x + p and on lines/twists as
    l ↦ q̂ l q̂* = Δ(q̂) l.
    """

    __slots__ = ()
    component_shape = (4,)

    # --- construction ---------------------------------------------------------------------
    @classmethod
    def identity(cls, batch_shape=()) -> DualQuaternion:
        real = np.zeros(tuple(batch_shape) + (4,))
        real[..., 0] = 1.0
        return cls._new(real, np.zeros_like(real))

    @classmethod
    def from_parts(cls, scalar, vector: DualVector) -> DualQuaternion:
        """q̂ = (q, **q**) from a dual scalar and a dual vector (Eq. 20)."""
        if not isinstance(vector, DualVector):
            raise TypeError(f"vector must be a DualVector, got {type(vector).__name__}")
        if not isinstance(scalar, DualNumber):
            scalar = DualNumber.constant(scalar)
        sr, vr = np.broadcast_arrays(scalar.real[..., None], vector.real)
        sd, vd = np.broadcast_arrays(scalar.dual[..., None], vector.dual)
        return cls._new(
            np.concatenate([sr[..., :1], vr], -1), np.concatenate([sd[..., :1], vd], -1)
        )

    @classmethod
    def from_vector(cls, vector: DualVector) -> DualQuaternion:
        """The pure dual quaternion (0, **v**)."""
        return cls.from_parts(DualNumber.constant(np.zeros(vector.batch_shape)), vector)

    @classmethod
    def from_rotation_translation(cls, rotation, translation) -> DualQuaternion:
        """q̂ = r + ε½ p r from a unit quaternion r ``(…, 4)`` (w, x, y, z) and p ``(…, 3)``.

        ``rotation`` may also be a rotation matrix ``(…, 3, 3)``. Non-unit quaternions and
        non-orthogonal matrices are rejected (``ValueError`` with the size of the defect).
        """
        rot = np.asarray(rotation, dtype=np.float64)
        if rot.shape[-2:] == (3, 3):
            rot = as_float_array(rot, "rotation", (3, 3))
            _require_rotation_matrix(rot, "rotation")
            r = rq.from_rotation_matrix(rot)
        else:
            r = as_float_array(rot, "rotation", (4,))
            defect = np.abs(np.einsum("...i,...i->...", r, r) - 1.0)
            if np.any(defect > UNIT_TOLERANCE):
                raise ValueError(
                    f"rotation must be a unit quaternion (w, x, y, z): |r|² − 1 = "
                    f"{float(np.max(defect)):.3g}; normalise it first"
                )
        p = as_float_array(translation, "translation", (3,))
        p4 = np.concatenate([np.zeros(p.shape[:-1] + (1,)), p], -1)
        r, p4 = np.broadcast_arrays(r, p4)
        return cls._new(np.array(r), 0.5 * rq.hamilton(p4, r))

    @classmethod
    def from_matrix(cls, T, name: str = "T") -> DualQuaternion:
        """From homogeneous matrices ``(…, 4, 4)`` [[R, p], [0, 1]] (R checked orthogonal)."""
        T = as_float_array(T, name, (4, 4))
        _require_homogeneous(T, name)
        return cls.from_rotation_translation(T[..., :3, :3], T[..., :3, 3])

    # --- parts ----------------------------------------------------------------------------
    @property
    def scalar(self) -> DualNumber:
        """The dual scalar part q = w + εw⁰."""
        return DualNumber._new(self.real[..., 0], self.dual[..., 0])

    @property
    def vector(self) -> DualVector:
        """The dual vector part **q** (components x, y, z)."""
        return DualVector._new(self.real[..., 1:], self.dual[..., 1:])

    def rotation(self) -> np.ndarray:
        """The real part r ``(…, 4)``: the rotation's unit quaternion (for a unit q̂)."""
        return self.real

    def rotation_matrix(self) -> np.ndarray:
        """Q ``(…, 3, 3)`` with Q x = r x r* (for a unit q̂)."""
        return rq.rotation_matrix(self.real)

    def translation(self) -> np.ndarray:
        """p = 2 s r* (vector part) ``(…, 3)``: the translation of the pose (Theorem 5)."""
        return 2.0 * rq.hamilton(self.dual, self.real * _CONJ)[..., 1:]

    def matrix(self) -> np.ndarray:
        """Homogeneous matrices ``(…, 4, 4)`` of the pose (for a unit q̂)."""
        out = np.zeros(self.batch_shape + (4, 4))
        out[..., :3, :3] = self.rotation_matrix()
        out[..., :3, 3] = self.translation()
        out[..., 3, 3] = 1.0
        return out

    # --- algebra ----------------------------------------------------------------------------
    def __neg__(self) -> DualQuaternion:
        return DualQuaternion._new(-self.real, -self.dual)

    def __add__(self, other):
        if not isinstance(other, DualQuaternion):
            return NotImplemented
        return DualQuaternion._new(self.real + other.real, self.dual + other.dual)

    def __sub__(self, other):
        if not isinstance(other, DualQuaternion):
            return NotImplemented
        return DualQuaternion._new(self.real - other.real, self.dual - other.dual)

    def __mul__(self, other):
        if isinstance(other, DualQuaternion):
            return DualQuaternion._new(
                rq.hamilton(self.real, other.real),
                rq.hamilton(self.real, other.dual) + rq.hamilton(self.dual, other.real),
            )
        if isinstance(other, DualNumber):
            r, d = other.real[..., None], other.dual[..., None]
            return DualQuaternion._new(self.real * r, self.real * d + self.dual * r)
        if isinstance(other, (int, float, np.ndarray, np.generic)) and not isinstance(other, bool):
            f = np.asarray(other, dtype=np.float64)[..., None]
            return DualQuaternion._new(self.real * f, self.dual * f)
        return NotImplemented

    def __rmul__(self, other):
        if isinstance(other, (DualNumber, int, float, np.ndarray, np.generic)):
            return self.__mul__(other)  # scalars commute
        return NotImplemented

    def __matmul__(self, other):
        if isinstance(other, DualQuaternion):
            return self * other
        return NotImplemented

    def quaternion_conjugate(self) -> DualQuaternion:
        """q̂* = r* + εs*: the conjugate of the paper (§4); inverse of a unit q̂."""
        return DualQuaternion._new(self.real * _CONJ, self.dual * _CONJ)

    def dual_conjugate(self) -> DualQuaternion:
        """r − εs: conjugation of the dual unit only."""
        return DualQuaternion._new(self.real, -self.dual)

    def combined_conjugate(self) -> DualQuaternion:
        """r* − εs*: both conjugations (acts on points x̂ = 1 + εx as q̂ x̂ q̂̄*)."""
        return DualQuaternion._new(self.real * _CONJ, -self.dual * _CONJ)

    def squared_norm(self) -> DualNumber:
        """q̂ q̂* = |r|² + 2ε⟨r, s⟩ (a dual number)."""
        rr = np.einsum("...i,...i->...", self.real, self.real)
        rs = np.einsum("...i,...i->...", self.real, self.dual)
        return DualNumber._new(rr, 2.0 * rs)

    def norm(self) -> DualNumber:
        """|q̂| = √(q̂ q̂*) = |r| + ε⟨r, s⟩/|r| (§4); needs r ≠ 0."""
        n = np.linalg.norm(self.real, axis=-1)
        require_invertible(n, "DualQuaternion.norm")
        return DualNumber._new(n, np.einsum("...i,...i->...", self.real, self.dual) / n)

    def inverse(self) -> DualQuaternion:
        """q̂⁻¹ = q̂*/(q̂ q̂*); ``ZeroDivisionError`` when r = 0 (q̂ a zero divisor)."""
        n2 = self.squared_norm()
        require_invertible(n2.real, "DualQuaternion.inverse")
        return self.quaternion_conjugate() * n2.inverse()

    def unit_defect(self) -> np.ndarray:
        """max(| |r|² − 1 |, |⟨r, s⟩|/max(1, |s|)), batch shape: 0 for a unit q̂."""
        rr = np.einsum("...i,...i->...", self.real, self.real)
        rs = np.einsum("...i,...i->...", self.real, self.dual)
        scale = np.maximum(1.0, np.linalg.norm(self.dual, axis=-1))
        return np.maximum(np.abs(rr - 1.0), np.abs(rs) / scale)

    def is_unit(self, tol: float = UNIT_TOLERANCE) -> np.ndarray:
        """|r| = 1 and ⟨r, s⟩ = 0 within ``tol``; boolean array of batch shape."""
        return self.unit_defect() <= tol

    def require_unit(self, name: str = "q", tol: float = UNIT_TOLERANCE) -> DualQuaternion:
        """Return self, or raise ``ValueError`` naming ``name`` and the defect size."""
        check_unit(self, name, tol)
        return self

    def normalize(self) -> DualQuaternion:
        """q̂/|q̂|: the nearest unit dual quaternion, with |r| = 1 and ⟨r, s⟩ = 0 exactly."""
        n = np.linalg.norm(self.real, axis=-1, keepdims=True)
        require_invertible(n, "DualQuaternion.normalize")
        r = self.real / n
        s = self.dual / n
        s = s - r * np.einsum("...i,...i->...", r, s)[..., None]
        return DualQuaternion._new(r, s)

    def canonical(self) -> DualQuaternion:
        """±q̂ with the sign rule of :func:`dualkin.quaternion.real.canonical_sign` on r."""
        flip = (rq.canonical_sign(self.real) != self.real).any(axis=-1)
        f = np.where(flip, -1.0, 1.0)[..., None]
        return DualQuaternion._new(self.real * f, self.dual * f)

    # --- exp / log (Eq. 23) ------------------------------------------------------------------
    @classmethod
    def exp(cls, a: DualVector) -> DualQuaternion:
        """Quaternion exponential of the pure dual quaternion (0, **a**): cos θ + (sin θ/θ) **a**.

        θ² = **a**·**a** is dual; evaluated on θ² (no |**a**|), so it is exact for pure dual
        **a** (exp(ε **a**⁰) = 1 + ε **a**⁰) and stable as θ → 0. With **a** = ½**α**
        (the dual Euler vector) it is the pose q̂ = exp(½**α**) of Eq. (23).
        """
        if not isinstance(a, DualVector):
            raise TypeError(f"DualQuaternion.exp: a must be a DualVector, got {type(a).__name__}")
        s = a.squared_norm()
        return cls.from_parts(cos_sqrt(s), a * sinc_sqrt(s))

    def log(self) -> DualVector:
        """The dual vector **a** with exp(**a**) = q̂ for a unit q̂, |Re **a**| ∈ [0, π) (Eq. 23).

        ``self`` batch ``(*batch,)``; returns a ``DualVector`` ``(*batch, 3)``. Computed from the
        scalar part w and **s** = **q**·**q** without |**q**|: where Re w ≥ ½ as
        (arcsin √s/√s) **q**, otherwise as (atan2(‖q‖, w)/‖q‖) **q** with the dual part from
        d/dw[arccos w/√(1−w²)] — stable at 0, exact for pure translations.

        Raises:
            ValueError: q̂ is not unit (:func:`check_unit`, the check of ``cayley_inverse``,
                naming the first batch index off), or q̂ = −1 + ε… (a 2π rotation), where the
                log is undefined; use :meth:`euler_vector`, which works on the pose (±q̂).
        """
        check_unit(self, "DualQuaternion.log: q")
        return self._log()

    def _log(self) -> DualVector:
        """:meth:`log` without the unit check (for callers that checked already)."""
        w = self.scalar
        v = self.vector
        s = v.squared_norm()
        chart_a = w.real >= 0.5
        if np.any(~chart_a):
            nv = np.linalg.norm(v.real, axis=-1)
            bad = (~chart_a) & (nv == 0)
            if np.any(bad):
                raise ValueError(
                    "DualQuaternion.log: the real scalar part is −1 (rotation by 2π), where the"
                    " log is undefined; use euler_vector() for the pose"
                )
            safe_nv = np.where(chart_a, 1.0, nv)
            g = np.arctan2(nv, w.real) / safe_nv
            dg = (w.real * g - 1.0) / (safe_nv * safe_nv)
            f_b = DualNumber._new(g, dg * w.dual)
        else:
            f_b = None
        s_a = DualNumber._new(np.where(chart_a, s.real, 0.0), np.where(chart_a, s.dual, 0.0))
        f_a = arcsin_sqrt_over_sqrt(s_a)
        if f_b is None:
            f = f_a
        else:
            f = DualNumber._new(
                np.where(chart_a, f_a.real, f_b.real), np.where(chart_a, f_a.dual, f_b.dual)
            )
        return v * f

    @classmethod
    def from_euler_vector(cls, alpha: DualVector) -> DualQuaternion:
        """q̂ = exp(½**α**) for the dual Euler vector **α** = θu + εα⁰ (Eq. 23, 25)."""
        return cls.exp(alpha * 0.5)

    def euler_vector(self) -> DualVector:
        """The dual Euler vector **α** of the pose, rotation angle in [0, π] (Eq. 25–26).

        **α** = 2 log(±q̂) with the sign making Re w ≥ 0. Matches ``pin.log6`` (docs/maths.md §2).
        ``self`` batch ``(*batch,)``; returns a ``DualVector`` ``(*batch, 3)``. A non-unit q̂ is
        not a pose: ``ValueError`` (:func:`check_unit`, as ``cayley_inverse``).
        """
        check_unit(self, "DualQuaternion.euler_vector: q")
        return self._euler_vector()

    def _euler_vector(self) -> DualVector:
        flip = np.where(self.real[..., 0] < 0, -1.0, 1.0)[..., None]
        q = DualQuaternion._new(self.real * flip, self.dual * flip)
        return q._log() * 2.0

    def power(self, t) -> DualQuaternion:
        """q̂ᵗ = exp(t log q̂) for a unit q̂ and real t (array of batch shape): screw motion.

        A non-unit q̂: ``ValueError`` (:func:`check_unit`).
        """
        check_unit(self, "DualQuaternion.power: q")
        t = np.asarray(t, dtype=np.float64)
        return DualQuaternion.exp(self._log() * t)

    # --- actions -------------------------------------------------------------------------------
    def act_point(self, x) -> np.ndarray:
        """R x + p for points ``(…, 3)`` (a unit q̂)."""
        x = as_float_array(x, "x", (3,))
        return rq.rotate(self.real, x) + self.translation()

    def act_line(self, line: DualVector) -> DualVector:
        """q̂ **l** q̂* = Δ(q̂) **l** for lines, twists or wrenches as dual vectors."""
        if not isinstance(line, DualVector):
            raise TypeError(f"line must be a DualVector, got {type(line).__name__}")
        lq = DualQuaternion.from_vector(line)
        return (self * lq * self.quaternion_conjugate()).vector

    act = act_line

    def act_inverse_line(self, line: DualVector) -> DualVector:
        """q̂* **l** q̂ = Δ(q̂)ᵀ **l** (Pinocchio's ``actInv``)."""
        return self.quaternion_conjugate().act_line(line)

    def tensor(self):
        """Δ(q̂), the orthogonal dual tensor of the pose (Eq. 24)."""
        from .tensor_maps import dual_tensor_from_dual_quaternion

        return dual_tensor_from_dual_quaternion(self)

    def natural_invariants(self):
        """(dual angle α + εd, Mozzi–Chasles axis u + εu⁰) of the pose (Theorems 3–4).

        Returns a ``DualNumber`` ``(*batch,)`` and a ``DualVector`` ``(*batch, 3)``. A non-unit
        q̂ is not a pose: ``ValueError`` (:func:`check_unit`, as ``cayley_inverse``).
        """
        from .tensor_maps import natural_invariants_from_euler_vector

        check_unit(self, "DualQuaternion.natural_invariants: q")
        return natural_invariants_from_euler_vector(self._euler_vector())


def sclerp(q0: DualQuaternion, q1: DualQuaternion, t) -> DualQuaternion:
    """Screw linear interpolation q̂₀ (q̂₀* q̂₁)ᵗ along the shorter way (unit q̂₀, q̂₁).

    ``t`` is a real array broadcasting with the batch; t = 0 gives q̂₀ and t = 1 gives q̂₁
    (or −q̂₁, the same pose). Non-unit q̂₀ or q̂₁: ``ValueError`` (:func:`check_unit`).
    """
    check_unit(q0, "sclerp: q0")
    check_unit(q1, "sclerp: q1")
    t = np.asarray(t, dtype=np.float64)
    d = q0.quaternion_conjugate() * q1
    flip = np.where(d.real[..., 0] < 0, -1.0, 1.0)[..., None]
    d = DualQuaternion._new(d.real * flip, d.dual * flip)
    return q0 * DualQuaternion.exp(d._log() * t)


def check_unit(q: DualQuaternion, name: str, tol: float = UNIT_TOLERANCE) -> None:
    """``ValueError`` naming ``name`` if q̂ is not unit, with the defect and a pointer."""
    if not isinstance(q, DualQuaternion):
        raise TypeError(f"{name} must be a DualQuaternion, got {type(q).__name__}")
    defect = q.unit_defect()
    if np.any(defect > tol):
        worst = float(np.max(defect))
        where = ""
        if defect.ndim:
            where = f" (first at batch index {tuple(np.argwhere(defect > tol)[0].tolist())})"
        raise ValueError(
            f"{name} must be a unit dual quaternion (|r| = 1, <r, s> = 0) to be a pose, but its"
            f" defect is {worst:.3g} > {tol:g}{where}; call .normalize() to project it"
        )


def _require_rotation_matrix(R: np.ndarray, name: str, tol: float = UNIT_TOLERANCE) -> None:
    eye = np.eye(3)
    defect = np.max(np.abs(np.swapaxes(R, -1, -2) @ R - eye), axis=(-2, -1))
    det = np.linalg.det(R)
    bad = (defect > tol) | (np.abs(det - 1.0) > tol)
    if np.any(bad):
        raise ValueError(
            f"{name} must be a rotation matrix (QᵀQ = I, det Q = 1): max |QᵀQ − I| = "
            f"{float(np.max(defect)):.3g}, det = {float(np.ravel(det)[np.argmax(np.ravel(bad))]):.6g}"
            f" (shape {shape_text(R.shape)})"
        )


def _require_homogeneous(T: np.ndarray, name: str) -> None:
    bottom = T[..., 3, :]
    bad = np.max(np.abs(bottom - np.array([0.0, 0.0, 0.0, 1.0])), axis=-1)
    if np.any(bad > 1e-12):
        raise ValueError(f"{name} must be homogeneous: the last row must be [0, 0, 0, 1]")

