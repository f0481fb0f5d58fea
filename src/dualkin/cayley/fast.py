"""Fast batched Cayley-n conversions (numba, imported on first call; numpy fallback).

* :func:`cayley_fast` ``(v, n)`` — the unit dual quaternion cay_{n/2}(**v**) of Cayley-n
  coordinates (Eq. 46/50), any n ≥ 1; same algorithm and result as
  :func:`dualkin.cayley.cayley`.
* :func:`cayley_inverse_fast` ``(q, n)`` — the principal-branch coordinates
  **v**₀ = tan(**α**/2n) **u** (Eq. 47, branch 0, which ``branch="auto"`` also picks for
  every pose), any n ≥ 1; same result as :func:`dualkin.cayley.cayley_inverse`.

Both take :class:`~dualkin.algebra.DualVector` / :class:`~dualkin.quaternion.DualQuaternion`
of any batch shape, or raw arrays (``real``, ``dual``) via :func:`cayley_arrays` /
:func:`cayley_inverse_arrays`, and return the same types, in fresh arrays. They run the
kernels of :mod:`dualkin.cayley._fast_kernels` (blocks of 256 poses, vectorised sincos/atan2
from :mod:`dualkin._jit`, the blocks cut among threads by :func:`dualkin._threads.run_blocks`)
when numba is installed and the batch has at least :data:`MIN_BATCH` poses, else the
reference functions (without numba with a one-time ``RuntimeWarning``). numba is never
imported by ``import dualkin`` (tests/test_fast_conversions.py checks ``sys.modules``).

Agreement with the reference (tests/test_fast_conversions.py, 2·10⁴ poses including pure
translations, pure rotations, near-identity and near-half-turn rotations, n = 1 … 8):
coordinates ≤ 1e-14 scale-relative (measured ≤ 8e-16), poses ≤ 1e-14 relative to the size
of the coordinates they come from (near a pole of the chart, n = 1 with |v| ~ 10³, the
dual part is a difference of terms of that size in both codes; docs/maths.md §3.6). Inputs
are checked like the reference (unit dual quaternions, finite vectors) unless
``check=False``.

Speed (``dualkin bench --cayley``; 10⁶ poses, n = 3, 2 threads, two runs): inverse
(unchecked) 11.3–11.9 ms against 6.2–6.5 ms for SciPy's ``Rotation.as_mrp`` of 10⁶
rotations in the same run, forward 12.1–21.0 ms against 11.7–13.6 ms for ``from_mrp`` (the
upper figure pays the page faults of a fresh 64 MB result).
"""

from __future__ import annotations

import contextlib
from fractions import Fraction
from functools import lru_cache

import numpy as np

from .. import _compiled
from ..algebra import DualVector
from ..quaternion import DualQuaternion
from .polynomials import check_order

__all__ = [
    "MIN_BATCH",
    "cayley_arrays",
    "cayley_fast",
    "cayley_inverse_arrays",
    "cayley_inverse_fast",
]

#: below this many poses the reference functions are used (kernel start-up dominates)
MIN_BATCH = 256

#: blocks (of 256 poses) a thread gets at least: handing a range to a pool thread costs
#: ≈ 100 µs here, so 2 threads pay from ≈ 2.5·10⁴ poses (measured, docs/performance.md §4)
_MIN_BLOCKS = 48

_CALLED: set = set()  # kernels called once in this process (the first goes via `compiling`)


def _use_kernels(N: int) -> bool:
    if N < MIN_BATCH:
        return False
    if not _compiled.numba_available():
        _compiled.warn_numpy_fallback("dualkin.cayley.fast")
        return False
    return True


@lru_cache(maxsize=64)
def _g_series(n: int) -> np.ndarray:
    """Taylor coefficients in θ² of g(θ) = h'(θ)/sin θ, h = tan(θ/n)/sin θ (sympy-derived)."""
    N = Fraction(n)
    c = [
        (N**2 + 2) / (3 * N**3),
        (2 * N**4 + 5 * N**2 + 8) / (15 * N**5),
        2 * (5 * N**6 + 14 * N**4 + 35 * N**2 + 51) / (315 * N**7),
        (84 * N**8 + 250 * N**6 + 756 * N**4 + 1785 * N**2 + 2480) / (14175 * N**9),
    ]
    return np.array([float(x) for x in c])


