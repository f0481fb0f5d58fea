"""Samplers and independent references shared by the tests (no dualkin code in the truths)."""

from __future__ import annotations

import numpy as np

#: rotation angles of the curated edge cases: 0, tiny, moderate, near and at π.
EDGE_ANGLES = (0.0, 1e-12, 1e-9, 1e-6, 1e-3, 0.5, np.pi / 2, 2.5, np.pi - 1e-6, np.pi - 1e-9, np.pi)


def random_unit_quaternions(rng, shape) -> np.ndarray:
    """Uniform unit quaternions (w, x, y, z) of shape (*shape, 4), both signs of w."""
    q = rng.normal(size=tuple(shape) + (4,))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def rotation_matrices_from_wxyz(q: np.ndarray) -> np.ndarray:
    """Independent Rodrigues construction: R = exp(θ û~) from the quaternion's angle/axis."""
    w = q[..., 0]
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1)
    theta = 2.0 * np.arctan2(s, w)
    axis = np.where(s[..., None] > 0, v / np.where(s > 0, s, 1.0)[..., None], [0.0, 0.0, 1.0])
    K = np.zeros(q.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2] = -axis[..., 2], axis[..., 1]
    K[..., 1, 0], K[..., 1, 2] = axis[..., 2], -axis[..., 0]
    K[..., 2, 0], K[..., 2, 1] = -axis[..., 1], axis[..., 0]
    st = np.sin(theta)[..., None, None]
    ct = np.cos(theta)[..., None, None]
    return np.eye(3) + st * K + (1 - ct) * (K @ K)


def axis_angle_matrix(axis, angle) -> np.ndarray:
    """Rotation matrices exp(angle · axis~) for axes (*batch, 3) and angles (*batch,)."""
    axis = np.asarray(axis, float)
    axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    angle = np.asarray(angle, float)
    half = 0.5 * angle[..., None]
    q = np.concatenate([np.cos(half), np.sin(half) * axis], -1)
    return rotation_matrices_from_wxyz(q)


def random_homogeneous(rng, shape, translation_scale=2.0) -> np.ndarray:
    """Random poses (*shape, 4, 4): uniform rotations, normal translations."""
    shape = tuple(shape)
    T = np.zeros(shape + (4, 4))
    T[..., :3, :3] = rotation_matrices_from_wxyz(random_unit_quaternions(rng, shape))
    T[..., :3, 3] = translation_scale * rng.normal(size=shape + (3,))
    T[..., 3, 3] = 1.0
    return T


def edge_case_homogeneous(rng) -> np.ndarray:
    """Curated poses: identity, pure translations, pure rotations and screws at EDGE_ANGLES."""
    mats = [np.eye(4)]
    for p in ([1.0, 2.0, 3.0], [0.0, 0.0, 1e-9], [1e3, -2e3, 5e2]):
        T = np.eye(4)
        T[:3, 3] = p
        mats.append(T)
    axes = [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [1.0, 1.0, 1.0], [0.3, -0.2, 0.9]]
    for angle in EDGE_ANGLES:
        for axis in axes:
            for p in ([0.0, 0.0, 0.0], [0.4, -1.2, 0.7]):
                T = np.eye(4)
                T[:3, :3] = axis_angle_matrix(np.array(axis), np.array(angle))
                T[:3, 3] = p
                mats.append(T)
    # a few random axes at each edge angle
    for angle in EDGE_ANGLES:
        ax = rng.normal(size=(4, 3))
        T = np.tile(np.eye(4), (4, 1, 1))
        T[:, :3, :3] = axis_angle_matrix(ax, np.full(4, angle))
        T[:, :3, 3] = rng.normal(size=(4, 3))
        mats.extend(T)
    return np.array(mats)


def scale_relative_error(x, ref) -> float:
    """max over the first axis of |x_i − ref_i|∞ / max(1, |ref_i|∞) (each item its own scale)."""
    x = np.asarray(x, float)
    ref = np.asarray(ref, float)
    if ref.ndim == 0:
        return float(abs(x - ref) / max(1.0, abs(float(ref))))
    diff = np.abs(x - ref).reshape(len(ref), -1).max(axis=1)
    scale = np.maximum(1.0, np.abs(ref).reshape(len(ref), -1).max(axis=1))
    return float(np.max(diff / scale))


def richardson_derivative(f, x0: float, h: float = 1e-3):
    """df/dx at x0 by two-level Richardson extrapolation of central differences (O(h⁴))."""

    def central(step):
        return (np.asarray(f(x0 + step)) - np.asarray(f(x0 - step))) / (2 * step)

    d1 = central(h)
    d2 = central(h / 2)
    return (4 * d2 - d1) / 3
