"""The pose error of inverse kinematics in Cayley-n coordinates, and its Jacobian.

One job: from the frame's current poses X and the targets T (unit dual quaternions, arrays
``(N, 4)`` (w, x, y, z) each for r and s), form

* the relative pose D = T⁻¹ ⊗ X = T* ⊗ X (pose of the frame in the target's frame);
* the residual **e** = cay_n⁻¹(D), Cayley-n coordinates on the automatic branch
  (docs/maths.md §1.4: **e** = tan(**α**/2n) **u** with the dual angle **α** and dual axis
  **u** of D), as an array ``(N, 6)`` in the rows order [e⁰; e] (dual part, then real part:
  the [linear; angular] order of Pinocchio's Jacobians and of
  ``KinematicsResult.cayley_jacobian(..., form="array")``);
* its Jacobian ∂**e**/∂q ``(N, 6, nv)``. The body twist of D equals the frame's LOCAL twist
  (D = T⁻¹X with T constant: D⁻¹Ḋ = X⁻¹Ẋ), so by the body form of Eq. (89)
  (docs/maths.md §1.8) **ė** = dcay_n⁻ᵀ(**e**) **ω**_B = dcay_n⁻ᵀ(**e**) J_LOCAL q̇
  (docs/ik.md §2 has the derivation);
* the pose error: the position error ‖p_D‖ (m, = ‖p_X − p_T‖) and the rotation angle of D
  (rad, in [0, π]).

Modes: ``"pose"`` uses all six rows; ``"position"`` the Cayley-n coordinates of the
translation of D alone, e⁰ = p_D/(2n) (a pure translation's coordinates, exact), with
ṗ_D = R_D v_LOCAL; ``"orientation"`` the real part e = tan(θ/2n) u (which depends on the
rotation of D only) with the real block of dcay_n⁻ᵀ on ω_LOCAL.
"""

from __future__ import annotations

import numpy as np

from .. import _compiled
from ..cayley import fast as _cayley_fast
from ..cayley.fast import cayley_inverse_arrays
from ..kinematics import fast as _tangent_fast
from ..kinematics.fast import dcay_inv_apply_arrays
from ..quaternion import real as rq

__all__ = ["MODES", "relative_pose", "residual", "mode_residual", "pose_errors",
           "residual_jacobian", "rows", "translation", "other_half_turn"]

MODES = ("pose", "position", "orientation")
_CONJ = np.array([1.0, -1.0, -1.0, -1.0])


def rows(mode: str) -> slice:
    """The rows of the (N, 6) residual [e⁰; e] that ``mode`` drives to zero."""
    return {"pose": slice(0, 6), "position": slice(0, 3), "orientation": slice(3, 6)}[mode]


def relative_pose(tr, ts, xr, xs):
    """(r, s) ``(N, 4)`` of D = T* ⊗ X for unit dual quaternions T = tr + ε ts, X = xr + ε xs."""
    tc, tsc = tr * _CONJ, ts * _CONJ
    return rq.hamilton(tc, xr), rq.hamilton(tc, xs) + rq.hamilton(tsc, xr)


def _pad(a: np.ndarray, k: int, fill: float) -> np.ndarray:
    """``a`` with rows appended up to k rows (filled with ``fill``)."""
    if a.shape[0] >= k:
        return a
    out = np.full((k,) + a.shape[1:], fill)
    out[: a.shape[0]] = a
    return out


def residual(dr, ds, n: int) -> np.ndarray:
    """``(N, 6)`` Cayley-n coordinates [e⁰; e] of D on the automatic branch (module doc).

    Small batches are padded with identities up to the compiled conversion's minimum batch
    (the numpy reference it falls back to costs ≈ 0.4 ms a call, the kernel µs)."""
    N = dr.shape[0]
    k = _cayley_fast.MIN_BATCH if _compiled.numba_available() else 0
    if N < k:
        dr = _pad(dr, k, 0.0)
        dr[N:, 0] = 1.0
        ds = _pad(ds, k, 0.0)
    vr, vd = cayley_inverse_arrays(dr, ds, n, check=False)
    return np.concatenate([vd[:N], vr[:N]], axis=-1)


