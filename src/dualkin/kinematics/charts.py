"""Chart management for the minimal forms of the kinematic equation (Eq. 83, 85, 90, 91).

A minimal form integrates six coordinates **v** of a :class:`~dualkin.cayley.Parameterization`.
Every chart has a singular set — Cayley-n: |**v**| → ∞ and q_n = 0 (rotation angle nπ and
2mπ), the caym family likewise through **w** = **v**/a, Euler: |Re **α**| = 2mπ — which a
rotating body reaches after at most one or two turns. The integrator therefore watches the
member's ``singularity_margin`` (the rotation angle, in radians, the pose can still turn
before the chart degenerates; comparable across members) and, when it drops below
``switch_margin`` (3π/4 by default), re-expresses the *same pose*
in a chart far from its singular set:

* ``"branch"`` (Cayley-n / caym with n ≥ 2): the best shadow branch,
  ``from_dual_quaternion(q, branch="auto")`` (margin ≥ π afterwards);
* ``"reflect"`` (Euler): the equivalent vector of norm 2π − |α|, **α**′ = **α**(1 − 2π/|**α**|)
  with the dual magnitude — the same dual axis, dual angle **α** − 2π (margin ≥ π afterwards);
* ``"recenter"`` (single-branch charts, n = 1: the Gibbs vector, orthographic, normal
  Rodrigues 1 — whose only chart misses the half-turns, Thm 8–11 and docs/errata.md (statements that need a qualification)): a chart
  centred on the current pose, q̂ = cay(**v**) q̂_ref for spatial twists (the spatial twist of
  q̂ is that of cay(**v**), so the equation keeps its form) and q̂ = q̂_ref cay(**v**) for body
  twists, restarting from **v** = 0;
* ``"none"``: no switching; approaching the singular set is an error.

Elements of a batch switch independently (masks, no loops over the batch).
"""

from __future__ import annotations

import numpy as np

from ..algebra import DualVector
from ..cayley import Cayley, CaymParameterization, Euler
from ..quaternion import DualQuaternion
from .dcay import dcay_inv_kernel
from .tangent import apply_operator, as_parameterization, operator_functions

__all__ = ["Chart", "SWITCHING_MODES"]

#: accepted values of the ``switching`` argument
SWITCHING_MODES = ("auto", "branch", "reflect", "recenter", "none")


def _where(mask: np.ndarray, a: DualVector, b: DualVector) -> DualVector:
    m = mask[..., None]
    return DualVector._new(np.where(m, a.real, b.real), np.where(m, a.dual, b.dual))


def _where_q(mask: np.ndarray, a: DualQuaternion, b: DualQuaternion) -> DualQuaternion:
    m = mask[..., None]
    return DualQuaternion._new(np.where(m, a.real, b.real), np.where(m, a.dual, b.dual))


