"""The parameterizations of §7 as :class:`~dualkin.cayley.Parameterization` members.

* :class:`CaymParameterization` — the modified fractional Cayley maps of Theorems 15–17:
  caym_{n/2}(**v**) = (**a** + **v**)^{n/2}(**a** − **v**)^{−n/2} = cay_{n/2}(**v**/**a**) with a dual
  scale **a** = a(Y), Y = **v**·**v** (Re **a** ≠ 0). Its quaternion is the corrected Eq. (62),
  ±q̂ = [p_n(w) + q_n(w) **v**/**a**]/(1 + w²)^{n/2} with w² = Y/**a**², and its tensor the
  corrected Eq. (65) (docs/errata.md (formulas wrong as printed)): both are evaluated as ``cayley(v / a, n)`` and
  ``cayley_tensor(v / a, n)``. The inverse is **v** = **a** tan((**α** + 2kπ)/2n)**u** (Eq. 60):
  the Cayley-n branch **w**_k = tan((**α** + 2kπ)/2n)**u** is computed and the radial equation
  **v** = a(**v**·**v**) **w** is solved for **v** (closed forms for the named members, a safeguarded
  Newton iteration otherwise).
* The members: :class:`Cayley` (a ≡ 1), :class:`NormalRodrigues` (a ≡ 2n, **v** = 2n tan(**α**/2n)**u**),
  :class:`SinFamily` (a = √(1 − Y), **v** = sin(**α**/2n)**u**) with :func:`orthographic` (n = 1)
  and :func:`lambert` (n = 2), and :class:`Breusing` (n = 2, a = √((√(4 + Y²) − Y)/2),
  **v** = √(sin(**α**/4) tan(**α**/4)) **u**, corrected).
* :class:`Euler` — the exponential coordinates (Euler dual vector **α** = α**u**, Eq. 25–26):
  q̂ = exp(½**α**), the n → ∞ limit of :class:`NormalRodrigues`.

Tangent operators (next layer) differentiate through w = **v**/a(Y): ∂**w**/∂**v** =
I/a − (2 a′(Y)/a²) **v**⊗**v**, so every member exposes ``a(Y)`` and ``da_dY(Y)`` exactly, as
dual functions of the dual number Y.

Conventions (docs/design.md): quaternions (w, x, y, z); a pose is q̂ = r + ε½pr and
**R** = (I + εp̃)Q; coordinates are dual vectors (rotation part + ε translation part).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..algebra import DualNumber, DualTensor, DualVector
from ..algebra import functions as F
from ..quaternion import DualQuaternion
from .composition import cayley_compose, compose
from .polynomials import check_order
from .transforms import (
    _margin_from_phi,
    _norm,
    _require_vector,
    branch_of,
    cayley,
    cayley_best_branch,
    cayley_inverse,
    cayley_tensor,
    pose_quaternion,
    shadow,
)

__all__ = [
    "CaymParameterization",
    "Cayley",
    "NormalRodrigues",
    "SinFamily",
    "orthographic",
    "lambert",
    "Breusing",
    "Euler",
    "standard_parameterizations",
]

DualFunction = Callable[[DualNumber], DualNumber]


def constant_scale(c: float) -> tuple[DualFunction, DualFunction]:
    """(a, da/dY) for a constant scale a ≡ c."""

    def a(Y: DualNumber) -> DualNumber:
        return DualNumber._new(np.full(np.shape(Y.real), float(c)), np.zeros(np.shape(Y.real)))

    def da(Y: DualNumber) -> DualNumber:
        z = np.zeros(np.shape(Y.real))
        return DualNumber._new(z, z.copy())

    return a, da


class CaymParameterization:
    """caym_{n/2}(**v**) = cay_{n/2}(**v**/a(Y)), Y = **v**·**v** (Theorems 15–17, corrected).

    Args:
        n: the order, an integer ≥ 1 (``n_branches = n``).
        a: the dual scale function a(Y), DualNumber → DualNumber (batched, elementwise); Re a ≠ 0
            on the domain.
        da_dY: its derivative da/dY, DualNumber → DualNumber (exact: the tangent operators use it).
        name: identifier, e.g. ``"lambert"``.
        scale_from_W: optional b(W), DualNumber → DualNumber, with **v** = b(**w**·**w**) **w** the
            solution of **v** = a(**v**·**v**) **w**; without it the radial equation
            Y = a(Y)² W is solved by a safeguarded Newton iteration, which needs Y ↦ Y/a(Y)²
            increasing on the domain (then the map **v** ↦ **w** = **v**/a is one-to-one).
        radius: sup of ‖Re **v**‖ on the domain (e.g. 1 where a = √(1 − Y)); ``np.inf`` if none.
        description: what the coordinates are, for the repr and docs.

    Attributes ``n``, ``name``, ``n_branches``, ``a``, ``da_dY``, ``radius``. Branch k of the
    inverse is **v**_k = a(Y_k) tan((**α** + 2kπ)/2n)**u** (Eq. 60) — the Cayley-n branch k of
    the pose mapped through **w** ↦ **v**; labels, domains, margins and the best branch are those
    of :func:`~dualkin.cayley.cayley_inverse` applied to **w** = **v**/a.
    """

    def __init__(
        self,
        n: int,
        a: DualFunction,
        da_dY: DualFunction,
        name: str,
        *,
        scale_from_W: DualFunction | None = None,
        radius: float = np.inf,
        description: str = "",
    ):
        self.n = check_order(n)
        self.n_branches = self.n
        self.name = str(name)
        self.a = a
        self.da_dY = da_dY
        self.scale_from_W = scale_from_W
        self.radius = float(radius)
        self.description = description

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n={self.n}, name={self.name!r})"

    # --- the map v <-> w = v / a(Y) -------------------------------------------------------
    def _check_domain(self, v: DualVector, name: str = "v") -> None:
        if np.isfinite(self.radius):
            r = _norm(v.real)
            out = r >= self.radius
            if np.any(out):
                raise ValueError(
                    f"{self.name}: {name} is outside the domain ‖Re {name}‖ < {self.radius:g}"
                    f" (got ‖Re {name}‖ = {float(np.max(r)):.17g}), where a(Y) vanishes"
                )

    def scale(self, v: DualVector) -> DualNumber:
        """**a** = a(**v**·**v**), batch shape (checks the domain and Re **a** ≠ 0)."""
        v = _require_vector(v)
        self._check_domain(v)
        A = self.a(v.squared_norm())
        bad = (A.real == 0) | ~np.isfinite(A.real) | ~np.isfinite(A.dual)
        if np.any(bad):
            raise ValueError(f"{self.name}: the scale a(v·v) is 0 or not finite for this v")
        return A

    def to_cayley(self, v: DualVector) -> DualVector:
        """**w** = **v**/a(Y): the Cayley-n coordinates of the same pose."""
        return v / self.scale(v)

    def from_cayley(self, w: DualVector) -> DualVector:
        """**v** with **v**/a(**v**·**v**) = **w** (inverse of :meth:`to_cayley`)."""
        w = _require_vector(w, "w")
        W = w.squared_norm()
        if self.scale_from_W is not None:
            b = self.scale_from_W(W)
        else:
            b = self.a(self._solve_radial(W))
        return w * b

    def _solve_radial(self, W: DualNumber) -> DualNumber:
        """Y with Y = a(Y)² W, as a dual number (Newton + bisection on the real part)."""
        with np.errstate(all="ignore"):
            y, dgy = self._solve_radial_real(np.asarray(W.real, dtype=np.float64))
        return DualNumber._new(y, W.dual / dgy)

    def _solve_radial_real(self, Wr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(y, g'(y)) with g(y) = y/a(y)² = W: bracketing in [0, radius²), then Newton steps
        kept inside the bracket (bisection otherwise); vectorised over the batch."""

        def g(y):
            A = self.a(DualNumber._new(y, np.zeros_like(y))).real
            dA = self.da_dY(DualNumber._new(y, np.zeros_like(y))).real
            return y / (A * A), 1.0 / (A * A) - 2.0 * y * dA / (A * A * A)

        hi_cap = self.radius**2 if np.isfinite(self.radius) else np.inf
        lo = np.zeros_like(Wr)
        if np.isfinite(hi_cap):
            hi = np.full_like(Wr, hi_cap * (1.0 - 1e-15))
        else:
            hi = np.maximum(Wr, 1.0)
            for _ in range(1000):
                gh, _ = g(hi)
                short = gh < Wr
                if not np.any(short) or np.any(hi > 1e290):
                    break
                hi = np.where(short, hi * 2.0, hi)
        y = 0.5 * (lo + hi)
        for _ in range(200):
            gy, dgy = g(y)
            f = gy - Wr
            lo = np.where(f < 0, y, lo)
            hi = np.where(f > 0, y, hi)
            step = np.where(dgy > 0, f / np.where(dgy > 0, dgy, 1.0), 0.0)
            y_new = y - step
            outside = ~((y_new > lo) & (y_new < hi)) | (dgy <= 0)
            y_new = np.where(outside, 0.5 * (lo + hi), y_new)
            done = np.abs(y_new - y) <= 1e-16 * np.maximum(np.abs(y), 1e-300)
            y = y_new
            if np.all(done):
                break
        y = np.where(Wr == 0, 0.0, y)
        gy, dgy = g(y)
        resid = np.abs(gy - Wr) / np.maximum(1.0, Wr)
        if not (np.all(resid <= 1e-12) and np.all(dgy > 0)):
            raise ValueError(
                f"{self.name}: could not solve v = a(v·v) w for v (Y/a(Y)² is not increasing or"
                " W is outside its range); pass scale_from_W to CaymParameterization"
            )
        return y, dgy

    # --- Parameterization protocol ------------------------------------------------------------
    def to_dual_quaternion(self, v: DualVector) -> DualQuaternion:
        """caym_{n/2}(**v**) = cay_{n/2}(**v**/**a**): the corrected Eq. (62), batch shape of v."""
        return cayley(self.to_cayley(v), self.n)

    def to_dual_tensor(self, v: DualVector) -> DualTensor:
        """Δ(caym_{n/2}(**v**)): the corrected Eq. (65), ``(*batch, 3, 3)``."""
        return cayley_tensor(self.to_cayley(v), self.n)

    def from_dual_quaternion(self, q: DualQuaternion, branch=0) -> DualVector:
        """**v**_k = a(Y) tan((**α** + 2kπ)/2n)**u** (Eq. 60) of the pose q̂ (±q̂ alike)."""
        return self.from_cayley(cayley_inverse(q, self.n, branch))

    def from_dual_tensor(self, R: DualTensor, branch=0) -> DualVector:
        """As :meth:`from_dual_quaternion`, from an orthogonal dual tensor."""
        return self.from_cayley(cayley_inverse(R, self.n, branch))

    def singularity_margin(self, v: DualVector) -> np.ndarray:
        """:func:`~dualkin.cayley.cayley_margin` of **w** = **v**/a (pose-angle radians), 0 outside
        the domain. Real parts only; batch-shaped."""
        v = _require_vector(v)
        r = _norm(v.real)
        inside = r < self.radius
        r_safe = np.where(inside, r, 0.0)
        A = self.a(DualNumber._new(r_safe * r_safe, np.zeros_like(r_safe))).real
        ok = inside & (A != 0) & np.isfinite(A)
        phi = np.arctan(r_safe / np.where(ok, np.abs(A), 1.0))
        return np.where(ok, _margin_from_phi(phi, self.n), 0.0)

    def best_branch(self, q: DualQuaternion) -> np.ndarray:
        """The branch of largest margin, int array of batch shape (that of Cayley-n: 0)."""
        return cayley_best_branch(q, self.n)

    # --- extras ------------------------------------------------------------------------------
    def branch_of(self, v: DualVector) -> np.ndarray:
        """The branch whose domain holds **v** (that of **w** = **v**/a for Cayley-n)."""
        return branch_of(self.to_cayley(v), self.n)

    def shadow(self, v: DualVector, m: int = 1) -> DualVector:
        """Coordinates of the same pose on the shadow S_m (see :func:`~dualkin.cayley.shadow`)."""
        return self.from_cayley(shadow(self.to_cayley(v), self.n, m))

    def compose(self, v_a: DualVector, v_b: DualVector, branch=0) -> DualVector:
        """Coordinates of the product pose to_dual_quaternion(v_a)·to_dual_quaternion(v_b)."""
        w = cayley_compose(self.to_cayley(v_a), self.to_cayley(v_b), self.n, branch)
        return self.from_cayley(w)