def other_half_turn(e: np.ndarray) -> np.ndarray:
    """``(N, 6)`` the coordinates [e⁰′; e′] of the same half-turn pose read with the opposite
    axis: at a rotation angle of exactly π, (π, **u**) and (π, −**u**) are one rotation, and
    the residual's automatic branch picks **u** by the sign convention alone. With
    **e** = tan(**α**/2n)**u**, **α** = π + εd and û = e/|e|: e′ = −e and
    e⁰′ = −e⁰ + 2(e⁰·û)û (the dual angle's dual part d = p·u changes sign with the axis)."""
    er, ed = e[:, 3:], e[:, :3]
    u = er / np.maximum(np.linalg.norm(er, axis=1, keepdims=True), 1e-300)
    return np.concatenate([-ed + 2.0 * np.einsum("ki,ki->k", ed, u)[:, None] * u, -er], axis=1)


def mode_residual(e: np.ndarray, dr, ds, n: int, mode: str) -> np.ndarray:
    """``(N, m)`` what ``mode`` drives to zero: the pose residual [e⁰; e] (m = 6), the
    Cayley-n coordinates p_D/(2n) of D's translation alone (``"position"``), or e
    (``"orientation"``)."""
    if mode == "position":
        return translation(dr, ds) * (0.5 / n)
    return e[:, rows(mode)]


def translation(dr, ds) -> np.ndarray:
    """p = 2 s r* (vector part) ``(N, 3)`` of the poses r + εs."""
    return 2.0 * rq.hamilton(ds, dr * _CONJ)[..., 1:]


def pose_errors(dr, ds) -> tuple[np.ndarray, np.ndarray]:
    """(position error ‖p_D‖ in m, rotation angle of D in rad ∈ [0, π]), each ``(N,)``."""
    pos = np.linalg.norm(translation(dr, ds), axis=-1)
    ang = 2.0 * np.arctan2(np.linalg.norm(dr[..., 1:], axis=-1), np.abs(dr[..., 0]))
    return pos, ang


def mode_error(dr, ds, mode: str) -> np.ndarray:
    """``(N,)`` the error ``mode`` is judged by: max(position, angle), position, or angle."""
    pos, ang = pose_errors(dr, ds)
    if mode == "position":
        return pos
    if mode == "orientation":
        return ang
    return np.maximum(pos, ang)


def residual_jacobian(e: np.ndarray, J_local: np.ndarray, n: int, mode: str,
                      dr: np.ndarray | None = None) -> np.ndarray:
    """∂e/∂q ``(N, m, nv)`` of the mode's rows of the residual (module docstring).

    Args:
        e: ``(N, 6)`` the residual [e⁰; e].
        J_local: ``(N, 6, nv)`` the frame's LOCAL Jacobian, rows [v; ω] (Pinocchio's).
        n: the Cayley order.
        mode: one of :data:`MODES`.
        dr: ``(N, 4)`` the rotation of D (needed for ``"position"`` only).
    """
    if mode == "position":
        R = rq.rotation_matrix(dr)  # ṗ_D = R_D v_LOCAL, e⁰ = p_D / (2n)
        return np.matmul(R, J_local[:, :3, :]) * (0.5 / n)
    # columns of J as dual vectors ω + εv: real = angular rows, dual = linear rows
    xr = np.swapaxes(J_local[:, 3:, :], 1, 2)
    xd = np.swapaxes(J_local[:, :3, :], 1, 2)
    if mode == "orientation":
        xd = np.zeros_like(xd)
    N, nv = xr.shape[:2]
    k = -(-_tangent_fast.MIN_BATCH // max(nv, 1)) if _compiled.numba_available() else 0
    er, ed = e[:, None, 3:], e[:, None, :3]
    if N < k:
        er, ed, xr, xd = (_pad(a, k, 0.0) for a in (er, ed, xr, xd))
    cr, cd = dcay_inv_apply_arrays(er, ed, xr, xd, n, True, check=False)
    cr, cd = cr[:N], cd[:N]
    if mode == "orientation":
        return np.swapaxes(cr, 1, 2)
    return np.concatenate([np.swapaxes(cd, 1, 2), np.swapaxes(cr, 1, 2)], axis=1)
