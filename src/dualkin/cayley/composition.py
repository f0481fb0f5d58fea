"""Composition of poses directly in Cayley coordinates (Eq. 41, 45, 58).

Order: ``*_compose(v_a, v_b)`` returns coordinates of the product cay(v_a)·cay(v_b) (the pose
v_b followed by v_a in the fixed frame, like ``oMa * aMb`` in Pinocchio), i.e. the paper's
q̂ = cay(σ₂)cay(σ₁) with σ₂ = v_a and σ₁ = v_b.
"""

from __future__ import annotations

import numpy as np

from ..algebra import DualNumber, DualVector
from .polynomials import check_order
from .transforms import (
    SingularBranchError,
    _require_vector,
    cayley,
    cayley_inverse,
    check_branch,
)

__all__ = [
    "rodrigues_compose",
    "modified_rodrigues_compose",
    "cayley_compose",
    "compose",
]


def _where(mask: np.ndarray, a: DualVector, b: DualVector) -> DualVector:
    m = mask[..., None]
    return DualVector._new(np.where(m, a.real, b.real), np.where(m, a.dual, b.dual))


def rodrigues_compose(b_a: DualVector, b_b: DualVector) -> DualVector:
    """Gibbs composition (Eq. 45): **b** = (**b**₁ + **b**₂ + **b**₂ × **b**₁)/(1 − **b**₁·**b**₂).

    **b** = tan(**α**/2)**u** are the order-1 coordinates (``cayley_inverse(q, 1)``); the result is
    the order-1 coordinate of cayley(b_a, 1)·cayley(b_b, 1) (**b**₂ = b_a, **b**₁ = b_b).

    Raises:
        SingularBranchError: where the composite is a half-turn (Re(1 − **b**₁·**b**₂) = 0), which
            has no order-1 coordinates.
    """
    b_a = _require_vector(b_a, "b_a")
    b_b = _require_vector(b_b, "b_b")
    den = 1.0 - b_b.dot(b_a)
    zero = den.real == 0
    if np.any(zero):
        raise SingularBranchError(
            "rodrigues_compose: the composite pose is a half-turn (1 − b1·b2 = 0), which has no"
            " order-1 Cayley coordinates; compose with n ≥ 2 (cayley_compose(..., n=2))"
        )
    return (b_b + b_a + b_a.cross(b_b)) / den


def modified_rodrigues_compose(s_a: DualVector, s_b: DualVector) -> DualVector:
    """Composition of modified Rodrigues dual vectors **σ** = tan(**α**/4)**u** (Eq. 41).

    **σ** = [(1 − |**σ**₂|²)**σ**₁ + (1 − |**σ**₁|²)**σ**₂ + 2**σ**₂ × **σ**₁] / D, with
    D = (1 − **σ**₁·**σ**₂)² + |**σ**₂ × **σ**₁|² = 1 − 2**σ**₁·**σ**₂ + |**σ**₁|²|**σ**₂|² (evaluated in
    the printed sum-of-squares form, which does not cancel), for
    cayley(s_a, 2)·cayley(s_b, 2) (**σ**₂ = s_a, **σ**₁ = s_b). This is the sign-exact vector of the
    product quaternion, **q**/(1 + q); it blows up as the composite angle → 2π (D → 0). Where
    |**σ**| > 1 the result is switched to its shadow −**σ**/|**σ**|² = −D **N**/(**N**·**N**), which
    needs no division by D, so the output is always the principal branch (|Re **σ**| ≤ 1) and
    equals ``cayley_inverse(cayley(s_a, 2) * cayley(s_b, 2), 2)``. Where **N** and D both vanish
    (the composite quaternion is −1 + ε…, e.g. two half-turns about one axis) the quotient is
    0/0 and that element is taken from the product quaternion instead.
    """
    s_a = _require_vector(s_a, "s_a")
    s_b = _require_vector(s_b, "s_b")
    y1 = s_b.squared_norm()
    y2 = s_a.squared_norm()
    cross = s_a.cross(s_b)
    num = s_b * (1.0 - y2) + s_a * (1.0 - y1) + cross * 2.0
    c = 1.0 - s_b.dot(s_a)
    den = c * c + cross.squared_norm()  # the printed sum of squares: no cancellation
    nn = num.squared_norm()
    use_shadow = nn.real > den.real * den.real
    degenerate = (nn.real == 0) & (den.real == 0)  # composite −1: both vanish (0/0)
    safe_den = DualNumber._new(np.where(use_shadow | degenerate, 1.0, den.real), den.dual)
    safe_nn = DualNumber._new(np.where(use_shadow, nn.real, 1.0), nn.dual)
    out = _where(use_shadow, num * (-den / safe_nn), num / safe_den)
    if np.any(degenerate):
        product = cayley(s_a, 2) * cayley(s_b, 2)
        out = _where(degenerate, cayley_inverse(product, 2), out)
    return out


