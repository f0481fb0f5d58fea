"""One bound-constrained damped least-squares (Levenberg–Marquardt) step, batched.

One job: given the residual r ``(N, m)``, its Jacobian A ``(N, m, nv)`` (both already
weighted), the damping λ ``(N,)`` and the tangent bounds of every coordinate at the current
q (``room_low`` ≤ dq ≤ ``room_high``, i.e. lower − q and upper − q, ±inf where none), return

    dq = −A_Fᵀ (A_F A_Fᵀ + λ I)⁻¹ r,

the minimiser of ‖r + A dq‖² + λ‖dq‖² over the *free* coordinates F (A_F: A with the other
columns zeroed). A coordinate leaves F when it sits at a bound (within ``at_bound``) and the
step pushes it outward; the step is then solved again (an active-set pass, at most
``passes`` times), and finally clipped into the bounds, which is the projection of a
projected Levenberg–Marquardt step. The linear system is m × m (6 rows per frame, 3 in the
position and orientation modes) whatever nv is. The numba kernel
(:mod:`dualkin.ik._kernels`) runs the same step per target by Cholesky; this numpy code is
its reference (LU).
"""

from __future__ import annotations

import contextlib

import numpy as np

from .. import _compiled

_CALLED = False  # the kernel ran once in this process (the first call may compile it)

__all__ = ["bounded_step"]


def _solve(A: np.ndarray, r: np.ndarray, lam: np.ndarray) -> np.ndarray:
    m = A.shape[1]
    M = np.matmul(A, np.swapaxes(A, 1, 2))
    M[:, np.arange(m), np.arange(m)] += lam[:, None]
    y = np.linalg.solve(M, r[:, :, None])
    return -np.matmul(np.swapaxes(A, 1, 2), y)[:, :, 0]


def bounded_step(A: np.ndarray, r: np.ndarray, lam: np.ndarray, room_low: np.ndarray,
                 room_high: np.ndarray, *, at_bound: float = 1e-12, passes: int = 3,
                 compiled: bool | None = None) -> np.ndarray:
    """The projected, bound-constrained damped least-squares step ``(N, nv)`` (module doc).

    ``compiled``: run the numba kernel (:mod:`dualkin.ik._kernels`, Cholesky) instead of the
    numpy code (LU); None: the kernel whenever numba can be imported.
    """
    if compiled is None:
        compiled = _compiled.numba_available()
    if compiled:
        global _CALLED
        from ._kernels import bounded_steps

        out = np.empty((A.shape[0], A.shape[2]))
        args = (np.ascontiguousarray(A), np.ascontiguousarray(r),
                np.ascontiguousarray(lam, dtype=np.float64), np.ascontiguousarray(room_low),
                np.ascontiguousarray(room_high), float(at_bound), int(passes), out)
        with contextlib.nullcontext() if _CALLED else _compiled.compiling("the IK step kernel"):
            bounded_steps(*args)
        _CALLED = True
        return out
    dq = _solve(A, r, lam)
    low = room_low >= -at_bound   # at (or beyond) the lower bound
    high = room_high <= at_bound  # at the upper bound
    blocked = np.zeros(dq.shape, dtype=bool)
    for _ in range(passes):
        push = (low & (dq < 0.0)) | (high & (dq > 0.0))
        new = push & ~blocked
        if not new.any():
            break
        blocked |= new
        rows = np.flatnonzero(new.any(axis=1))
        Af = A[rows] * ~blocked[rows][:, None, :]
        dq[rows] = _solve(Af, r[rows], lam[rows])
        dq[rows] *= ~blocked[rows]
    return np.clip(dq, room_low, room_high)

