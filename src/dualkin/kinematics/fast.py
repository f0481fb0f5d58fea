"""Fast batched tangent operators (numba, imported on first call; numpy fallback).

The compiled counterparts of :mod:`dualkin.kinematics.dcay` and
:mod:`dualkin.kinematics.dexp`, same arguments, same conventions, same results:

| fast | reference | operator |
| --- | --- | --- |
| :func:`dcay_fast` ``(v, n)`` | :func:`~dualkin.kinematics.dcay` | dcay_n (Eq. 88), **ω** = dcay_n **v̇** |
| :func:`dcay_body_fast` | :func:`~dualkin.kinematics.dcay_body` | dcay_nᵀ, **ω**_B = dcay_nᵀ **v̇** |
| :func:`dcay_inv_fast` | :func:`~dualkin.kinematics.dcay_inv` | dcay_n⁻¹ (Eq. 89) |
| :func:`dcay_inv_body_fast` | :func:`~dualkin.kinematics.dcay_inv_body` | dcay_n^{−T} |
| :func:`dexp_fast` ``(a)`` | :func:`~dualkin.kinematics.dexp` | dexp_**a** (Eq. 82) |
| :func:`dexp_body_fast` | :func:`~dualkin.kinematics.dexp_body` | dexp_**a**ᵀ (block = ``pin.Jexp6``) |
| :func:`dexp_inv_fast` | :func:`~dualkin.kinematics.dexp_inv` | dexp_**a**⁻¹ (Eq. 84) |
| :func:`dexp_inv_body_fast` | :func:`~dualkin.kinematics.dexp_inv_body` | dexp_**a**^{−T} (block = ``pin.Jlog6``) |
| :func:`dcay_inv_apply_fast` ``(v, n, twist, frame)`` | :func:`dualkin.kinematics.dcay.dcay_inv_apply` | **v̇** = dcay_n⁻¹**ω** / dcay_n^{−T}**ω**_B (Eq. 87) |
| :func:`dexp_inv_apply_fast` ``(a, twist, frame)`` | ``dexp_inv_axial(a).apply`` / ``.apply_transpose`` | **ȧ** = dexp⁻¹**ω** / dexp^{−T}**ω**_B (Eq. 83, 85) |

The tensor functions return a :class:`~dualkin.algebra.DualTensor` of the batch shape of
their argument (any, ``()`` included); the apply functions a
:class:`~dualkin.algebra.DualVector` of the broadcast batch shape, and
:func:`dcay_inv_apply_arrays` the same on raw arrays (the integrators' right-hand side).
Any order n ≥ 1, with the reference's scalars p_n, q_n, r_n, s_n evaluated the reference's
way (:mod:`dualkin.kinematics.polynomials`: bounded for every n and |**v**|, exact at pure
translations, stable at **v** → 0).

Checks: the types, n and ``frame`` as the reference checks them (same exceptions and
messages); with ``check=True`` (default) the inverse operators raise the reference's
``ValueError`` at its singular points — dcay_n⁻¹ where q_n = 0 (for n ≥ 3 at
|Re **v**| = tan(π/n)), and in the apply form also where the chart margin vanishes
(|**v**| → ∞), dexp⁻¹ at |Re **a**| = 2kπ. The kernel flags every block with a pose within a
slightly wider tolerance of those sets (or with an angle beyond the trusted range of its
sincos) and those poses are recomputed by the reference itself, so the decision and the
message are the reference's. ``check=False`` skips the singular-set test (results there
are infinite or NaN).

Below :data:`MIN_BATCH` poses, without numba (with a one-time ``RuntimeWarning``), or for
Cayley orders n ≥ 516 (whose r_n, s_n coefficients overflow a float: the reference's own
polynomial branch raises ``OverflowError`` there), the reference functions run. numba is
never imported by ``import dualkin`` nor by importing this module
(tests/test_fast_tangent.py checks ``sys.modules``). Results are fresh arrays. The kernel,
its blocks and its accuracy: :mod:`dualkin.kinematics._fast_kernels`; the blocks are cut
among threads by :func:`dualkin._threads.run_blocks`.

Agreement with the reference (tests/test_fast_tangent.py): ≤ 4.2e-15 scale-relative per
pose on principal-chart coordinates (n = 1 … 8, 50), ≤ 1.6e-15 for dexp/dexp⁻¹; near the
singular sets within 1.1e-15·κ of the reference's own condition number κ. Speed:
``dualkin bench --tangent`` (benchmarks/README.md).
"""