def cayley_compose(v_a: DualVector, v_b: DualVector, n: int, branch=0, method: str = "auto"):
    """Order-n coordinates of cayley(v_a, n)·cayley(v_b, n) (Eq. 58 and its n = 1, 2 forms).

    Args:
        v_a, v_b: order-n coordinates (any branches), batch shapes broadcasting together.
        n: order ≥ 1.
        branch: branch of the result (0 … n − 1 or "auto"), as in :func:`cayley_inverse`.
        method: ``"auto"`` — Eq. (45) for n = 1, Eq. (41) with the shadow switch for n = 2,
            Eq. (58) otherwise; ``"eq58"`` — Eq. (58) for every n:
            **v** = (ⁿ√(Q²) − 1)/(ⁿ√(Q²) + 1) with Q the product and the principal n-th root,
            evaluated as ζ = Q_c^{2/n} (Q_c = ±Q with Re w ≥ 0, so no root of −1 is ever taken)
            and **v** = **ζ**/(1 + ζ) (for a unit ζ, (ζ − 1)(ζ + 1)⁻¹ = **ζ**/(1 + ζ)).

    Shadow branches (branch ≠ 0) are obtained from the product quaternion by
    :func:`cayley_inverse`.
    """
    n = check_order(n)
    v_a = _require_vector(v_a, "v_a")
    v_b = _require_vector(v_b, "v_b")
    if method not in ("auto", "eq58"):
        raise ValueError(f"method must be 'auto' or 'eq58', got {method!r}")
    batch = np.broadcast_shapes(v_a.batch_shape, v_b.batch_shape)
    b = check_branch(branch, n, batch)
    principal = not isinstance(b, str) and np.all(b == 0)
    if principal and method == "auto" and n == 1:
        return rodrigues_compose(v_a, v_b)
    if principal and method == "auto" and n == 2:
        return modified_rodrigues_compose(v_a, v_b)
    Q = cayley(v_a, n) * cayley(v_b, n)
    if not principal:
        return cayley_inverse(Q, n, branch)
    Qc = Q.canonical()
    zeta = Qc.power(2.0 / n)
    den = 1.0 + zeta.scalar
    zero = den.real == 0
    if np.any(zero):
        raise SingularBranchError(
            "cayley_compose: the composite pose is a half-turn, which has no order-1 Cayley"
            " coordinates; use n ≥ 2"
        )
    return zeta.vector / den


def compose(param, v_a: DualVector, v_b: DualVector, branch=0) -> DualVector:
    """Coordinates (on ``branch``) of the product of the poses v_a and v_b of any parameterization.

    ``param`` implements :class:`~dualkin.cayley.Parameterization`; the result is
    ``param.from_dual_quaternion(param.to_dual_quaternion(v_a) * param.to_dual_quaternion(v_b),
    branch)``. Members with closed composition formulas (:class:`~dualkin.cayley.Cayley`) provide
    a ``compose`` method using them.
    """
    return param.from_dual_quaternion(
        param.to_dual_quaternion(v_a) * param.to_dual_quaternion(v_b), branch
    )
