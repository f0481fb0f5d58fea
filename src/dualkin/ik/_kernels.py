"""numba kernel of :func:`dualkin.ik.step.bounded_step` (imports numba: loaded lazily by
that module when numba can be imported).

The same step as the numpy code, one target at a time in compiled code: the m × m system
(A_F A_Fᵀ + λI) y = r by Cholesky (it is symmetric positive definite for λ > 0), dq = −A_Fᵀy,
the active-set passes, the clip. The numpy version solves by LU, so the two agree to
rounding, not bit for bit (tests/test_ik.py compares them).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, error_model="numpy")
def bounded_steps(A, r, lam, low, high, at_bound, passes, out):  # pragma: no cover - compiled
    """out[i] = the bound-constrained damped least-squares step of target i (module doc)."""
    N, m, nv = A.shape
    M = np.empty((m, m))
    y = np.empty(m)
    free = np.empty(nv, dtype=np.bool_)
    for i in range(N):
        for j in range(nv):
            free[j] = True
        for _ in range(passes + 1):
            for a in range(m):
                for b in range(a + 1):
                    s = 0.0
                    for j in range(nv):
                        if free[j]:
                            s += A[i, a, j] * A[i, b, j]
                    M[a, b] = s
                M[a, a] += lam[i]
            for a in range(m):  # Cholesky, lower triangle in place
                for b in range(a + 1):
                    s = M[a, b]
                    for c in range(b):
                        s -= M[a, c] * M[b, c]
                    if a == b:
                        M[a, a] = np.sqrt(s) if s > 0.0 else 1e-300
                    else:
                        M[a, b] = s / M[b, b]
            for a in range(m):  # L z = r
                s = r[i, a]
                for c in range(a):
                    s -= M[a, c] * y[c]
                y[a] = s / M[a, a]
            for a in range(m - 1, -1, -1):  # Lᵀ y = z
                s = y[a]
                for c in range(a + 1, m):
                    s -= M[c, a] * y[c]
                y[a] = s / M[a, a]
            for j in range(nv):
                s = 0.0
                if free[j]:
                    for a in range(m):
                        s -= A[i, a, j] * y[a]
                out[i, j] = s
            changed = False
            for j in range(nv):
                if free[j] and ((low[i, j] >= -at_bound and out[i, j] < 0.0)
                                or (high[i, j] <= at_bound and out[i, j] > 0.0)):
                    free[j] = False
                    changed = True
            if not changed:
                break
        for j in range(nv):
            if out[i, j] < low[i, j]:
                out[i, j] = low[i, j]
            elif out[i, j] > high[i, j]:
                out[i, j] = high[i, j]