class Cayley(CaymParameterization):
    """Cayley-n: the higher-order Rodrigues dual vector **v** = tan(**α**/2n)**u** (a ≡ 1).

    Forward :func:`~dualkin.cayley.cayley` (Eq. 46/50) and
    :func:`~dualkin.cayley.cayley_tensor` (Eq. 57); inverse
    :func:`~dualkin.cayley.cayley_inverse` (Eq. 47/49) with n branches; composition
    :func:`~dualkin.cayley.cayley_compose` (Eq. 45, 41, 58). Name ``"cayley{n}"``.
    """

    def __init__(self, n: int):
        a, da = constant_scale(1.0)
        n = check_order(n)
        super().__init__(
            n, a, da, f"cayley{n}", scale_from_W=lambda W: a(W),
            description=f"higher-order Rodrigues dual vector tan(α/{2 * n}) u",
        )

    def __repr__(self) -> str:
        return f"Cayley({self.n})"

    def to_cayley(self, v: DualVector) -> DualVector:
        return _require_vector(v)

    def from_cayley(self, w: DualVector) -> DualVector:
        return _require_vector(w, "w")


class NormalRodrigues(CaymParameterization):
    """Normal higher-order dual Rodrigues vector **v** = 2n tan(**α**/2n)**u**, a ≡ 2n (§7 item 1).

    ‖**v**‖ → the rotation angle as n → ∞: the quaternion tends to exp(½**v**) and the tensor to
    exp(ṽ) with error O(1/n²) (the corrected limit; the printed tensor grows like n²).
    """

    def __init__(self, n: int):
        n = check_order(n)
        a, da = constant_scale(2.0 * n)
        super().__init__(
            n, a, da, f"normal_rodrigues{n}", scale_from_W=lambda W: a(W),
            description=f"normal dual Rodrigues vector {2 * n} tan(α/{2 * n}) u",
        )

    def __repr__(self) -> str:
        return f"NormalRodrigues({self.n})"


