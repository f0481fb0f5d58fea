"""The higher-order fractional Cayley transforms cay_{n/2} and their n inverse branches.

Paper §5–§7 and §9 (docs/maths.md §1.4–§1.5):

* ``cayley(v, n)`` = cay_{n/2}(**v**) = (1 + **v**)^{n/2}(1 − **v**)^{−n/2}
  = [p_n(Y) + q_n(Y) **v**]/N^{n/2} (Eq. 46, 50–52), Y = **v**·**v**, N = 1 + Y; the sign is
  always + with principal powers (docs/errata.md (statements that need a qualification)). n = 1 is cay_{1/2} (Eq. 42), n = 2 the
  dual-quaternion Cayley map cay (Eq. 34).
* ``cayley_tensor(v, n)`` = Δ(cay_{n/2}(**v**)) = I + [2p_nq_n ṽ + 2q_n² ṽ²]/Nⁿ (Eq. 57); n = 1
  is the first-order tensor Cayley map (I + ṽ)(I − ṽ)⁻¹ (Eq. 27, 31).
* ``cayley_inverse(q, n, branch)``: **v**_k = tan((**α** + 2kπ)/2n) **u**, k = 0 … n − 1
  (Eq. 47, 49), from a unit dual quaternion or an orthogonal dual tensor.

Everything is evaluated on the dual number Y (forward) or on the scalar part w and the dual
vector **q** of the pose (inverse), never through |**v**| as an intermediate that needs
Re **v** ≠ 0, so pure translations (Re **v** = 0) are exact.

**Branch labels are pose-level.** Eq. (47) inverts through q̂², which is the same for q̂ and
−q̂, so the branches belong to the pose, not to the sign of the quaternion: the pose is
written q̂ = ±(cos θ + **u** sin θ) with θ = **α**/2 and Re θ ∈ [0, π/2] (rotation angle
α ∈ [0, π]), and branch k is

    **v**_k = tan((θ + kπ)/n) **u**,   k = 0 … n − 1.

The principal branch k = 0 has ‖Re **v**₀‖ = tan(α/2n) ≤ tan(π/2n): for n ≥ 2 it is finite for
every pose (for n = 1 it is the Gibbs vector, infinite at half-turns). In coordinate space the
n branch domains are the n shells  jπ/2n ≤ arctan‖Re **v**‖ ≤ (j + 1)π/2n, j = 0 … n − 1
(:func:`branch_of`): shell 2k is branch k and shell 2m + 1 is branch n − 1 − m. Labels switch
on the shell boundaries, i.e. at α = π (where the axis ±**u** is ambiguous) and at α = 0.

**Singular set of the chart v ↦ pose** (φ = arctan‖Re **v**‖): φ = π/2 (**v** infinite, the
rotation angle nπ) and φ = mπ/n, m ≥ 1 (rotation angle 2mπ, where q_n(Y) = 0 and dcay_n is
singular). The second kind is what the shadow branches k ≥ 1 meet at α = 0: as a pose tends
to a pure translation with a lateral offset, the dual part of every shadow grows like 1/α,
and at α = 0 exactly the shadows are continuous families (docs/errata.md (statements that need a qualification), :func:`cayley_inverse`).

**Conditioning** (docs/maths.md §3.10). Near that singular set the shadow coordinates are
ill-conditioned even though they are computed to an ulp: a float64 copy of **v** pins the
rotation angle 2n arctan‖v‖ only to rounding, and the screw axis's distance from the origin,
which the dual part carries, turns that into a translation error ε n|sin 2β_k|·distance
(β_k = (θ + kπ)/n); the singular shadow of odd n near α = π loses the axis under its huge
pitch part instead. :func:`cayley_condition` estimates both from the coordinates;
:func:`cayley_inverse`, :func:`cayley_branches` and :func:`shadow` emit one
:class:`IllConditionedBranchWarning` per call where a shadow's condition number exceeds
:data:`SHADOW_CONDITION_LIMIT`. The principal branch (κ ≤ 1 + π/2 for n ≥ 2) is never checked.
"""

from __future__ import annotations

import os
import sys
import warnings

import numpy as np

from ..algebra import DualNumber, DualTensor, DualVector
from ..algebra import functions as F
from ..quaternion import (
    DualQuaternion,
    check_unit,
    dual_quaternion_from_dual_tensor,
    dual_tensor_from_dual_quaternion,
)
from ._series import tan_over_sin
from .polynomials import check_order, pq_normalized_power

__all__ = [
    "cayley",
    "cayley_tensor",
    "cayley_half",
    "cayley_tensor_first_order",
    "cayley_inverse",
    "cayley_branches",
    "cayley_margin",
    "cayley_branch_margins",
    "cayley_best_branch",
    "branch_of",
    "shadow",
    "check_branch",
    "pose_quaternion",
    "cayley_condition",
    "SingularBranchError",
    "IllConditionedBranchWarning",
    "SHADOW_CONDITION_LIMIT",
]

#: Shadow-branch coordinates whose condition number κ (:func:`cayley_condition`) exceeds this
#: are reported by :class:`IllConditionedBranchWarning`. At κ = 10⁴ the expected error of the
#: round trip cayley(v, n), ε·κ ≈ 2.2e-12 in the pose metric (|Δp|/max(1, ‖p‖)), exceeds the
#: 1e-12 the principal branch is held to: 10⁴ is the smallest power of ten above
#: 1e-12/ε ≈ 4.5e3 (docs/maths.md §3.10).
SHADOW_CONDITION_LIMIT = 1e4