from __future__ import annotations

import contextlib
import importlib
from functools import lru_cache

import numpy as np

from .. import _compiled
from ..algebra import DualTensor, DualVector
from ..algebra.even import half_cot_coefficient
from ..cayley.polynomials import check_order
from .axial import AxialTensor, constant
from .frames import check_frame
from .polynomials import cayley_scalars, tangent_coefficients

# the reference modules (``from . import dcay`` would give the function the package exports)
_dcay_ref = importlib.import_module(".dcay", __package__)
_dexp_ref = importlib.import_module(".dexp", __package__)

__all__ = [
    "MIN_BATCH",
    "dcay_body_fast",
    "dcay_fast",
    "dcay_inv_apply_arrays",
    "dcay_inv_apply_fast",
    "dcay_inv_body_fast",
    "dcay_inv_fast",
    "dexp_body_fast",
    "dexp_fast",
    "dexp_inv_apply_fast",
    "dexp_inv_body_fast",
    "dexp_inv_fast",
]

#: below this many poses the reference functions run. Once loaded, the kernel is faster at
#: every size (one pose: 31 µs against 150 µs for the reference, measured), but its first
#: call imports numba and loads the compiled kernel (≈ 1 s), which small one-off batches
#: are spared
MIN_BATCH = 64

#: kernel kinds (the numbering of :mod:`._fast_kernels`)
_DCAY, _DCAY_INV, _DEXP, _DEXP_INV = 0, 1, 2, 3

#: flagging tolerances of the kernel, wider than the reference's own decision thresholds
#: (|nφ − mπ| ≤ 1e-13; chart margin ≤ 2n·1e-13; |θ − 2kπ| ≤ 1e-12·max(1, θ)) by more than the
#: few ulp by which the kernel's φ, θ can differ from the reference's
_TOL_DCAY_INV = 2e-13
_TOL_DCAY_INV_MARGIN = 1e-12
_TOL_DEXP_INV = 2e-12

#: n above which nφ may leave the trusted range of the kernel's sincos (the reference runs)
_MAX_ORDER = 2**38

#: blocks (of 64 poses) a thread gets at least: handing a range to a pool thread costs
#: ≈ 100 µs here, so 2 threads pay from ≈ 2.5·10⁴ poses (measured, docs/performance.md §4)
_MIN_BLOCKS = 192

_CALLED = False  # whether the kernel was called in this process (the first goes via `compiling`)


def _require_dexp_vector(a) -> DualVector:
    if not isinstance(a, DualVector):
        raise TypeError(f"a must be a DualVector (dual Euler vector), got {type(a).__name__}")
    return a


# --- the reference, as the fallback and for flagged poses ---------------------------------
def _reference_axial(kind: int, v: DualVector, n: int, check: bool):
    """The reference's AxialTensor of ``kind`` (``check=False``: the same without the test)."""
    if kind == _DCAY:
        return _dcay_ref.dcay_axial(v, n)
    if kind == _DEXP:
        return _dexp_ref.dexp_axial(v)
    if check:
        return _dcay_ref.dcay_inv_axial(v, n) if kind == _DCAY_INV else _dexp_ref.dexp_inv_axial(v)
    Y = v.squared_norm()
    if kind == _DCAY_INV:  # dcay_inv_axial without check_dcay_invertible
        S = cayley_scalars(Y, n)
        inv_q = _dcay_ref._reciprocal(S["Q"])
        return AxialTensor(S["P"] * inv_q * 0.5, constant(-0.5, Y), S["s"] * inv_q * (0.5 / n), v)
    c3 = half_cot_coefficient(Y)  # dexp_inv_axial without check_dexp_invertible
    return AxialTensor(1.0 - c3 * Y, constant(-0.5, Y), c3, v)