def _sin_a(Y: DualNumber) -> DualNumber:
    return F.sqrt(1.0 - Y)


def _sin_da(Y: DualNumber) -> DualNumber:
    return -0.5 / F.sqrt(1.0 - Y)


def _sin_b(W: DualNumber) -> DualNumber:
    return 1.0 / F.sqrt(1.0 + W)


class SinFamily(CaymParameterization):
    """Dual sin family **v** = sin(**α**/2n)**u**, a = √(1 − Y) (§7 item 5), domain ‖Re **v**‖ < 1.

    (√(1 − Y) + **v**)ⁿ = P_n + Q_n**v** with P_n = aⁿp_n(w), Q_n = aⁿ⁻¹q_n(w): the quaternion
    is a polynomial in **v** and √(1 − Y). n = 1 is the dual orthographic projection
    (q̂ = √(1 − Y) + **v**), n = 2 the dual Lambert parameters. The inverse is
    **v** = **w**/√(1 + **w**·**w**) with **w** the Cayley-n branch.
    """

    def __init__(self, n: int, name: str | None = None):
        n = check_order(n)
        super().__init__(
            n, _sin_a, _sin_da, name or f"sin{n}", scale_from_W=_sin_b, radius=1.0,
            description=f"dual sin family sin(α/{2 * n}) u",
        )

    def __repr__(self) -> str:
        return f"SinFamily({self.n}, name={self.name!r})"