_EPS = float(np.finfo(np.float64).eps)


class SingularBranchError(ValueError):
    """A requested inverse branch has no finite coordinates at the given pose."""


class IllConditionedBranchWarning(RuntimeWarning):
    """Shadow-branch coordinates that pin their pose only to ε·κ, κ > SHADOW_CONDITION_LIMIT.

    The coordinates are exact to rounding; it is the chart that is ill-conditioned there (a
    shadow branch near the rotation angle 0 with the screw axis far from the origin, or the
    singular shadow (n − 1)/2 of odd n near α = π with a pitch; docs/maths.md §3.10), so
    cayley(v, n) misses the pose by about ``position_error``.
    Attributes (of the worst pose of the call): ``condition`` κ, ``position_error`` (in the
    pose's length unit), ``index`` (its batch index, () for a single pose), ``branch`` k
    and ``n``. ``warnings.simplefilter("error", IllConditionedBranchWarning)`` turns it into
    an exception.
    """

    def __init__(self, message: str, condition: float = float("nan"),
                 position_error: float = float("nan"), index: tuple = (), branch: int = -1,
                 n: int = 0):
        super().__init__(message)
        self.condition = condition
        self.position_error = position_error
        self.index = index
        self.branch = branch
        self.n = n


_PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__))) + os.sep


def _warn_at_caller(warning: Warning) -> None:
    """``warnings.warn`` attributed to the first frame outside the dualkin package."""
    frame = sys._getframe(1)
    level = 2
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(_PACKAGE_DIR):
        frame = frame.f_back
        level += 1
    warnings.warn(warning, stacklevel=level)


# --- input handling ---------------------------------------------------------------------------
def _require_vector(v, name: str = "v") -> DualVector:
    if not isinstance(v, DualVector):
        raise TypeError(f"{name} must be a DualVector (real and dual arrays (*batch, 3)), got"
                        f" {type(v).__name__}")
    return v


def pose_quaternion(pose, name: str = "q") -> DualQuaternion:
    """The canonical unit dual quaternion (Re w ≥ 0) of a pose given as q̂ or **R**.

    ``pose`` is a unit :class:`DualQuaternion` (checked: ``ValueError`` for a non-unit one) or
    an orthogonal :class:`DualTensor` (checked). ±q̂ give the same result.
    """
    if isinstance(pose, DualTensor):
        return dual_quaternion_from_dual_tensor(pose, check=True)
    if isinstance(pose, DualQuaternion):
        check_unit(pose, name)
        return pose.canonical()
    raise TypeError(
        f"{name} must be a unit DualQuaternion or an orthogonal DualTensor, got"
        f" {type(pose).__name__}"
    )


def check_branch(branch, n: int, batch_shape=()) -> np.ndarray | str:
    """Validate ``branch``: an int in 0 … n − 1, an int array broadcasting to the batch, or "auto".

    Returns "auto" or an int array broadcast to ``batch_shape``.
    """
    if isinstance(branch, str):
        if branch != "auto":
            raise ValueError(f"branch must be an integer in 0 … {n - 1} or 'auto', got {branch!r}")
        return "auto"
    if isinstance(branch, (bool, np.bool_)):
        raise TypeError(f"branch must be an integer in 0 … {n - 1} or 'auto', got {branch!r}")
    arr = np.asarray(branch)
    if arr.dtype.kind not in "iu":
        if arr.dtype.kind == "f" and np.all(arr == np.round(arr)) and arr.ndim == 0:
            raise TypeError(f"branch must be an integer, got the float {branch!r}")
        raise TypeError(f"branch must be an integer in 0 … {n - 1} or 'auto', got {branch!r}")
    if np.any((arr < 0) | (arr >= n)):
        bad = arr if arr.ndim == 0 else arr[(arr < 0) | (arr >= n)][0]
        raise ValueError(
            f"branch must be in 0 … {n - 1} for the order-{n} Cayley map (it has {n} branch"
            f"{'es' if n > 1 else ''}), got {int(bad)}"
        )
    try:
        return np.broadcast_to(arr.astype(np.int64), tuple(batch_shape))
    except ValueError:
        raise ValueError(
            f"branch array of shape {arr.shape} does not broadcast to the batch shape"
            f" {tuple(batch_shape)}"
        ) from None


# --- forward maps -----------------------------------------------------------------------------
def _cayley_polynomial(v: DualVector, n: int) -> DualQuaternion:
    p, q = pq_normalized_power(v.squared_norm(), n)
    return DualQuaternion.from_parts(p, v * q)


def _select(mask: np.ndarray, a, b):
    m = mask.reshape(mask.shape + (1,) * len(a.component_shape))
    return type(a)._new(np.where(m, a.real, b.real), np.where(m, a.dual, b.dual))


