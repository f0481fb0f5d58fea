"""Real unit-quaternion helpers on arrays, order (w, x, y, z), Hamilton, active rotation.

These are the building blocks of :class:`~dualkin.quaternion.DualQuaternion`; all take
and return float64 arrays with leading batch axes.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "hamilton",
    "conjugate",
    "rotation_matrix",
    "from_rotation_matrix",
    "rotate",
    "canonical_sign",
]


def hamilton(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a b of quaternions ``(…, 4)`` in (w, x, y, z) order (Eq. 21, real)."""
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def conjugate(q: np.ndarray) -> np.ndarray:
    """q* = (w, −x, −y, −z)."""
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def rotation_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix ``(…, 3, 3)`` of unit quaternions ``(…, 4)``: Q x = q x q*."""
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1 - 2 * (yy + zz)
    out[..., 0, 1] = 2 * (xy - wz)
    out[..., 0, 2] = 2 * (xz + wy)
    out[..., 1, 0] = 2 * (xy + wz)
    out[..., 1, 1] = 1 - 2 * (xx + zz)
    out[..., 1, 2] = 2 * (yz - wx)
    out[..., 2, 0] = 2 * (xz - wy)
    out[..., 2, 1] = 2 * (yz + wx)
    out[..., 2, 2] = 1 - 2 * (xx + yy)
    return out


def canonical_sign(q: np.ndarray) -> np.ndarray:
    """±q with the documented sign rule: w > 0; if w = 0, the first non-zero of x, y, z > 0.

    The double cover (q and −q give the same rotation, Δ(−q̂) = Δ(q̂)) needs a rule
    wherever a quaternion is recovered from a rotation (Theorem 5): dualkin uses this one.
    """
    w = q[..., 0]
    first = np.where(q[..., 1] != 0, q[..., 1], np.where(q[..., 2] != 0, q[..., 2], q[..., 3]))
    flip = (w < 0) | ((w == 0) & (first < 0))
    return np.where(flip[..., None], -q, q)


def from_rotation_matrix(Q: np.ndarray) -> np.ndarray:
    """Unit quaternion ``(…, 4)`` of rotation matrices ``(…, 3, 3)``, sign by :func:`canonical_sign`.

    Shepperd's method: the largest of (w², x², y², z²) is found from the diagonal and the
    trace and the others follow from off-diagonal sums, so it is accurate at every angle,
    half-turns included (docs/maths.md §3.4).
    """
    m00, m11, m22 = Q[..., 0, 0], Q[..., 1, 1], Q[..., 2, 2]
    tr = m00 + m11 + m22
    # 4w², 4x², 4y², 4z² candidates
    cand = np.stack([1 + tr, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22], -1)
    k = np.argmax(cand, axis=-1)
    big = np.sqrt(np.maximum(np.take_along_axis(cand, k[..., None], -1)[..., 0], 1e-300))
    s21 = Q[..., 2, 1] - Q[..., 1, 2]
    s02 = Q[..., 0, 2] - Q[..., 2, 0]
    s10 = Q[..., 1, 0] - Q[..., 0, 1]
    a01 = Q[..., 0, 1] + Q[..., 1, 0]
    a02 = Q[..., 0, 2] + Q[..., 2, 0]
    a12 = Q[..., 1, 2] + Q[..., 2, 1]
    q0 = np.stack([big, s21 / big, s02 / big, s10 / big], -1)
    q1 = np.stack([s21 / big, big, a01 / big, a02 / big], -1)
    q2 = np.stack([s02 / big, a01 / big, big, a12 / big], -1)
    q3 = np.stack([s10 / big, a02 / big, a12 / big, big], -1)
    choices = np.stack([q0, q1, q2, q3], -2)
    q = 0.5 * np.take_along_axis(choices, k[..., None, None], -2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return canonical_sign(q)


def rotate(q: np.ndarray, x: np.ndarray) -> np.ndarray:
    """q x q* for unit quaternions ``(…, 4)`` and vectors ``(…, 3)``."""
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * np.cross(u, x)
    return x + w * t + np.cross(u, t)