class Chart:
    """A minimal form's chart policy around a Parameterization member.

    Args:
        param: a Parameterization member or its name.
        switching: one of :data:`SWITCHING_MODES`; ``"auto"`` is ``"reflect"`` for Euler,
            ``"branch"`` for members with several branches, ``"recenter"`` otherwise.
    """

    def __init__(self, param, switching: str = "auto"):
        self.param = as_parameterization(param)
        if switching not in SWITCHING_MODES:
            raise ValueError(f"switching must be one of {SWITCHING_MODES}, got {switching!r}")
        is_euler = isinstance(self.param, Euler)
        if switching == "auto":
            if is_euler:
                switching = "reflect"
            elif self.param.n_branches > 1:
                switching = "branch"
            else:
                switching = "recenter"
        if switching == "reflect" and not is_euler:
            raise ValueError("switching='reflect' applies to the Euler vector only")
        if switching == "branch" and self.param.n_branches < 2:
            raise ValueError(
                f"switching='branch' needs a chart with several branches; {self.param.name} has"
                " one (use 'recenter')"
            )
        self.mode = switching
        self.name = self.param.name
        self._inverse = operator_functions(self.param)[1]
        self._cayley_n = self.param.n if type(self.param) is Cayley else None
        self._caym = isinstance(self.param, CaymParameterization) and self._cayley_n is None

    def __repr__(self) -> str:
        return f"Chart({self.param!r}, switching={self.mode!r})"

    # --- maps ------------------------------------------------------------------------------
    def margin(self, v: DualVector) -> np.ndarray:
        """The member's ``singularity_margin`` (pose-angle radians), batch shape."""
        return np.asarray(self.param.singularity_margin(v), dtype=np.float64)

    def branch(self, v: DualVector) -> np.ndarray:
        """Branch labels of the coordinates (the member's ``branch_of``; 0 if it has none)."""
        f = getattr(self.param, "branch_of", None)
        if f is None:
            return np.zeros(v.batch_shape, dtype=np.int64)
        return np.asarray(f(v), dtype=np.int64)

    def to_dual_quaternion(self, v: DualVector) -> DualQuaternion:
        return self.param.to_dual_quaternion(v)

    def pose(self, v: DualVector, reference: DualQuaternion | None, frame: str) -> DualQuaternion:
        """The pose of coordinates ``v`` in a chart centred on ``reference`` (see module doc)."""
        q = self.param.to_dual_quaternion(v)
        if reference is None:
            return q
        return q * reference if frame == "spatial" else reference * q

    def initial(self, q0: DualQuaternion, branch, frame: str) -> DualVector:
        """Coordinates of the initial poses on ``branch`` (int, int array or "auto")."""
        return self.param.from_dual_quaternion(q0, branch)

    def rate(self, v: DualVector, twist: DualVector, frame: str) -> DualVector:
        """**v̇** = T⁻¹**ω** or T^{−T}**ω**_B (Eq. 83, 85, 90, 91)."""
        return self.rate_and_margin(v, twist, frame)[0]

    def rate_and_margin(self, v: DualVector, twist: DualVector, frame: str):
        """(**v̇**, margin): the rate and the chart margin at **v** together (one pass for Cayley-n)."""
        if self._cayley_n is not None:  # fused fast path, same coefficients
            n = self._cayley_n
            real, dual, margin = dcay_inv_kernel(
                v.real, v.dual, twist.real, twist.dual, n, frame == "body"
            )
            return DualVector._new(real, dual), margin
        if self._caym:
            return self._caym_rate_and_margin(v, twist, frame)
        margin = self.margin(v)
        return apply_operator(self._inverse(self.param, v), twist, frame == "body"), margin

    def _caym_rate_and_margin(self, v: DualVector, twist: DualVector, frame: str):
        """caym members: **v̇** = J⁻¹ dcay_n⁻¹(**w**) **ω** (spatial) or dcay_n^{−T}(**w**) J⁻¹ **ω**_B
        (body; J⁻¹ = a I + (2aa′/(a − 2a′Y)) **v**⊗**v** is symmetric), **w** = **v**/a, on raw
        arrays; the margin is that of **w** (the member's ``singularity_margin``)."""
        param = self.param
        n = param.n
        vr, vd = v.real, v.dual
        Y = v.squared_norm()
        inside = np.sqrt(Y.real) < param.radius
        if not inside.all():
            raise ValueError(f"{param.name}: coordinates outside the domain |Re v| < {param.radius}")
        a = param.a(Y)
        da = param.da_dY(Y)
        ar, ad = a.real, a.dual
        if not (np.isfinite(ar).all() and (ar != 0).all()):
            raise ValueError(f"{param.name}: the scale a(v·v) is 0 or not finite")
        ia = 1.0 / ar
        wr = vr * ia[..., None]
        wd = (vd - vr * (ad * ia)[..., None]) * ia[..., None]
        radial = a - da * Y * 2.0
        gam = a * da * 2.0 / radial
        gr, gd = gam.real, gam.dual

        def j_inv(xr, xd):
            dr = np.einsum("...i,...i->...", vr, xr)
            dd = np.einsum("...i,...i->...", vr, xd) + np.einsum("...i,...i->...", vd, xr)
            kr, kd = (gr * dr)[..., None], (gr * dd + gd * dr)[..., None]
            real = ar[..., None] * xr + kr * vr
            dual = ar[..., None] * xd + ad[..., None] * xr + kr * vd + kd * vr
            return real, dual

        if frame == "spatial":
            ur, ud, margin = dcay_inv_kernel(wr, wd, twist.real, twist.dual, n, False)
            real, dual = j_inv(ur, ud)
        else:
            xr, xd = j_inv(twist.real, twist.dual)
            real, dual, margin = dcay_inv_kernel(wr, wd, xr, xd, n, True)
        return DualVector._new(real, dual), margin

    # --- switching ---------------------------------------------------------------------------
    def switch(
        self,
        v: DualVector,
        mask: np.ndarray,
        reference: DualQuaternion | None,
        frame: str,
        pose: DualQuaternion | None = None,
    ) -> tuple[DualVector, DualQuaternion | None]:
        """New (coordinates, reference) where ``mask``; the pose is unchanged.

        ``pose`` (optional) is the pose itself, used instead of recomputing it from ``v``
        (at the start, where ``v`` may be the ill-conditioned coordinates of a bad branch).
        """
        if self.mode == "reflect":
            safe = _where(mask, v, DualVector._new(np.ones_like(v.real), np.zeros_like(v.dual)))
            mag = safe.magnitude()
            reflected = safe * (1.0 - 2.0 * np.pi / mag)
            return _where(mask, reflected, v), reference
        if self.mode == "branch":
            q = self.pose(v, None, frame) if pose is None else pose
            best = self.param.from_dual_quaternion(q, "auto")
            return _where(mask, best, v), reference
        if self.mode == "recenter":
            if reference is None:
                reference = DualQuaternion.identity(v.batch_shape)
            here = self.pose(v, reference, frame) if pose is None else pose
            ref = _where_q(mask, here, reference)
            zero = self.param.from_dual_quaternion(DualQuaternion.identity(v.batch_shape), 0)
            return _where(mask, zero, v), ref
        raise AssertionError(self.mode)  # pragma: no cover - "none" never switches