def cayley(v: DualVector, n: int) -> DualQuaternion:
    """cay_{n/2}(**v**) = [p_n(Y) + q_n(Y) **v**]/N^{n/2}, the unit dual quaternion (Eq. 46/50).

    Args:
        v: dual vectors, real and dual parts ``(*batch, 3)``.
        n: order, an integer ≥ 1.

    Returns:
        ``DualQuaternion`` of batch shape ``batch``, components (w, x, y, z).

    Evaluation: for ‖Re **v**‖ ≤ 1 the normalised pair (p_n, q_n)/N^{n/2} on Y = **v**·**v** by
    binary powering (polynomials in Y, no |**v**|: exact at Re **v** = 0, = 1 + n**v** + O(v²) as
    **v** → 0). For ‖Re **v**‖ > 1 the argument is first reduced by the quarter-period identity

        cay_{n/2}(**v**) = cay_{n/2}(−**v**/Y) **u**ⁿ,   **u** = **v**/|**v**|,  **u**² = −1

    (tan(β + π/2) = −cot β), with **u**ⁿ = (−1)^{n/2} for even n and (−1)^{(n−1)/2} **u** for odd
    n. With (P, Q) the normalised pair at 1/Y this is (−1)^{n/2}[P − (Q/Y) **v**] (n even) and
    (−1)^{(n−1)/2}[Q/|**v**| + (P/|**v**|) **v**] (n odd): the vector part stays a scalar times **v**,
    so its direction is exact even where its length nearly vanishes. The result is a unit dual quaternion to rounding for any
    finite **v**, nothing overflows for any n (n = 1000, |**v**| = 10³ is fine), and near
    the pole (|**v**| → ∞) its scalar part keeps full relative precision. A final
    :meth:`~DualQuaternion.normalize` removes the rounding left in |r| = 1, ⟨r, s⟩ = 0 by
    coordinates with a huge dual part (near a chart singularity), so the output is always a
    pose.
    """
    n = check_order(n)
    v = _require_vector(v)
    with np.errstate(over="ignore", invalid="ignore"):
        return _require_finite(_cayley(v, n), v, "cayley")


def _require_finite(out, v: DualVector, name: str):
    bad = ~out.is_finite()
    if np.any(bad):
        big = float(np.max(np.abs(np.concatenate([v.real, v.dual], -1))[bad]))
        raise ValueError(
            f"{name}: v is too large to evaluate in float64 (a component of size {big:.3g}"
            f"{_format_index(bad)}; the dual part of v·v overflows)"
        )
    return out


