"""numba helpers of the compiled kernels (imports numba: import it lazily, never from
``dualkin/__init__``): a vectorisable ``sincos`` and ``atan2``, ``fma``, the wide-vector hint.

numba finds no SVML here, so a loop calling ``np.sin``/``np.cos`` stays scalar (≈ 10 ns a
call, docs/performance.md). :func:`sincos` is branch-free code that LLVM vectorises:

* range reduction x = k·π/2 + y by fused multiply-adds with π/2 split into three doubles
  (``_PIO2_1 + _PIO2_2 + _PIO2_3``); the first step is exact (the difference is a
  multiple of 2⁻⁵² below 1, or Sterbenz for |k| = 1), so y carries one or two roundings;
* the minimax polynomials of fdlibm/musl (``__sin``, ``__cos`` on |y| ≤ π/4) without the
  argument-tail terms (half an ulp given up for a quarter fewer operations), cos with
  musl's compensated 1 − z/2;
* the quadrant k mod 4 by selects.

Measured against 80-bit ``np.sin``/``np.cos`` of ``np.longdouble`` (tests/test_fast_trig.py):
≤ 1.5 ulp for every |x| ≤ 10¹² tried (glibc's own: ≤ 0.52), ≈ 1.2 ns a pair vectorised
against ≈ 20 ns for ``np.sin`` + ``np.cos``. Beyond :data:`SINCOS_LIMIT` (2⁴⁰ rad) it is not
trusted: the kernels flag such elements and the numpy reference recomputes them.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.extending import intrinsic

__all__ = [
    "ATAN_COEFFICIENTS",
    "SINCOS_LIMIT",
    "atan2_nonneg",
    "fma",
    "prefer_wide_vectors",
    "sincos",
]

#: fastmath flags of every kernel: only FMA contraction (a·b + c rounded once), never
#: reassociation, so compensated sums (the reduction tail here) stay exact
_FM = {"contract"}

#: |x| above which :func:`sincos` is not trusted (the kernels fall back, see module doc)
SINCOS_LIMIT = 2.0**40

_INVPIO2 = 6.36619772367581382433e-01
# π/2 = _PIO2_1 + _PIO2_2 + _PIO2_3 (three doubles, 159 bits)
_PIO2_1 = 1.5707963267948966
_PIO2_2 = 6.123233995736766e-17
_PIO2_3 = -1.4973849048591698e-33

# fdlibm / musl __sin and __cos minimax coefficients on [-π/4, π/4]
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11


@intrinsic
def fma(typingctx, a, b, c):
    """a·b + c with one rounding (``llvm.fma.f64``; a hardware FMA on x86-64 with FMA3)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return sig, codegen


@intrinsic
def prefer_wide_vectors(typingctx):
    """Mark the calling function ``"prefer-vector-width"="512"`` (an LLVM function attribute).

    LLVM's default for Intel server CPUs is 256-bit vectors even where AVX-512 exists;
    this CPU (``emeraldrapids``) runs the kernels' loops ≈ 1.8× faster with 512-bit
    ones (sincos: 1.15 vs 2.1 ns, measured). The attribute is a tuning hint, harmless on
    CPUs without AVX-512. llvmlite only lets known attribute names through its ``add``,
    so the string attribute is added to the underlying set directly; should that ever
    fail the function is simply compiled with the default width.
    """
    sig = types.none()

    def codegen(context, builder, signature, args):
        try:
            set.add(builder.function.attributes, '"prefer-vector-width"="512"')
        except Exception:  # noqa: BLE001 - a tuning hint only  # pragma: no cover
            pass
        return context.get_dummy_value()

    return sig, codegen


@njit(cache=True, inline="always", fastmath=_FM, error_model="numpy")
def sincos(x):
    """(sin x, cos x) of a float64, ≤ 1 ulp for |x| ≤ SINCOS_LIMIT; branch-free."""
    fn = np.rint(x * _INVPIO2)
    r1 = fma(-fn, _PIO2_1, x)  # exact (see module docstring)
    y = fma(-fn, _PIO2_2, r1) - fn * _PIO2_3
    z = y * y
    ws = z * z
    rs = _S2 + z * (_S3 + z * _S4) + z * ws * (_S5 + z * _S6)
    s = y + (z * y) * (_S1 + z * rs)
    rc = z * (_C1 + z * (_C2 + z * _C3)) + ws * ws * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    wc = 1.0 - hz
    c = wc + (((1.0 - wc) - hz) + z * rc)
    k = np.int64(fn)
    swap = (k & 1) != 0
    sn = c if swap else s
    cs = s if swap else c
    sn = -sn if (k & 2) != 0 else sn
    cs = -cs if ((k + 1) & 2) != 0 else cs
    return sn, cs


# fdlibm atan: minimax on |x| < 7/16 and the split constants of π/4, π/2
_AT = (
    3.33333333333329318027e-01,
    -1.99999999998764832476e-01,
    1.42857142725034663711e-01,
    -1.11111104054623557880e-01,
    9.09088713343650656196e-02,
    -7.69187620504482999495e-02,
    6.66107313738753120669e-02,
    -5.83357013379057348645e-02,
    4.97687799461593236017e-02,
    -3.65315727442169155270e-02,
    1.62858201153657823623e-02,
)
#: the fdlibm atan coefficients (shared with dualkin.kinematics._fast_kernels)
ATAN_COEFFICIENTS = _AT
_PIO4_HI = 7.85398163397448278999e-01
_PIO4_LO = 3.06161699786838301793e-17
_PIO2_HI = 1.57079632679489655800e00
_PIO2_LO = 6.12323399573676603587e-17
_TAN_PI8 = 0.41421356237309503


@njit(cache=True, inline="always", fastmath=_FM, error_model="numpy")
def atan2_nonneg(y, x):
    """atan2(y, x) ∈ [0, π/2] for y, x ≥ 0 (0 when both are 0); branch-free, a few ulp.

    z = min/max ∈ [0, 1], reduced to |z'| ≤ tan(π/8) by atan z = π/4 + atan((z − 1)/(z + 1)),
    fdlibm's polynomial, then π/2 − · when y > x.
    """
    swap = y > x
    num = x if swap else y
    den = y if swap else x
    den = den if den > 0.0 else 1.0
    z = num / den
    big = z > _TAN_PI8
    zr = (z - 1.0) / (z + 1.0) if big else z
    z2 = zr * zr
    w = z2 * z2
    s1 = z2 * (_AT[0] + w * (_AT[2] + w * (_AT[4] + w * (_AT[6] + w * (_AT[8] + w * _AT[10])))))
    s2 = w * (_AT[1] + w * (_AT[3] + w * (_AT[5] + w * (_AT[7] + w * _AT[9]))))
    at = zr - zr * (s1 + s2)
    res = _PIO4_HI + (at + _PIO4_LO) if big else at
    return (_PIO2_HI - res) + _PIO2_LO if swap else res