def _reference_tensor(kind, vr, vd, n, body, check):
    ax = _reference_axial(kind, DualVector._new(vr, vd), n, check)
    T = (ax.T if body else ax).tensor()
    return T.real, T.dual


def _reference_apply(kind, vr, vd, xr, xd, n, body, check):
    if kind == _DCAY_INV and check:
        real, dual, _ = _dcay_ref.dcay_inv_kernel(vr, vd, xr, xd, n, body)
        return real, dual
    ax = _reference_axial(kind, DualVector._new(vr, vd), n, check)
    x = DualVector._new(xr, xd)
    out = ax.apply_transpose(x) if body else ax.apply(x)
    return out.real, out.dual


# --- kernel data ----------------------------------------------------------------------------
@lru_cache(maxsize=64)
def _cayley_data(n: int):
    """(r_n, s_n) coefficients as the float arrays the reference's Horner rule uses, or None
    where one does not fit a float (n ≥ 516): the reference then runs, and raises its
    ``OverflowError`` exactly when a pose needs the polynomials (|v|² < 1/n)."""
    c = tangent_coefficients(n)
    try:
        return (np.array([float(x) for x in c.r], dtype=np.float64),
                np.array([float(x) for x in c.s], dtype=np.float64))
    except OverflowError:
        return None


@lru_cache(maxsize=2)
def _even_data(kind: int):
    """(6, T) Taylor rows (value, derivative) of the even functions of ``kind``, series_below."""
    from ..algebra import even

    funs = ((even.half_cot_coefficient,) if kind == _DEXP_INV else
            (even.sinc_sqrt, even.one_minus_cos_over_s, even.theta_minus_sin_over_theta3))
    below = {f.series_below for f in funs}
    if len(below) != 1:  # pragma: no cover - the kernel takes one switch point
        raise NotImplementedError("the even functions of one operator must share series_below")
    width = max(len(f.coefficients) for f in funs)
    rows = np.zeros((6, width))
    for j, f in enumerate(funs):
        c = f.coefficients
        k = np.arange(1, len(c))
        rows[2 * j, : len(c)] = c
        rows[2 * j + 1, : len(c) - 1] = c[1:] * k  # as EvenFunction._series_derivative
    return rows, float(below.pop())


_NO_POLY = np.zeros(1)


def _flat(real, dual, batch):
    r = np.ascontiguousarray(np.broadcast_to(np.asarray(real, dtype=np.float64), batch + (3,)))
    d = np.ascontiguousarray(np.broadcast_to(np.asarray(dual, dtype=np.float64), batch + (3,)))
    return r.reshape(-1, 3), d.reshape(-1, 3)