def _run(kernel, N: int, threads: int | None, *args, poses_per_item: int = 1):
    """Run a block kernel over N items of ``poses_per_item`` poses each
    (``kernel(b0, b1, *args, bad)``); returns ``bad``, one entry per block of items."""
    from .._threads import run_blocks
    from ._fast_kernels import B

    bad = np.zeros((N + B - 1) // B, dtype=np.int8)
    first = kernel not in _CALLED
    min_blocks = max(1, -(-_MIN_BLOCKS // poses_per_item))
    with _compiled.compiling("Cayley-n kernels") if first else contextlib.nullcontext():
        run_blocks(kernel, bad.size, *args, bad, nthreads=threads, min_blocks=min_blocks)
    _CALLED.add(kernel)
    return bad


def _rows(bad: np.ndarray, N: int) -> np.ndarray:
    """The poses of the flagged blocks."""
    from ._fast_kernels import B

    return np.flatnonzero(np.repeat(bad, B)[:N])


def cayley_arrays(real, dual, n: int, *, threads: int | None = None):
    """cay_{n/2} of coordinates given as arrays ``real``, ``dual`` ``(*batch, 3)``.

    Returns ``(r, s)`` arrays ``(*batch, 4)`` (w, x, y, z): the unit dual quaternion r + εs.
    Raises ``ValueError`` where the reference would (a non-finite result: v too large).
    """
    n = check_order(n)
    real = np.asarray(real, dtype=np.float64)
    dual = np.asarray(dual, dtype=np.float64)
    batch = np.broadcast_shapes(real.shape[:-1], dual.shape[:-1])
    a = np.ascontiguousarray(np.broadcast_to(real, batch + (3,)).reshape(-1, 3))
    a0 = np.ascontiguousarray(np.broadcast_to(dual, batch + (3,)).reshape(-1, 3))
    N = a.shape[0]
    if not _use_kernels(N):
        from .transforms import cayley

        q = cayley(DualVector(a, a0), n)
        return q.real.reshape(batch + (4,)), q.dual.reshape(batch + (4,))
    from ._fast_kernels import cayley_forward

    out_r = np.empty((N, 4))
    out_d = np.empty((N, 4))
    bad = _run(cayley_forward, N, threads, a, a0, n, out_r, out_d)
    if bad.any():
        from .transforms import cayley

        rows = _rows(bad, N)
        q = cayley(DualVector(a[rows], a0[rows]), n)  # raises the reference's error
        out_r[rows], out_d[rows] = q.real, q.dual
    return out_r.reshape(batch + (4,)), out_d.reshape(batch + (4,))


def cayley_fast(v: DualVector, n: int, *, threads: int | None = None) -> DualQuaternion:
    """cay_{n/2}(**v**) (Eq. 46/50) for Cayley-n coordinates of any batch shape (see module)."""
    if not isinstance(v, DualVector):
        raise TypeError(f"cayley_fast: v must be a DualVector, got {type(v).__name__}")
    r, s = cayley_arrays(v.real, v.dual, n, threads=threads)
    return DualQuaternion._new(r, s)


def cayley_inverse_arrays(real, dual, n: int, *, check: bool = True,
                          threads: int | None = None):
    """Principal-branch Cayley-n coordinates of unit dual quaternions given as arrays.

    ``real``, ``dual`` ``(*batch, 4)`` (w, x, y, z); returns ``(v_real, v_dual)``
    ``(*batch, 3)``. ``check`` verifies the inputs are unit (as the reference does; in
    the kernel's pass over them, the numpy check only runs to report a pose it flags).
    """
    n = check_order(n)
    real = np.asarray(real, dtype=np.float64)
    dual = np.asarray(dual, dtype=np.float64)
    batch = np.broadcast_shapes(real.shape[:-1], dual.shape[:-1])
    # (N, K, 4): a short last batch axis (the joints of a robot result, whose arrays are
    # views with the configurations innermost in memory) is kept apart, so that such views
    # reach the kernel without a copy; the kernel's blocks run over N
    K = batch[-1] if len(batch) >= 2 and batch[-1] ** 2 <= int(np.prod(batch)) else 1
    qr = np.broadcast_to(real, batch + (4,)).reshape(-1, K, 4)
    qd = np.broadcast_to(dual, batch + (4,)).reshape(-1, K, 4)
    N = qr.shape[0] * K
    if not _use_kernels(N):
        from ..quaternion import check_unit
        from .transforms import cayley_inverse

        q = DualQuaternion(qr, qd)
        if check:
            check_unit(q, "q")
        v = cayley_inverse(q, n, 0)
        return v.real.reshape(batch + (3,)), v.dual.reshape(batch + (3,))
    from ..quaternion.dual_quaternion import UNIT_TOLERANCE
    from ._fast_kernels import cayley_inverse_principal

    out_r = np.empty(qr.shape[:2] + (3,))
    out_d = np.empty(qr.shape[:2] + (3,))
    # the kernel flags defects from just below the tolerance: check_unit then decides
    tol = UNIT_TOLERANCE * (1.0 - 1e-6) if check else -1.0
    bad = _run(cayley_inverse_principal, qr.shape[0], threads, qr, qd, n, _g_series(n), tol,
               out_r, out_d, poses_per_item=K)
    if check and (bad & 2).any():
        from ..quaternion import check_unit

        check_unit(DualQuaternion(qr.reshape(batch + (4,)), qd.reshape(batch + (4,))), "q")
    if (bad & 1).any():
        from .transforms import cayley_inverse

        rows = _rows(bad & 1, qr.shape[0])
        v = cayley_inverse(DualQuaternion(qr[rows], qd[rows]), n, 0)  # raises like the reference
        out_r[rows], out_d[rows] = v.real, v.dual
    return out_r.reshape(batch + (3,)), out_d.reshape(batch + (3,))


def cayley_inverse_fast(q: DualQuaternion, n: int, branch=0, *, check: bool = True,
                        threads: int | None = None) -> DualVector:
    """Cayley-n coordinates of poses (Eq. 47): the principal branch (``branch`` 0 or "auto").

    Other branches are delegated to :func:`dualkin.cayley.cayley_inverse`.
    """
    if not isinstance(q, DualQuaternion):
        raise TypeError(f"cayley_inverse_fast: q must be a DualQuaternion, got {type(q).__name__}")
    if not (isinstance(branch, str) and branch == "auto") and not (
        isinstance(branch, (int, np.integer)) and not isinstance(branch, bool) and branch == 0
    ):
        from .transforms import cayley_inverse

        return cayley_inverse(q, n, branch)
    vr, vd = cayley_inverse_arrays(q.real, q.dual, n, check=check, threads=threads)
    return DualVector._new(vr, vd)
