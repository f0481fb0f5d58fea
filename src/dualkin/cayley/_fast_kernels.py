"""numba kernels of :mod:`dualkin.cayley.fast` (imports numba: loaded lazily by that module).

Both are block kernels ``kernel(b0, b1, *args)`` for :func:`dualkin._threads.run_blocks`:
they convert blocks ``b0 … b1 − 1`` of :data:`B` poses, each block through
structure-of-arrays scratch so that every inner loop is straight-line code over the block
that LLVM vectorises (docs/performance.md). ``bad[blk]`` is written by the one thread that
converts block ``blk``. The entry points are built by :func:`_build`, which closes over a
stamp of this file and of :mod:`dualkin._jit` (numba's cache key, :mod:`dualkin._compiled`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .. import _jit
from .._compiled import source_stamp
from .._jit import _FM, atan2_nonneg, prefer_wide_vectors, sincos

#: poses per block: 256 was 5–15 % faster than 64 on 10⁶ poses, 512 no faster than 256
B = 256

_SMALL = 0.01  # below this half-angle the dual coefficient g uses its series


@njit(cache=True, inline="always", error_model="numpy")
def _load_soa(xr, xd, s0, m, S):
    """S[j·B + t] = xr[s0 + t, j], then xd's columns (rows k … 2k − 1); k = 3 or 4.

    One pass over t with the components unrolled (vectorised with interleaved loads; a loop
    over j outside would make every row a strided gather, 2× slower).
    """
    ar = xr[s0 : s0 + m]
    ad = xd[s0 : s0 + m]
    if xr.shape[1] == 4:
        for t in range(m):
            S[t] = ar[t, 0]
            S[B + t] = ar[t, 1]
            S[2 * B + t] = ar[t, 2]
            S[3 * B + t] = ar[t, 3]
        for t in range(m):
            S[4 * B + t] = ad[t, 0]
            S[5 * B + t] = ad[t, 1]
            S[6 * B + t] = ad[t, 2]
            S[7 * B + t] = ad[t, 3]
    else:
        for t in range(m):
            S[t] = ar[t, 0]
            S[B + t] = ar[t, 1]
            S[2 * B + t] = ar[t, 2]
        for t in range(m):
            S[3 * B + t] = ad[t, 0]
            S[4 * B + t] = ad[t, 1]
            S[5 * B + t] = ad[t, 2]


@njit(cache=True, inline="always", error_model="numpy")
def _store_aos(O, yr, yd, s0, m):
    """yr[s0 + t, j] = O[j·B + t] (j < k), yd[s0 + t, j] = O[(k + j)·B + t]; k = 3 or 4."""
    br = yr[s0 : s0 + m]
    bd = yd[s0 : s0 + m]
    if yr.shape[1] == 4:
        for t in range(m):
            br[t, 0] = O[t]
            br[t, 1] = O[B + t]
            br[t, 2] = O[2 * B + t]
            br[t, 3] = O[3 * B + t]
        for t in range(m):
            bd[t, 0] = O[4 * B + t]
            bd[t, 1] = O[5 * B + t]
            bd[t, 2] = O[6 * B + t]
            bd[t, 3] = O[7 * B + t]
    else:
        for t in range(m):
            br[t, 0] = O[t]
            br[t, 1] = O[B + t]
            br[t, 2] = O[2 * B + t]
        for t in range(m):
            bd[t, 0] = O[3 * B + t]
            bd[t, 1] = O[4 * B + t]
            bd[t, 2] = O[5 * B + t]


@njit(cache=True, inline="always", fastmath=_FM, error_model="numpy")
def _not_unit(w, x, y, z, wd, xd, yd, zd, tol):
    """2 if r + εs is not unit within ``tol`` (no check for tol < 0), else 0; no sqrt."""
    rr = w * w + x * x + y * y + z * z
    rs = w * wd + x * xd + y * yd + z * zd
    ss = wd * wd + xd * xd + yd * yd + zd * zd
    off = (abs(rr - 1.0) > tol) | (rs * rs > tol * tol * max(1.0, ss))
    return 2 if (off & (tol >= 0.0)) else 0


@njit(cache=True, inline="always", fastmath=_FM, error_model="numpy")
def principal_low(w, x, y, z, wd, xd, yd, zd, n):
    """Principal Cayley-n coordinates of r + εs for n ≤ 2: v = q/w (n = 1, the Gibbs vector,
    Eq. 44) or q/(1 + w) (n = 2, the modified Rodrigues vector, Eq. 39), in dual arithmetic
    after the canonical sign; a 7-tuple (v, v⁰, flag 1 on the singular set / not finite)."""
    first = x if x != 0.0 else (y if y != 0.0 else z)
    f = -1.0 if ((w < 0.0) or (w == 0.0 and first < 0.0)) else 1.0
    den = f * w if n == 1 else 1.0 + f * w
    sing = den == 0.0
    h = 1.0 / (1.0 if sing else den)
    hd = -(f * wd) * h * h
    fh = f * h
    fhd = f * hd
    finite = abs(h) + abs(hd) < np.inf
    return (fh * x, fh * y, fh * z, fh * xd + fhd * x, fh * yd + fhd * y, fh * zd + fhd * z,
            1 if (sing or not finite) else 0)


@njit(cache=True, inline="always", fastmath=_FM, error_model="numpy")
def principal_high(w, x, y, z, wd, xd, yd, zd, inv_n, g0, g1, g2, g3):
    """The same for n ≥ 3: v = h(θ) **q**, h = tan(θ/n)/sin θ with θ = atan2(|q|, w), and
    v⁰ = h **q**⁰ + g(θ)(w⟨**q**, **q**⁰⟩ − |**q**|² w⁰) **q**, g = h'/sin θ (its series
    g0 … g3 in θ² below θ = 0.01)."""
    first = x if x != 0.0 else (y if y != 0.0 else z)
    f = -1.0 if ((w < 0.0) or (w == 0.0 and first < 0.0)) else 1.0
    w = f * w
    wd = f * wd
    m2 = x * x + y * y + z * z
    mr = np.sqrt(m2)
    th = atan2_nonneg(mr, w)
    sn, cs = sincos(th * inv_n)
    tn = sn / cs
    msafe = mr if mr > 0.0 else 1.0
    h = tn / msafe if mr > 0.0 else inv_n
    t2 = th * th
    gs = g0 + t2 * (g1 + t2 * (g2 + t2 * g3))
    gc = (mr * inv_n / (cs * cs) - tn * w) / (msafe * msafe * msafe)
    g = gs if th < _SMALL else gc
    X = g * (w * (x * xd + y * yd + z * zd) - m2 * wd)
    fh = f * h
    fX = f * X
    finite = abs(h) + abs(X) < np.inf
    return (fh * x, fh * y, fh * z, fh * xd + fX * x, fh * yd + fX * y, fh * zd + fX * z,
            0 if finite else 1)


def _build(stamp: str):
    """The entry-point kernels, closing over ``stamp`` (their cache key, see the module)."""

    @njit(cache=True, nogil=True, fastmath=_FM, error_model="numpy")
    def cayley_forward(b0, b1, a, a0, n, out_r, out_d, bad):
        """cay_{n/2}(a + εa0) for ``a``, ``a0`` ``(N, 3)`` into ``out_r``/``out_d`` ``(N, 4)``.

        The algorithm of :func:`dualkin.cayley.cayley` (Eq. 46/50) in dual arithmetic:
        (p, q) normalised by binary powering of (1 + i|v|)/√N at Y = v·v for ‖a‖ ≤ 1, and
        at 1/Y with the quarter-period identity for ‖a‖ > 1; then the unit normalisation.
        ``bad[blk] = 1`` for a block with a non-finite result.
        """
        if stamp == "":
            return
        prefer_wide_vectors()
        N = a.shape[0]
        S = np.empty(13 * B)
        A = np.empty(6 * B)
        O = np.empty(8 * B)
        sign = -1.0 if (n // 2) % 2 else 1.0
        odd = n % 2 == 1
        for blk in range(b0, b1):
            s0 = blk * B
            m = min(B, N - s0)
            _load_soa(a, a0, s0, m, A)
            Yr = S[0:B]
            Yd = S[B : 2 * B]
            Im = S[2 * B : 3 * B]  # 1/|v| (real part), far elements
            Imd = S[3 * B : 4 * B]
            Fr = S[4 * B : 5 * B]  # 1.0 where far
            for t in range(m):
                x, y, z = A[t], A[B + t], A[2 * B + t]
                u, v, w = A[3 * B + t], A[4 * B + t], A[5 * B + t]
                yr = x * x + y * y + z * z
                yd = 2.0 * (x * u + y * v + z * w)
                far = yr > 1.0
                ysafe = yr if far else 1.0
                im = 1.0 / np.sqrt(ysafe)
                imd = -0.5 * yd * im * im * im
                Im[t] = im
                Imd[t] = imd
                Fr[t] = 1.0 if far else 0.0
                # the argument of the powering: Y (near) or 1/Y = |1/v|² (far)
                Yr[t] = im * im if far else yr
                Yd[t] = 2.0 * im * imd if far else yd
            # base (1/√N, 1/√N), N = 1 + Y (dual)
            bpr = S[5 * B : 6 * B]
            bpd = S[6 * B : 7 * B]
            bqr = S[7 * B : 8 * B]
            bqd = S[8 * B : 9 * B]
            pr = S[9 * B : 10 * B]
            pd = S[10 * B : 11 * B]
            qr = S[11 * B : 12 * B]
            qd = S[12 * B : 13 * B]
            for t in range(m):
                ib = 1.0 / np.sqrt(1.0 + Yr[t])
                ibd = -0.5 * Yd[t] * ib * ib * ib
                bpr[t] = ib
                bpd[t] = ibd
                bqr[t] = ib
                bqd[t] = ibd
            k = n
            first = True
            while True:
                if k & 1:
                    if first:
                        for t in range(m):
                            pr[t] = bpr[t]
                            pd[t] = bpd[t]
                            qr[t] = bqr[t]
                            qd[t] = bqd[t]
                        first = False
                    else:
                        for t in range(m):
                            # (p, q)·(bp, bq) = (p bp − Y q bq, p bq + q bp), dual
                            p_r, p_d, q_r, q_d = pr[t], pd[t], qr[t], qd[t]
                            b_r, b_d, c_r, c_d = bpr[t], bpd[t], bqr[t], bqd[t]
                            y_r, y_d = Yr[t], Yd[t]
                            qc_r = q_r * c_r
                            qc_d = q_r * c_d + q_d * c_r
                            pr[t] = p_r * b_r - y_r * qc_r
                            pd[t] = p_r * b_d + p_d * b_r - (y_r * qc_d + y_d * qc_r)
                            qr[t] = p_r * c_r + q_r * b_r
                            qd[t] = p_r * c_d + p_d * c_r + q_r * b_d + q_d * b_r
                k >>= 1
                if k == 0:
                    break
                for t in range(m):
                    b_r, b_d, c_r, c_d = bpr[t], bpd[t], bqr[t], bqd[t]
                    y_r, y_d = Yr[t], Yd[t]
                    cc_r = c_r * c_r
                    cc_d = 2.0 * c_r * c_d
                    bpr[t] = b_r * b_r - y_r * cc_r
                    bpd[t] = 2.0 * b_r * b_d - (y_r * cc_d + y_d * cc_r)
                    bqr[t] = 2.0 * (b_r * c_r)
                    bqd[t] = 2.0 * (b_r * c_d + b_d * c_r)
            badb = 0
            for t in range(m):
                x, y, z = A[t], A[B + t], A[2 * B + t]
                u, v, w = A[3 * B + t], A[4 * B + t], A[5 * B + t]
                p_r, p_d, q_r, q_d = pr[t], pd[t], qr[t], qd[t]
                im, imd = Im[t], Imd[t]
                far = Fr[t] != 0.0
                if odd:
                    # far: w = Q/|v| · sign, vector = v · (P/|v| · sign)
                    fw_r = q_r * im * sign
                    fw_d = (q_r * imd + q_d * im) * sign
                    fk_r = p_r * im * sign
                    fk_d = (p_r * imd + p_d * im) * sign
                else:
                    # far: w = P · sign, vector = v · (−Q/|v|² · sign)
                    fw_r = p_r * sign
                    fw_d = p_d * sign
                    im2 = im * im
                    im2d = 2.0 * im * imd
                    fk_r = -q_r * im2 * sign
                    fk_d = -(q_r * im2d + q_d * im2) * sign
                w_r = fw_r if far else p_r
                w_d = fw_d if far else p_d
                k_r = fk_r if far else q_r
                k_d = fk_d if far else q_d
                # vector part k·v (dual)
                v1r = k_r * x
                v2r = k_r * y
                v3r = k_r * z
                v1d = k_r * u + k_d * x
                v2d = k_r * v + k_d * y
                v3d = k_r * w + k_d * z
                # normalise: r/|r|, s/|r|, s ← s − r⟨r, s⟩
                nr = np.sqrt(w_r * w_r + v1r * v1r + v2r * v2r + v3r * v3r)
                inv = 1.0 / nr
                r0, r1, r2, r3 = w_r * inv, v1r * inv, v2r * inv, v3r * inv
                d0, d1, d2, d3 = w_d * inv, v1d * inv, v2d * inv, v3d * inv
                dot = r0 * d0 + r1 * d1 + r2 * d2 + r3 * d3
                O[0 * B + t] = r0
                O[1 * B + t] = r1
                O[2 * B + t] = r2
                O[3 * B + t] = r3
                O[4 * B + t] = d0 - r0 * dot
                O[5 * B + t] = d1 - r1 * dot
                O[6 * B + t] = d2 - r2 * dot
                O[7 * B + t] = d3 - r3 * dot
                finite = abs(nr) + abs(dot) < np.inf  # False for inf and NaN
                badb |= 0 if finite else 1
            _store_aos(O, out_r, out_d, s0, m)
            bad[blk] = badb

    @njit(cache=True, nogil=True, fastmath=_FM, error_model="numpy")
    def cayley_inverse_principal(b0, b1, qr3, qd3, n, g_series, tol, out_r3, out_d3, bad):
        """Principal-branch Cayley-n coordinates (Eq. 47) of unit dual quaternions
        ``qr3 + ε qd3`` ``(N, K, 4)`` (any strides: the blocks run over N, K poses each)
        into ``out_r3``/``out_d3`` ``(N, K, 3)``.

        Canonical sign (w > 0, or the first non-zero of x, y, z > 0), then v = h(θ) **q**
        with θ = atan2(|q|, w): h = 1/w (n = 1), 1/(1 + w) (n = 2), tan(θ/n)/sin θ (n ≥ 3),
        and the dual part h **q**⁰ + h'(θ) θ⁰ **q** with h'(θ)θ⁰ = g(θ)(w⟨**q**, **q**⁰⟩ −
        |**q**|² w⁰), g = h'/sin θ (its series ``g_series`` in θ² below θ = 0.01).
        ``bad[blk]`` bit 0 for a block with a pose on the branch's singular set (n = 1 at
        w = 0) or a non-finite result; with ``tol`` ≥ 0, bit 1 for one with a pose that is
        not unit: | |r|² − 1 | > tol or |⟨r, s⟩| > tol·max(1, |s|)
        (``DualQuaternion.unit_defect``).
        """
        if stamp == "":
            return
        prefer_wide_vectors()
        N = qr3.shape[0]
        inv_n = 1.0 / n
        g0, g1, g2, g3 = g_series[0], g_series[1], g_series[2], g_series[3]
        S = np.empty(8 * B)
        O = np.empty(6 * B)
        for blk, j in np.ndindex(b1 - b0, qr3.shape[1]):
            blk += b0
            qr, qd, out_r, out_d = qr3[:, j], qd3[:, j], out_r3[:, j], out_d3[:, j]
            s0 = blk * B
            m = min(B, N - s0)
            _load_soa(qr, qd, s0, m, S)
            badb = bad[blk] if j else 0
            if n <= 2:
                for t in range(m):
                    w, x, y, z = S[t], S[B + t], S[2 * B + t], S[3 * B + t]
                    wd, xd, yd, zd = S[4 * B + t], S[5 * B + t], S[6 * B + t], S[7 * B + t]
                    badb |= _not_unit(w, x, y, z, wd, xd, yd, zd, tol)
                    v = principal_low(w, x, y, z, wd, xd, yd, zd, n)
                    O[t], O[B + t], O[2 * B + t] = v[0], v[1], v[2]
                    O[3 * B + t], O[4 * B + t], O[5 * B + t] = v[3], v[4], v[5]
                    badb |= v[6]
            else:
                for t in range(m):
                    w, x, y, z = S[t], S[B + t], S[2 * B + t], S[3 * B + t]
                    wd, xd, yd, zd = S[4 * B + t], S[5 * B + t], S[6 * B + t], S[7 * B + t]
                    badb |= _not_unit(w, x, y, z, wd, xd, yd, zd, tol)
                    v = principal_high(w, x, y, z, wd, xd, yd, zd, inv_n, g0, g1, g2, g3)
                    O[t], O[B + t], O[2 * B + t] = v[0], v[1], v[2]
                    O[3 * B + t], O[4 * B + t], O[5 * B + t] = v[3], v[4], v[5]
                    badb |= v[6]
            _store_aos(O, out_r, out_d, s0, m)
            bad[blk] = badb

    return cayley_forward, cayley_inverse_principal


cayley_forward, cayley_inverse_principal = _build(source_stamp(__file__, _jit.__file__))