def _cayley(v: DualVector, n: int) -> DualQuaternion:
    far = _norm(v.real) > 1.0
    if not np.any(far):
        return _cayley_polynomial(v, n).normalize()
    v_far = _select(far, v, DualVector._new(np.broadcast_to([2.0, 0.0, 0.0], v.real.shape),
                                            np.zeros_like(v.dual)))
    inv_mag = 1.0 / _magnitude_unit(v_far)[0]  # 1/|v|, no v·v (no overflow up to 1e308)
    v_hat = v_far * inv_mag
    P, Q = pq_normalized_power(inv_mag * inv_mag, n)
    sign = -1.0 if (n // 2) % 2 else 1.0
    if n % 2:  # (P + Q v')u with v' = −u/|v|:  Q/|v| + P v/|v|
        reduced = DualQuaternion.from_parts(Q * inv_mag * sign, v_hat * (P * sign))
    else:  # ±(P + Q v') with v' = −v/Y = −(v/|v|)/|v|
        reduced = DualQuaternion.from_parts(P * sign, v_hat * (Q * inv_mag * (-sign)))
    if not np.all(far):
        v_near = _select(far, DualVector.zeros(v.batch_shape), v)
        reduced = _select(far, reduced, _cayley_polynomial(v_near, n))
    return reduced.normalize()


def cayley_tensor(v: DualVector, n: int) -> DualTensor:
    """cay_n(ṽ) = Δ(cay_{n/2}(**v**)) = I + [2p_nq_n ṽ + 2q_n² ṽ²]/Nⁿ (Eq. 57), ``(*batch, 3, 3)``.

    Eq. (57) with the normalised p, q on Y = **v**·**v** for ‖Re **v**‖ ≤ 1; beyond, Δ of the
    reduced quaternion of :func:`cayley` (Eq. 24), which avoids the cancellation of Eq. (57)'s
    terms of size |**v**|.
    """
    n = check_order(n)
    v = _require_vector(v)
    far = _norm(v.real) > 1.0
    v_near = _select(far, DualVector.zeros(v.batch_shape), v) if np.any(far) else v
    with np.errstate(over="ignore", invalid="ignore"):
        p, q = pq_normalized_power(v_near.squared_norm(), n)
        V = ~v_near
        R = DualTensor.identity(v.batch_shape) + V * (2.0 * p * q) + (V @ V) * (2.0 * q * q)
    if np.any(far):
        R = _select(far, dual_tensor_from_dual_quaternion(cayley(v, n)), R)
    return _require_finite(R, v, "cayley_tensor")


def cayley_half(v: DualVector) -> DualQuaternion:
    """cay_{1/2}(**v**) = (1 + **v**)^{1/2}(1 − **v**)^{−1/2} = (1 + **v**)/√N (Eq. 42–43, sign +).

    Its inverse is the Rodrigues (Gibbs) dual vector **b** = **q**/q = tan(**α**/2)**u** (Eq. 44):
    ``cayley_inverse(q, 1)``.
    """
    v = _require_vector(v)
    inv_root = 1.0 / F.sqrt(1.0 + v.squared_norm())
    return DualQuaternion.from_parts(inv_root, v * inv_root)


def cayley_tensor_first_order(v: DualVector) -> DualTensor:
    """The first-order tensor Cayley map (I + ṽ)(I − ṽ)⁻¹ = I + 2(ṽ + ṽ²)/N (Eq. 27, 30–31).

    The N-form needs no |**v**|; its image is every pose except the half-turns (Theorem 8 is
    not onto, docs/errata.md (statements that need a qualification)). Equal to ``cayley_tensor(v, 1)``.
    """
    v = _require_vector(v)
    V = ~v
    return DualTensor.identity(v.batch_shape) + (V + V @ V) * (2.0 / (1.0 + v.squared_norm()))


# --- the pose's half-angle data ---------------------------------------------------------------
_EZ = np.array([0.0, 0.0, 1.0])


def _norm(x: np.ndarray) -> np.ndarray:
    """‖x‖ over the last axis without overflow or underflow (scaled by the largest component)."""
    m = np.max(np.abs(x), axis=-1)
    safe = np.where(m > 0, m, 1.0)
    return np.where(m > 0, safe * np.sqrt(np.sum((x / safe[..., None]) ** 2, axis=-1)), 0.0)


def _magnitude_unit(a: DualVector) -> tuple[DualNumber, DualVector]:
    """(|**a**|, **u**) with **a** = |**a**| **u**, defined for every **a** (Eq. 4–6).

    Re **a** ≠ 0: |**a**| = ‖a‖ + ε a·a⁰/‖a‖ and **u** = â + ε (a⁰ − â(â·a⁰))/‖a‖. Re **a** = 0:
    the paper's convention |**a**| = ε‖a⁰‖ and **u** = a⁰/‖a⁰‖ with dual part 0 (of the family
    a⁰/‖a⁰‖ + ε w × a⁰/‖a⁰‖, the member of smallest norm); **a** = 0: |**a**| = 0, **u** = e_z.
    """
    ar, ad = a.real, a.dual
    nr = _norm(ar)
    nd = _norm(ad)
    trans = nr == 0
    ident = trans & (nd == 0)
    safe_nr = np.where(trans, 1.0, nr)
    safe_nd = np.where(nd == 0, 1.0, nd)
    u_hat = ar / safe_nr[..., None]
    dot = np.einsum("...i,...i->...", u_hat, ad)
    mag = DualNumber._new(nr, np.where(trans, nd, dot))
    u_r = np.where(
        trans[..., None], np.where(ident[..., None], _EZ, ad / safe_nd[..., None]), u_hat
    )
    perp = ad - u_hat * dot[..., None]
    perp = perp - u_hat * np.einsum("...i,...i->...", u_hat, perp)[..., None]  # re-orthogonalise
    u_d = np.where(trans[..., None], 0.0, perp / safe_nr[..., None])
    return mag, DualVector._new(u_r, u_d)


def _half_angle(qc: DualQuaternion):
    """(w, **q**, θ, δ, **u**) for a canonical q̂ = cos θ + **u** sin θ, Re θ ∈ [0, π/2].

    θ = atan2(|**q**|, w) and δ = π/2 − θ = atan2(w, |**q**|) are both computed directly, so each
    keeps full relative precision where it is small. |**q**| and **u** = **q**/|**q**| follow
    :func:`_magnitude_unit` (pure translations: **u** = q⁰/‖q⁰‖; identity: **u** = e_z).
    """
    w = qc.scalar
    qv = qc.vector
    mag, u = _magnitude_unit(qv)
    theta = F.arctan2(mag, w)
    delta = F.arctan2(w, mag)
    return w, qv, theta, delta, u


def _offset(theta: DualNumber, delta: DualNumber, n: int, k: np.ndarray) -> DualNumber:
    """o_k = β_k − π/2 with β_k = (θ + kπ)/n, written through θ (n even) or δ (n odd).

    The branch that is singular (β_k = π/2) has o_k = θ/n (n even, k = n/2, at α = 0) or
    o_k = −δ/n (n odd, k = (n − 1)/2, at α = π); both are then computed to full relative
    precision, so coordinates of size 1e9 near a singular angle are still exact.
    """
    if n % 2 == 0:
        j = k - n // 2
        return (theta + np.pi * j) * (1.0 / n)
    j = k - (n - 1) // 2
    return (np.pi * j - delta) * (1.0 / n)


def _branch_coordinates(qc: DualQuaternion, n: int, k: np.ndarray):
    """(**v**, singular) for branch k (int array of batch shape) of the canonical q̂."""
    w, qv, theta, delta, u = _half_angle(qc)
    principal = k == 0
    singular = np.zeros(qc.batch_shape, dtype=bool)
    # principal branch as a dual function of the scalar part times **q** (no 1/|q|)
    if n == 1:
        zero = w.real == 0
        singular = singular | (principal & zero)
        w_safe = DualNumber._new(np.where(zero, 1.0, w.real), w.dual)
        v0 = qv / w_safe
    elif n == 2:
        v0 = qv / (1.0 + w)
    else:
        v0 = qv * tan_over_sin(n)(theta * theta)
    if np.all(principal):
        return v0, singular
    # shadows: tan β_k = −cot(o_k)
    o = _offset(theta, delta, n, k)
    s = np.sin(o.real)
    zero = (s == 0) & ~principal
    singular = singular | zero
    s_safe = np.where(zero, 1.0, s)
    t = DualNumber._new(-np.cos(o.real) / s_safe, o.dual / (s_safe * s_safe))
    vk = u * t
    pick = principal[..., None]
    return DualVector._new(np.where(pick, v0.real, vk.real), np.where(pick, v0.dual, vk.dual)), (
        singular
    )


# --- branch geometry ----------------------------------------------------------------------------
def _margin_from_phi(phi: np.ndarray, n: int) -> np.ndarray:
    """2n · distance of φ = arctan‖Re v‖ ∈ [0, π/2] from {π/2} ∪ {mπ/n : m ≥ 1}."""
    step = np.pi / n
    m = np.maximum(np.rint(phi / step), 1.0)
    d = np.minimum(np.abs(phi - m * step), np.pi / 2 - phi)
    return np.maximum(2.0 * n * d, 0.0)


def cayley_margin(v: DualVector, n: int) -> np.ndarray:
    """Distance of Cayley-n coordinates from the chart's singular set, in pose-angle radians.

    With φ = arctan‖Re **v**‖ ∈ [0, π/2), the chart **v** ↦ pose is singular at φ = π/2 (**v**
    infinite: rotation angle nπ) and at φ = mπ/n, m ≥ 1 (rotation angle 2mπ: q_n(Y) = 0,
    dcay_n singular; shadows of α = 0). The margin is 2n·dist(φ, singular set): the rotation
    angle the pose can still turn about its axis, in either direction, before the chart
    degenerates. On the principal branch it is π − α for n = 1 and 2π − α for n ≥ 2 (the
    exponential chart's value too), so margins are comparable across n, branches and
    members. Batch-shaped; 0 exactly on the singular set.
    """
    n = check_order(n)
    v = _require_vector(v)
    phi = np.arctan(_norm(v.real))
    return _margin_from_phi(phi, n)


def _pose_phi(theta_real: np.ndarray, n: int, k) -> np.ndarray:
    """φ = arctan‖Re v_k‖ ∈ [0, π/2] of branch k from the canonical half-angle θ ∈ [0, π/2]."""
    beta = np.mod((theta_real + np.pi * np.asarray(k)) / n, np.pi)
    return np.where(beta > np.pi / 2, np.pi - beta, beta)


def cayley_branch_margins(q, n: int) -> np.ndarray:
    """:func:`cayley_margin` of every branch of the pose, shape ``(*batch, n)`` (no coordinates
    are formed, so singular branches simply get margin 0)."""
    n = check_order(n)
    return _branch_margins(pose_quaternion(q), n)


def _branch_margins(qc: DualQuaternion, n: int) -> np.ndarray:
    theta = np.arctan2(_norm(qc.real[..., 1:]), qc.real[..., 0])
    k = np.arange(n)
    return _margin_from_phi(_pose_phi(theta[..., None], n, k), n)


def _best_branch(qc: DualQuaternion, n: int) -> np.ndarray:
    m = _branch_margins(qc, n)
    near_best = m >= np.max(m, axis=-1, keepdims=True) - 1e-12  # ties within rounding -> lowest k
    return np.argmax(near_best, axis=-1).astype(np.int64)


def cayley_best_branch(q, n: int) -> np.ndarray:
    """The branch with the largest margin (= the smallest ‖Re **v**‖), int array of batch shape.

    With pose-level labels this is branch 0 for every pose (its margin 2π − α ≥ π beats every
    shadow's ≤ π); ties (α = π, where branch 0 and branch n − 1 have equal ‖Re **v**‖) go to 0.
    """
    return _best_branch(pose_quaternion(q), check_order(n))


def branch_of(v: DualVector, n: int) -> np.ndarray:
    """The branch k whose domain holds **v**: cayley_inverse(cayley(v, n), n, k) = **v**.

    With φ = arctan‖Re **v**‖ and shell j = ⌊2nφ/π⌋ (0 … n − 1): j = 2k → branch k,
    j = 2m + 1 → branch n − 1 − m. On a shell boundary (α = 0 or π) both neighbours are
    valid (the coordinates are the same, only the label differs); the outer shell's is returned.
    """
    n = check_order(n)
    v = _require_vector(v)
    phi = np.arctan(_norm(v.real))
    j = np.minimum(np.floor(2.0 * n * phi / np.pi).astype(np.int64), n - 1)
    return np.where(j % 2 == 0, j // 2, n - 1 - (j - 1) // 2)


# --- inverse ----------------------------------------------------------------------------------------
def _format_index(mask: np.ndarray) -> str:
    if mask.ndim == 0:
        return ""
    return f" at batch index {tuple(int(i) for i in np.argwhere(mask)[0])}"


def cayley_inverse(q, n: int, branch=0) -> DualVector:
    """The Cayley-n coordinates **v**_k = tan((**α** + 2kπ)/2n) **u** of a pose (Eq. 47, 49).

    Args:
        q: the pose, a unit :class:`DualQuaternion` (±q̂ give the same result) or an orthogonal
            :class:`DualTensor`; batch shape ``batch``.
        n: order, an integer ≥ 1.
        branch: ``k`` in 0 … n − 1 (pose-level labels, see the module docstring), an int
            array broadcasting to the batch, or ``"auto"``: per pose the branch of largest
            :func:`cayley_margin` (smallest ‖Re **v**‖; branch 0, since with pose-level labels
            the principal branch is the best one for every pose), so that for n ≥ 2 every
            pose gets finite coordinates with ‖Re **v**‖ ≤ tan(π/2n).

    Returns:
        ``DualVector`` of batch shape ``batch``, with cayley(v, n) = ±q̂.

    Evaluation (no natural invariants, no cot(α/2)): principal branch **v**₀ = h(θ²) **q** with
    h = 1/w (n = 1, Gibbs vector **q**/q, Eq. 44), 1/(1 + w) (n = 2, the modified Rodrigues
    vector **q**/(1 + q), Eq. 39) and tan(θ/n)/sin θ (n ≥ 3, an even function of the dual
    half-angle θ, its series near 0), so pure translations give exactly **v**₀ = ε p/(2n).
    Shadows k ≥ 1: tan((θ + kπ)/n) **u** with the tangent written as −cot of the offset from
    the nearest pole, computed from whichever of θ and π/2 − θ is small.

    Pure translations (Re α = 0) and the identity: for k ≥ 1 the coordinates of Eq. (49) are a
    continuous family (the moment u⁰ ⊥ u does not enter the pose, and at the identity nor does
    u; docs/errata.md (statements that need a qualification)). The member returned is the one of smallest norm, u⁰ = 0:
    **v**_k = tan(kπ/n) u + ε (d/2n) sec²(kπ/n) u with u = p/‖p‖, d = ‖p‖ — and u = e_z at the
    identity (**v**_k = tan(kπ/n) e_z). Every member maps back to the same pose. As the
    rotation angle α → 0 with a lateral offset, the shadow's dual part grows like
    tan(kπ/n)‖p_⊥‖/α: those poses sit on the chart's singular set (:func:`cayley_margin` = 0).

    Raises:
        TypeError, ValueError: bad ``q``, ``n`` or ``branch`` (a non-unit q̂, n < 1, a branch
            outside 0 … n − 1).
        SingularBranchError: (a ``ValueError``) the requested branch has no finite coordinates
            at some pose — n = 1 at a half-turn, branch n/2 (n even) at α = 0, branch
            (n − 1)/2 (n odd) at α = π, or a shadow overflowing at α ≈ 0 — naming a branch
            that works.

    Warns:
        IllConditionedBranchWarning: (a ``RuntimeWarning``, once per call) a shadow branch
            k ≥ 1 whose condition number :func:`cayley_condition` exceeds
            :data:`SHADOW_CONDITION_LIMIT` at some pose — a small rotation angle with the screw
            axis far from the origin (the coordinates' dual part grows like 1/α), or, for the
            singular shadow (n − 1)/2 of odd n, a rotation angle near π with a pitch — where
            cayley(v, n) misses the pose by ≈ ε κ max(1, ‖p‖) (docs/maths.md §3.10). The
            message gives κ, that error, the pose and the branch; the principal branch 0 and
            ``"auto"`` are not checked and never warn (κ ≤ 1 + π/2 for n ≥ 2; the Gibbs
            vector n = 1, the only branch, is ill-conditioned near half-turns, docs/maths.md
            §3.6).
    """
    n = check_order(n)
    qc = pose_quaternion(q)
    b = check_branch(branch, n, qc.batch_shape)
    if isinstance(b, str):
        b = _best_branch(qc, n)
    with np.errstate(over="ignore", invalid="ignore"):
        v, singular = _branch_coordinates(qc, n, b)
    bad = singular | ~v.is_finite()
    if np.any(bad):
        _raise_singular(qc, n, b, bad)
    _warn_if_ill_conditioned("cayley_inverse", v, n, b, lambda: _pose_info(qc))
    return v


# --- conditioning of shadow branches (docs/maths.md §3.10) ------------------------------------
def _sensitivity(v: DualVector, n: int, half_sin) -> np.ndarray:
    """S = S₁ + S₂ (a length): the translation moved by a unit relative rounding of ``v``.

    S₁ = 2n‖v⁰⊥‖/(1 + ‖v‖²) = n|sin 2β|·‖u⁰‖ (the length ‖Re v‖ fixes the rotation angle
    2n arctan‖v‖, and the screw axis is ‖u⁰‖ from the origin); S₂ = 2 sin(α/2)‖v⁰‖/‖Re v‖
    (the moment u⁰ = v⁰⊥/t is read across a dual part whose along-axis component
    sec²β·d/2n may be much larger). v⁰⊥ is the part of Du v across Re v; both are 0 where
    Re v = 0 (no rotation: nothing to amplify). ``half_sin`` = sin(α/2), broadcasting.
    """
    vr, vd = v.real, v.dual
    r = _norm(vr)
    has = r > 0
    safe = np.where(has, r, 1.0)
    vh = vr / safe[..., None]
    perp = vd - vh * np.einsum("...i,...i->...", vh, vd)[..., None]
    x = np.where(has, _norm(perp), 0.0)
    big = r > 1.0
    rb = np.where(big, r, 1.0)
    # x/(1 + r²) without overflowing r² (a singular branch's coordinates reach 1e200)
    s1 = 2.0 * n * np.where(big, (x / rb) / (rb + 1.0 / rb), x / (1.0 + r * r))
    s2 = np.where(has, 2.0 * np.abs(half_sin) * (_norm(vd) / safe), 0.0)
    return s1 + s2


def _condition(sens: np.ndarray, p_norm: np.ndarray):
    """(κ, expected |Δp|) from the sensitivity S and ‖p‖: κ = max(1, S/max(1, ‖p‖)),
    |Δp| ≈ ε max(S, ‖p‖)."""
    kappa = np.maximum(1.0, sens / np.maximum(1.0, p_norm))
    return kappa, _EPS * np.maximum(sens, p_norm)


def _pose_info(qc: DualQuaternion):
    """(‖p‖, sin(α/2), α) of unit dual quaternions r + εs: ‖p‖ = 2‖s‖ (|s r*| = |s| and
    ⟨r, s⟩ = 0), sin(α/2) = ‖Im r‖, α ∈ [0, π]."""
    half_sin = _norm(qc.real[..., 1:])
    return (2.0 * _norm(qc.dual), half_sin,
            2.0 * np.arctan2(half_sin, np.abs(qc.real[..., 0])))


def cayley_condition(v: DualVector, n: int):
    """Condition number κ of Cayley-n coordinates and the translation error it implies.

    Args:
        v: coordinates of any branch, real and dual parts ``(*batch, 3)``.
        n: order ≥ 1.

    Returns:
        ``(kappa, position_error)``, arrays of batch shape. With p the translation and α the
        rotation angle of cayley(v, n), β = arctan‖Re v‖, u⁰ the moment of the screw axis
        (‖u⁰‖ its distance from the origin) and v⁰⊥ the dual part across the real part:

        * S = 2n‖v⁰⊥‖/(1 + ‖v‖²) + 2 sin(α/2)‖v⁰‖/‖Re v‖
          (= n|sin 2β|‖u⁰‖ + 2 sin(α/2)‖u⁰ + ε-part along u‖, a length),
        * κ = max(1, S/max(1, ‖p‖)) and ``position_error`` ≈ ε max(S, ‖p‖): the expected
          miss of the round trip cayley(v, n) from the rounding of these float64 coordinates
          (docs/maths.md §3.10; measured within a factor 10 of the true miss).

        κ ≤ 1 + π/2 on the principal branch for n ≥ 2. It is large on a shadow k ≥ 1 near
        α = 0 with the axis far from the origin (κ ≈ n|sin(2kπ/n)|‖p⊥‖/(α max(1, ‖p‖))), on
        the singular shadow k = (n − 1)/2 (n odd) near α = π with a pitch d
        (κ ≈ 2|d|/((π − α) max(1, ‖p‖))), and on the Gibbs vector (n = 1) near half-turns.
    """
    n = check_order(n)
    v = _require_vector(v)
    p_norm, half_sin, _ = _pose_info(cayley(v, n))
    return _condition(_sensitivity(v, n, half_sin), p_norm)


def _warn_if_ill_conditioned(name: str, v: DualVector, n: int, k, pose_info) -> None:
    """One :class:`IllConditionedBranchWarning` if a shadow (k ≠ 0) has κ > the limit.

    ``pose_info`` is a callable returning (‖p‖, sin(α/2), α), batch-shaped; it is called only
    when some shadow's sensitivity bound (sin(α/2) ≤ 1) exceeds the limit, since κ ≤ S.
    """
    k = np.broadcast_to(np.asarray(k), v.batch_shape)
    shadow_mask = k != 0
    if not np.any(shadow_mask):
        return
    if not np.any(shadow_mask & (_sensitivity(v, n, 1.0) > SHADOW_CONDITION_LIMIT)):
        return
    pn, half_sin, angle = (np.broadcast_to(a, v.batch_shape) for a in pose_info())
    sens = _sensitivity(v, n, half_sin)
    kappa, err = _condition(sens, pn)
    bad = shadow_mask & (kappa > SHADOW_CONDITION_LIMIT)
    if not np.any(bad):
        return
    flat = int(np.argmax(np.where(bad, kappa, -np.inf).ravel()))
    idx = tuple(int(i) for i in np.unravel_index(flat, bad.shape)) if bad.ndim else ()
    kk, ka, er, pw = int(k[idx]), float(kappa[idx]), float(err[idx]), float(pn[idx])
    alpha = float(angle[idx])
    near = "0" if alpha < np.pi / 2 else "π"
    where = "at this pose" if not bad.ndim else (
        f"at {int(np.count_nonzero(bad))} of {bad.size} poses (worst at batch index {idx})")
    msg = (
        f"{name}: branch {kk} of the order-{n} Cayley map is ill-conditioned {where}:"
        f" condition number {ka:.2g} > SHADOW_CONDITION_LIMIT = {SHADOW_CONDITION_LIMIT:g}."
        f" Rounding these float64 coordinates moves the translation by ≈ {er:.2g}"
        f" (‖p‖ = {pw:.3g}), so cayley(v, {n}) misses the pose by about that much: the"
        f" rotation angle {alpha:.3g} rad is near this branch's singular angle {near}"
        f" (docs/maths.md §3.10). The coordinates themselves are exact to rounding; the"
        f" principal branch 0 (branch='auto') is accurate here"
    )
    _warn_at_caller(IllConditionedBranchWarning(msg, ka, er, idx, kk, n))


def _raise_singular(qc: DualQuaternion, n: int, k: np.ndarray, bad: np.ndarray):
    idx = tuple(np.argwhere(bad)[0]) if bad.ndim else ()
    kk = int(k[idx])
    w = float(qc.real[idx + (0,)])
    alpha = 2.0 * float(np.arctan2(_norm(qc.real[idx + (slice(1, None),)]), w))
    where = _format_index(bad)
    if n == 1:
        raise SingularBranchError(
            f"cayley_inverse: the order-1 Cayley map (Gibbs vector tan(α/2)u) has no finite"
            f" coordinates for a half-turn (rotation angle {alpha:.17g}){where}; use n ≥ 2,"
            f" e.g. cayley_inverse(q, 2), whose principal branch is finite for every pose"
        )
    best = int(_best_branch(qc[idx] if idx else qc, n))
    raise SingularBranchError(
        f"cayley_inverse: branch {kk} of the order-{n} Cayley map is singular at this pose"
        f" (rotation angle {alpha:.17g}){where}: its coordinates are not finite there; branch"
        f" {best} works (or pass branch='auto')"
    )


def cayley_branches(q, n: int) -> DualVector:
    """All n branches at once, batch shape ``(*batch, n)`` (last axis k = 0 … n − 1).

    Raises :class:`SingularBranchError` if any branch is singular at some pose; use
    :func:`cayley_inverse` with ``branch="auto"`` for a branch that always exists. Warns
    like :func:`cayley_inverse` (:class:`IllConditionedBranchWarning`) for ill-conditioned
    shadows.
    """
    n = check_order(n)
    qc = pose_quaternion(q)
    k = np.arange(n)
    qb = DualQuaternion._new(
        np.broadcast_to(qc.real[..., None, :], qc.batch_shape + (n, 4)),
        np.broadcast_to(qc.dual[..., None, :], qc.batch_shape + (n, 4)),
    )
    kb = np.broadcast_to(k, qb.batch_shape)
    with np.errstate(over="ignore", invalid="ignore"):
        v, singular = _branch_coordinates(qb, n, kb)
    bad = singular | ~v.is_finite()
    if np.any(bad):
        _raise_singular(qb, n, kb, bad)
    _warn_if_ill_conditioned("cayley_branches", v, n, kb, lambda: _pose_info(qb))
    return v


# --- the shadow relation ----------------------------------------------------------------------------
def shadow(v: DualVector, n: int, m: int = 1) -> DualVector:
    """The shadow S_m(**v**) = tan(arctan|**v**| + mπ/n) **v**/|**v**| of Cayley-n coordinates.

    S_m(**v**) are coordinates of the same pose for every integer m (the paper's relation
    |v_k| = (|v₀| + tan(kπ/n))/(1 − |v₀| tan(kπ/n)), §7, with signed magnitudes along the
    direction of **v**), S_0 = S_n = id, and S_1 … S_{n−1} run through the other n − 1
    branches. (S_a∘S_b = S_{a+b} only while S_b keeps the direction of **v**: S_a measures the
    angle along its own argument's direction.) With c = tan(mπ/n):
    S_m(**v**) = (|**v**| + c)/(1 − c|**v**|) · **v**/|**v**| in dual arithmetic; at Re **v** = 0
    the direction is **u** = v⁰/‖v⁰‖ (u⁰ = 0, the family member of :func:`cayley_inverse`) and
    at **v** = 0 it is e_z.

    Raises:
        SingularBranchError: where the shadow is infinite (c|Re **v**| = 1, or m ≡ n/2 at Re **v** = 0).

    Warns:
        IllConditionedBranchWarning: as :func:`cayley_inverse`, where the shadow coordinates'
            condition number exceeds :data:`SHADOW_CONDITION_LIMIT` (docs/maths.md §3.10).
    """
    n = check_order(n)
    v = _require_vector(v)
    if isinstance(m, (bool, np.bool_)) or not isinstance(m, (int, np.integer)):
        raise TypeError(f"m must be an integer, got {m!r}")
    m = int(m) % n
    if m == 0:
        return v
    mag, u = _magnitude_unit(v)
    nr = mag.real
    half = 2 * m == n
    if half:  # c = ∞: S = −1/|v| · u = −cot(arctan|v|) u
        zero = nr == 0
        if np.any(zero):
            raise SingularBranchError(
                f"shadow: S_{m} of order {n} maps Re v = 0 to infinity{_format_index(zero)}")
        t = -1.0 / mag
    else:
        c = np.tan(np.pi * m / n)
        den = 1.0 - c * mag
        zero = den.real == 0
        if np.any(zero):
            raise SingularBranchError(
                f"shadow: S_{m} of order {n} is infinite at |Re v| = cot({m}π/{n})"
                f"{_format_index(zero)}")
        t = (mag + c) / den
    out = u * t
    if not np.all(out.is_finite()):
        raise SingularBranchError(f"shadow: S_{m} of order {n} overflows for this v")
    # labelled by the branch the result lies on (S_m of a shadow may be the principal branch)
    _warn_if_ill_conditioned("shadow", out, n, branch_of(out, n), lambda: _pose_info(cayley(v, n)))
    return out
