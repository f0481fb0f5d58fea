"""Shared independent references for the issue-4 tests (tangent operators, integrators).

No tests live here. The references use only the dual-quaternion product and numpy, never
the code under test: cay_{n/2}(v) = ((1 + v)/√N)ⁿ by repeated products, twists by
Richardson-extrapolated central differences of poses, exact screw motions.
"""

from __future__ import annotations

import numpy as np

from dualkin import DualNumber, DualQuaternion, DualTensor, DualVector
from dualkin.quaternion import dual_tensor_from_dual_quaternion

__test__ = False  # pytest: nothing to collect


def dv(real, dual) -> DualVector:
    return DualVector(np.asarray(real, float), np.asarray(dual, float))


def six(x: DualVector) -> np.ndarray:
    """[dual; real] (Pinocchio [linear; angular] for twists)."""
    return np.concatenate([x.dual, x.real], -1)


def from_six(x) -> DualVector:
    x = np.asarray(x, float)
    return DualVector(x[..., 3:], x[..., :3])


def cay_reference(v: DualVector, n: int) -> DualQuaternion:
    """cay_{n/2}(v) = ((1 + v)/√(1 + v·v))ⁿ by n dual-quaternion products (Eq. 50)."""
    Y = v.squared_norm()
    # 1/√N in dual arithmetic by hand: (1+Y)^(-1/2), dual part −½ Y⁰ (1+Y)^(-3/2)
    N = 1.0 + Y.real
    inv = DualNumber._new(N**-0.5, -0.5 * Y.dual * N**-1.5)
    one = DualQuaternion.from_parts(DualNumber._new(np.ones_like(N), np.zeros_like(N)), v)
    factor = one * inv
    out = factor
    for _ in range(n - 1):
        out = out * factor
    return out


def richardson(f, h: float):
    """df/ds at 0 by three-level Richardson extrapolation of central differences, O(h⁶)."""

    def central(step):
        return (np.asarray(f(step)) - np.asarray(f(-step))) / (2.0 * step)

    d1, d2, d4 = central(h), central(h / 2), central(h / 4)
    r1 = (4.0 * d2 - d1) / 3.0
    r2 = (4.0 * d4 - d2) / 3.0
    return (16.0 * r2 - r1) / 15.0


def tensor_of(pose) -> DualTensor:
    if isinstance(pose, DualTensor):
        return pose
    return dual_tensor_from_dual_quaternion(pose)


def fd_spatial_twist(pose_of_s, h: float = 1e-3, frame: str = "spatial") -> np.ndarray:
    """The twist [ω⁰; ω] (6,) of s ↦ pose at s = 0 from Richardson differences of **R**(s)."""
    R0 = tensor_of(pose_of_s(0.0))

    def packed(s):
        R = tensor_of(pose_of_s(s))
        return np.concatenate([R.real.ravel(), R.dual.ravel()])

    d = richardson(packed, h)
    Rd = DualTensor._new(d[:9].reshape(3, 3), d[9:].reshape(3, 3))
    w = (Rd @ R0.T).vect() if frame == "spatial" else (R0.T @ Rd).vect()
    return six(w)


def fd_jacobian(pose_of_v, v: DualVector, h: float = 1e-3, frame: str = "spatial") -> np.ndarray:
    """6×6 matrix J with [ω⁰; ω] = J [v̇⁰; v̇] by differences along the 6 real directions."""
    x0 = six(v)
    cols = []
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1.0
        cols.append(fd_spatial_twist(lambda s, e=e: pose_of_v(from_six(x0 + s * e)), h, frame))
    return np.stack(cols, -1)


def same_pose_error(q1: DualQuaternion, q2: DualQuaternion) -> np.ndarray:
    """max-abs distance up to the double cover (q̂ and −q̂ are one pose), batch shape."""
    plus = np.maximum(np.abs(q1.real - q2.real).max(-1), np.abs(q1.dual - q2.dual).max(-1))
    minus = np.maximum(np.abs(q1.real + q2.real).max(-1), np.abs(q1.dual + q2.dual).max(-1))
    return np.minimum(plus, minus)


def screw_product(A: DualVector, B: DualVector, M0: DualQuaternion, t):
    """q(t) = exp(½tA) M0 exp(½tB) and its exact spatial twist A + Δ(exp(½tA) M0) B."""
    t = np.asarray(t, float)
    EA = DualQuaternion.exp(A * (0.5 * t))
    EB = DualQuaternion.exp(B * (0.5 * t))
    left = EA * M0
    q = left * EB
    return q, A + left.act_line(B)