def orthographic() -> SinFamily:
    """Dual orthographic projection **v** = sin(**α**/2)**u** (§7 item 2): q̂ = √(1 − Y) + **v**."""
    return SinFamily(1, name="orthographic")


def lambert() -> SinFamily:
    """Dual Lambert parameters **v** = sin(**α**/4)**u** (§7 item 3): q̂ = 1 − 2Y + 2√(1 − Y)**v**."""
    return SinFamily(2, name="lambert")


def _breusing_a(Y: DualNumber) -> DualNumber:
    return F.sqrt(0.5 * (F.sqrt(4.0 + Y * Y) - Y))


def _breusing_da(Y: DualNumber) -> DualNumber:
    return (Y / F.sqrt(4.0 + Y * Y) - 1.0) / (4.0 * _breusing_a(Y))


def _breusing_b(W: DualNumber) -> DualNumber:
    return 1.0 / F.sqrt(F.sqrt(1.0 + W))


class Breusing(CaymParameterization):
    """Dual Breusing parameters **v** = √(sin(**α**/4) tan(**α**/4)) **u**, n = 2 (§7 item 4, corrected).

    a = √((√(4 + Y²) − Y)/2) as printed; the printed **v** = tan(α/4)√(cot(α/4)) **u** is not
    consistent with this a — the consistent one is tan(α/4)√(cos(α/4)) **u**, the geometric mean
    of the Lambert and stereographic (MRP) parameters (docs/errata.md). The inverse is
    **v** = **w**(1 + **w**·**w**)^{−1/4}.
    """

    def __init__(self):
        super().__init__(
            2, _breusing_a, _breusing_da, "breusing", scale_from_W=_breusing_b,
            description="dual Breusing parameters √(sin(α/4) tan(α/4)) u",
        )

    def __repr__(self) -> str:
        return "Breusing()"