def _run(kind, n, body, check, vr, vd, xr, xd, threads):
    """Run the kernel over flat ``(N, 3)`` arrays; returns (out_r, out_d, flagged rows)."""
    global _CALLED
    from .._threads import run_blocks
    from . import _fast_kernels as K

    if kind in (_DCAY, _DCAY_INV):
        rc, sc = _cayley_data(n)
        ec, below = np.zeros((6, 1)), 1.0
        tol = (_TOL_DCAY_INV_MARGIN if xr.shape[0] else _TOL_DCAY_INV) + 2e-15 * n
    else:
        rc = sc = _NO_POLY
        ec, below = _even_data(kind)
        tol = _TOL_DEXP_INV
    N = vr.shape[0]
    width = 3 if xr.shape[0] else 9
    out_r = np.empty((N, width))
    out_d = np.empty((N, width))
    bad = np.zeros((N + K.B - 1) // K.B, dtype=np.int8)
    args = (kind, n, -1.0 if body else 1.0, bool(check and kind in (_DCAY_INV, _DEXP_INV)),
            tol, rc, sc, ec, below, vr, vd, xr, xd, out_r, out_d, bad)
    with contextlib.nullcontext() if _CALLED else _compiled.compiling("tangent-operator kernels"):
        run_blocks(K.tangent_blocks, bad.size, *args, nthreads=threads, min_blocks=_MIN_BLOCKS)
    _CALLED = True
    rows = np.flatnonzero(np.repeat(bad, K.B)[:N]) if bad.any() else None
    return out_r, out_d, rows


def _use_kernel(N: int, n: int, cayley: bool) -> bool:
    if N < MIN_BATCH or n > _MAX_ORDER or (cayley and _cayley_data(n) is None):
        return False
    if not _compiled.numba_available():
        _compiled.warn_numpy_fallback("dualkin.kinematics.fast")
        return False
    return True


def _tensor(kind, v, n, body, check, threads) -> DualTensor:
    batch = v.batch_shape
    vr, vd = _flat(v.real, v.dual, batch)
    N = vr.shape[0]
    if not _use_kernel(N, n, kind in (_DCAY, _DCAY_INV)):
        real, dual = _reference_tensor(kind, vr, vd, n, body, check)
    else:
        empty = np.empty((0, 3))
        real, dual, rows = _run(kind, n, body, check, vr, vd, empty, empty, threads)
        if rows is not None:  # the reference decides (and raises where it does)
            r, d = _reference_tensor(kind, vr[rows], vd[rows], n, body, check)
            real[rows], dual[rows] = r.reshape(-1, 9), d.reshape(-1, 9)
    return DualTensor._new(real.reshape(batch + (3, 3)), dual.reshape(batch + (3, 3)))


def _apply(kind, vr, vd, xr, xd, n, body, check, threads):
    batch = np.broadcast_shapes(np.shape(vr)[:-1], np.shape(vd)[:-1], np.shape(xr)[:-1],
                                np.shape(xd)[:-1])
    vr, vd = _flat(vr, vd, batch)
    xr, xd = _flat(xr, xd, batch)
    N = vr.shape[0]
    if not _use_kernel(N, n, kind in (_DCAY, _DCAY_INV)):
        real, dual = _reference_apply(kind, vr, vd, xr, xd, n, body, check)
    else:
        real, dual, rows = _run(kind, n, body, check, vr, vd, xr, xd, threads)
        if rows is not None:
            real[rows], dual[rows] = _reference_apply(kind, vr[rows], vd[rows], xr[rows],
                                                      xd[rows], n, body, check)
    return real.reshape(batch + (3,)), dual.reshape(batch + (3,))


# --- public functions -------------------------------------------------------------------------
def dcay_fast(v: DualVector, n: int, *, threads: int | None = None) -> DualTensor:
    """dcay_n(**v**) (Eq. 88), spatial: **ω** = dcay_n **v̇**; as :func:`~dualkin.kinematics.dcay`.

    Args:
        v: Cayley-n coordinates, batch shape ``B``.
        n: the order, an integer ≥ 1.
        threads: threads sharing the call (default :func:`dualkin._threads.threads`).

    Returns:
        DualTensor of batch shape ``B``.
    """
    v = _dcay_ref._require_vector(v)
    return _tensor(_DCAY, v, check_order(n), False, True, threads)


def dcay_body_fast(v: DualVector, n: int, *, threads: int | None = None) -> DualTensor:
    """dcay_n(**v**)ᵀ: **ω**_B = dcay_nᵀ **v̇**; as :func:`~dualkin.kinematics.dcay_body`."""
    v = _dcay_ref._require_vector(v)
    return _tensor(_DCAY, v, check_order(n), True, True, threads)


def dcay_inv_fast(v: DualVector, n: int, *, check: bool = True,
                  threads: int | None = None) -> DualTensor:
    """dcay_n⁻¹(**v**) (Eq. 89): **v̇** = dcay_n⁻¹ **ω**; as :func:`~dualkin.kinematics.dcay_inv`.

    ``ValueError`` where q_n = 0 (the reference's check and message) unless ``check=False``.
    """
    v = _dcay_ref._require_vector(v)
    return _tensor(_DCAY_INV, v, check_order(n), False, check, threads)


def dcay_inv_body_fast(v: DualVector, n: int, *, check: bool = True,
                       threads: int | None = None) -> DualTensor:
    """dcay_n^{−T}(**v**): **v̇** = dcay_n^{−T} **ω**_B; as :func:`~dualkin.kinematics.dcay_inv_body`."""
    v = _dcay_ref._require_vector(v)
    return _tensor(_DCAY_INV, v, check_order(n), True, check, threads)


def dexp_fast(a: DualVector, *, threads: int | None = None) -> DualTensor:
    """dexp_**a** (Eq. 82), spatial: **ω** = dexp_**a** **ȧ**; as :func:`~dualkin.kinematics.dexp`."""
    return _tensor(_DEXP, _require_dexp_vector(a), 1, False, True, threads)


def dexp_body_fast(a: DualVector, *, threads: int | None = None) -> DualTensor:
    """dexp_**a**ᵀ: **ω**_B = dexp_**a**ᵀ **ȧ** (block = ``pin.Jexp6``); as ``dexp_body``."""
    return _tensor(_DEXP, _require_dexp_vector(a), 1, True, True, threads)


def dexp_inv_fast(a: DualVector, *, check: bool = True,
                  threads: int | None = None) -> DualTensor:
    """dexp_**a**⁻¹ (Eq. 84): **ȧ** = dexp⁻¹ **ω**; ``ValueError`` at |Re **a**| = 2kπ (k ≥ 1)."""
    return _tensor(_DEXP_INV, _require_dexp_vector(a), 1, False, check, threads)


def dexp_inv_body_fast(a: DualVector, *, check: bool = True,
                       threads: int | None = None) -> DualTensor:
    """dexp_**a**^{−T}: **ȧ** = dexp^{−T} **ω**_B (block = ``pin.Jlog6``); as ``dexp_inv_body``."""
    return _tensor(_DEXP_INV, _require_dexp_vector(a), 1, True, check, threads)


def _require_twist(twist) -> DualVector:
    if not isinstance(twist, DualVector):
        raise TypeError(f"twist must be a DualVector ω + εv, got {type(twist).__name__}")
    return twist


def dcay_inv_apply_fast(v: DualVector, n: int, twist: DualVector, frame: str = "spatial", *,
                        check: bool = True, threads: int | None = None) -> DualVector:
    """**v̇** = dcay_n⁻¹(**v**) **ω** (spatial) or dcay_n^{−T}(**v**) **ω**_B (body), Eq. (87).

    As :func:`dualkin.kinematics.dcay.dcay_inv_apply`: **v** and ``twist`` broadcast;
    ``ValueError`` where q_n = 0 or the chart margin vanishes, unless ``check=False``.
    """
    v = _dcay_ref._require_vector(v)
    n = check_order(n)
    twist = _require_twist(twist)
    body = check_frame(frame) == "body"
    real, dual = _apply(_DCAY_INV, v.real, v.dual, twist.real, twist.dual, n, body, check,
                        threads)
    return DualVector._new(real, dual)


def dcay_inv_apply_arrays(vr, vd, xr, xd, n: int, body: bool = False, *, check: bool = True,
                          threads: int | None = None):
    """(real, dual) of dcay_n⁻¹**x** (or dcay_n^{−T}**x** if ``body``) on raw ``(…, 3)`` arrays.

    The arrays broadcast; the values and errors of :func:`dcay_inv_apply_fast` (without the
    margin that :func:`dualkin.kinematics.dcay.dcay_inv_kernel` also returns).
    """
    return _apply(_DCAY_INV, vr, vd, xr, xd, check_order(n), bool(body), check, threads)


def dexp_inv_apply_fast(a: DualVector, twist: DualVector, frame: str = "spatial", *,
                        check: bool = True, threads: int | None = None) -> DualVector:
    """**ȧ** = dexp_**a**⁻¹ **ω** (spatial, Eq. 83) or dexp_**a**^{−T} **ω**_B (body, Eq. 85).

    The reference is ``dexp_inv_axial(a).apply(twist)`` / ``.apply_transpose(twist)``;
    ``ValueError`` at |Re **a**| = 2kπ (k ≥ 1) unless ``check=False``.
    """
    a = _require_dexp_vector(a)
    twist = _require_twist(twist)
    body = check_frame(frame) == "body"
    real, dual = _apply(_DEXP_INV, a.real, a.dual, twist.real, twist.dual, 1, body, check,
                        threads)
    return DualVector._new(real, dual)


# --- measurement (dualkin bench, benchmarks/tangent_fast.py) -----------------------------------
#: the operators :func:`tangent_rows` times by default (the names of the reference functions)