class Euler:
    """Exponential coordinates: the Euler dual vector **α** = α**u** = θu + εα⁰ (Eq. 25–26).

    to: q̂ = exp(½**α**) (:meth:`DualQuaternion.from_euler_vector`), **R** = exp(α̃);
    from: the principal log, rotation angle in [0, π] (``pin.log6``). One branch; the chart is
    singular where ‖Re **α**‖ = 2mπ, m ≥ 1 (dexp singular), so the margin is the distance of
    ‖Re **α**‖ from the nearest of those (2π − α on the principal domain, the same as the
    Cayley-n principal branch for n ≥ 2). Name ``"euler"``; the n → ∞ limit of
    :class:`NormalRodrigues`.
    """

    name = "euler"
    n_branches = 1

    def __repr__(self) -> str:
        return "Euler()"

    def to_dual_quaternion(self, v: DualVector) -> DualQuaternion:
        return DualQuaternion.from_euler_vector(_require_vector(v))

    def to_dual_tensor(self, v: DualVector) -> DualTensor:
        return DualTensor.exp(_require_vector(v))

    def _check_branch(self, branch) -> None:
        if isinstance(branch, str) and branch == "auto":
            return
        if isinstance(branch, (bool, np.bool_)) or not isinstance(branch, (int, np.integer)):
            raise TypeError(f"euler: branch must be 0 or 'auto', got {branch!r}")
        if branch != 0:
            raise ValueError(f"euler: the exponential chart has one branch (0), got {branch}")

    def from_dual_quaternion(self, q: DualQuaternion, branch=0) -> DualVector:
        self._check_branch(branch)
        return pose_quaternion(q).euler_vector()

    def from_dual_tensor(self, R: DualTensor, branch=0) -> DualVector:
        self._check_branch(branch)
        return pose_quaternion(R).euler_vector()

    def singularity_margin(self, v: DualVector) -> np.ndarray:
        x = _norm(_require_vector(v).real)
        m = np.maximum(np.rint(x / (2.0 * np.pi)), 1.0)
        return np.abs(x - 2.0 * np.pi * m)

    def best_branch(self, q: DualQuaternion) -> np.ndarray:
        return np.zeros(pose_quaternion(q).batch_shape, dtype=np.int64)

    def branch_of(self, v: DualVector) -> np.ndarray:
        return np.zeros(_require_vector(v).batch_shape, dtype=np.int64)

    def compose(self, v_a: DualVector, v_b: DualVector, branch=0) -> DualVector:
        return compose(self, v_a, v_b, branch)


def standard_parameterizations(max_order: int = 5) -> list:
    """One instance of every kind, for generic tests and benchmarks.

    Euler; Cayley(1 … max_order); NormalRodrigues(1, 2, 3); orthographic; lambert;
    SinFamily(3); Breusing.
    """
    out: list = [Euler()]
    out += [Cayley(n) for n in range(1, max_order + 1)]
    out += [NormalRodrigues(n) for n in (1, 2, 3)]
    out += [orthographic(), lambert(), SinFamily(3), Breusing()]
    return out
