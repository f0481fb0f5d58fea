"""numba kernel of :mod:`dualkin.kinematics.fast` (imports numba: loaded lazily by that module).

One block kernel, :func:`tangent_blocks` ``(b0, b1, …)`` for
:func:`dualkin._threads.run_blocks`, evaluates any of the four axial tangent operators
T = a I + b ṽ + c **v**⊗**v** (dcay_n Eq. 88, dcay_n⁻¹ Eq. 89, dexp Eq. 82, dexp⁻¹ Eq. 84;
``sign`` = −1 for the transpose) of blocks ``b0 … b1 − 1`` of :data:`B` = 64 poses, and
either writes T (18 reals per pose) or applies it to dual vectors **x** (6 reals per pose).
It is built by :func:`_build`, closing over a stamp of this file and of :mod:`dualkin._jit`
(numba's cache key, :mod:`dualkin._compiled`).

A block lives in one scratch array W of structure-of-arrays rows (batch innermost, rows at
constant offsets); every compute loop runs over the whole block — the last block's unused
lanes hold v = 0 — so that its trip count and row offsets are constants and LLVM vectorises
it. T or T**x** is computed into SoA rows and then copied into the ``(N, 9)`` / ``(N, 3)``
outputs (computing straight into the strided output rows was 2× slower, docs/performance.md).

Accuracy (docs/maths.md §1.8, §3): the arithmetic follows the numpy reference
(:mod:`dualkin.kinematics.dcay`, :mod:`~dualkin.kinematics.dexp`,
:mod:`~dualkin.kinematics.polynomials`, :mod:`dualkin.algebra.even`) formula by formula,
with its branch points (the exact polynomials r_n, s_n below Y = min(0.1, 1/n), the Taylor
series of the even functions below θ² = 1), compiled *without* ``fastmath`` contraction:
where the reference is ill-conditioned its roundings matter (r_50 at Y ≈ 1/50 loses four
digits; Horner steps fused into FMAs moved it by 10⁻¹²). Y = **v**·**v** is summed as
numpy's einsum sums, (x² + z²) + y² (:func:`_dot3`), so that θ = √Y is the reference's to
the bit and φ = arctan|v| — whose rounding n multiplies in nφ — is for all but ≈ 0.5 % of
the poses. (numba gives a callee its caller's fastmath flags, so a no-contract helper cannot
be called from a contracting kernel.) A repeated divisor is applied as a reciprocal (≤ 1 ulp
from the reference's quotient, never in a cancelling numerator); explicit
:func:`~dualkin._jit.fma` calls remain where an exact residual is wanted.

``bad[blk] = 1`` (written by the one thread that computes block ``blk``) marks a block with
a pose the kernel does not decide itself: within ``tol`` of the reference's singular set
(when ``check``), or with an angle where the kernel's sincos is not trusted (beyond
``SINCOS_LIMIT``, infinite or NaN); the caller recomputes those poses with the reference,
which raises its own error where it does.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .. import _jit
from .._compiled import source_stamp
from .._jit import ATAN_COEFFICIENTS, SINCOS_LIMIT, fma, prefer_wide_vectors, sincos

#: poses per block
B = 64

#: operator kinds (the ``kind`` argument of :func:`tangent_blocks`)
DCAY, DCAY_INV, DEXP, DEXP_INV = 0, 1, 2, 3

_PI = np.pi
_HALF_PI = 0.5 * np.pi
_TWO_PI = 2.0 * np.pi

# fdlibm atan: minimax polynomial on |z| < 7/16 and atan(0.5), atan(1), atan(1.5), atan(∞)
# split into high and low doubles
_AT = ATAN_COEFFICIENTS
_ATAN_HI = (4.63647609000806093515e-01, 7.85398163397448278999e-01,
            9.82793723247329054082e-01, 1.57079632679489655800e00)
_ATAN_LO = (2.26987774529616870924e-17, 3.06161699786838301793e-17,
            1.39033110312309984516e-17, 6.12323399573676603587e-17)


@njit(cache=True, inline="always", error_model="numpy")
def _atan(x):
    """arctan x for x ≥ 0, branch-free, ≤ 1 ulp and correctly rounded for ≈ 99.5 % of x.

    fdlibm's five intervals (split at 7/16, 11/16, 19/16, 39/16), its polynomial and split
    constants, with the reduced argument z = num/den carried to double-double (num is exact
    by Sterbenz, den = dh + dl exactly, z + zl by a fused residual) and the final sum
    atan(c) + z compensated: the rounding of z, which fdlibm keeps, is what makes it 1 ulp.
    Measured on 8·10⁴ arguments 10⁻⁴ … 10⁴ against 40 digits: 99.5 % correctly rounded and
    equal to numpy's ``arctan`` (itself 99.9 %), never more than 1 ulp off.
    """
    x = min(x, 1e300)  # atan(1e300) = π/2; keeps the residual below finite at x = ∞
    r1 = x >= 0.4375
    r2 = x >= 0.6875
    r3 = x >= 1.1875
    r4 = x >= 2.4375
    d1 = 2.0 + x
    d2 = 1.0 + x
    d3 = fma(1.5, x, 1.0)
    num = -1.0 if r4 else (x - 1.5 if r3 else (x - 1.0 if r2 else (2.0 * x - 1.0 if r1 else x)))
    dh = x if r4 else (d3 if r3 else (d2 if r2 else (d1 if r1 else 1.0)))
    dl3 = fma(1.5, x, 1.0 - d3)
    dl2 = (1.0 - d2) + x
    dl1 = (2.0 - d1) + x
    dl = 0.0 if r4 else (dl3 if r3 else (dl2 if r2 else (dl1 if r1 else 0.0)))
    hi = _ATAN_HI[3] if r4 else (_ATAN_HI[2] if r3 else (
        _ATAN_HI[1] if r2 else (_ATAN_HI[0] if r1 else 0.0)))
    lo = _ATAN_LO[3] if r4 else (_ATAN_LO[2] if r3 else (
        _ATAN_LO[1] if r2 else (_ATAN_LO[0] if r1 else 0.0)))
    rd = 1.0 / dh
    z = num * rd  # 1.5 ulp; z + zl is exact to O(ε²) whatever z's rounding
    zl = (fma(-z, dh, num) - z * dl) * rd
    z2 = z * z
    w = z2 * z2
    s1 = z2 * (_AT[0] + w * (_AT[2] + w * (_AT[4] + w * (_AT[6] + w * (_AT[8] + w * _AT[10])))))
    s2 = w * (_AT[1] + w * (_AT[3] + w * (_AT[5] + w * (_AT[7] + w * _AT[9]))))
    s = hi + z
    e = (hi - s) + z
    return s + (((lo + e) + (zl - zl * z2)) - z * (s1 + s2))


@njit(cache=True, inline="always", error_model="numpy")
def _dot3(a0, a1, a2, b0, b1, b2):
    """(a0 b0 + a2 b2) + a1 b1, rounded as numpy's einsum rounds a 3-term dot product.

    The kernel is compiled without ``contract`` (see the module docstring), so the separate
    roundings stay: fused multiply-adds would change Y in the last bit.
    """
    return (a0 * b0 + a2 * b2) + a1 * b1


@njit(cache=True, inline="always", error_model="numpy")
def _mul_add(a, b, c):
    """a·b + c with two roundings: one Horner step as numpy rounds it (see :func:`_dot3`)."""
    return a * b + c


# rows of the per-block scratch W (each B long): the inputs, the coefficients, work
_VX, _VY, _VZ, _VU, _VV, _VW = 0, 1, 2, 3, 4, 5  # v = (x, y, z) + ε(u, v, w)
_XP, _XQ, _XR, _XPD, _XQD, _XRD = 6, 7, 8, 9, 10, 11  # x (apply mode)
_CA, _CAD, _CB, _CBD, _CC, _CCD = 12, 13, 14, 15, 16, 17  # a, a⁰, b, b⁰, c, c⁰
_YR, _YD = 18, 19  # Y = v·v
_PHI, _NPHI, _P, _Q, _DP, _S, _DS, _R, _DR, _SMALL = 20, 21, 22, 23, 24, 25, 26, 27, 28, 29
_POW, _BASE, _INV, _HV, _HD = 30, 31, 32, 33, 34  # polynomial branch
_IN, _IYS = 35, 36  # 1/N, 1/Y (1 where the polynomials are used)
_F, _G = 20, 26  # even functions: series rows F.., closed-form rows G.. (6 each)
_O = 37  # 18 output rows (tensor: real 3×3 then dual 3×3, row-major; apply: 3 + 3)
_ROWS = 55


@njit(cache=True, inline="always", error_model="numpy")
def _load3(a, s0, m, W, row):
    """W[(row + j)·B + t] = a[s0 + t, j] for j < 3, t < m (rows of the block's scratch)."""
    for t in range(m):
        W[row * B + t] = a[s0 + t, 0]
        W[(row + 1) * B + t] = a[s0 + t, 1]
        W[(row + 2) * B + t] = a[s0 + t, 2]


@njit(cache=True, inline="always", error_model="numpy")
def _horner_over_power(coef, W, mpow):
    """W[_HV], W[_HD] ← (S(y)/N^m, d/dy[S(y)/N^m]) at y = Y where small (else 0), N^−m in
    W[_INV]: :func:`dualkin.kinematics.polynomials._over_power`, rounded as it rounds."""
    nc = coef.shape[0]
    last = coef[nc - 1]
    for t in range(B):
        W[_HV * B + t] = last
        W[_HD * B + t] = 0.0
    for k in range(nc - 2, -1, -1):
        ck = coef[k]
        for t in range(B):
            yt = W[_YR * B + t] if W[_SMALL * B + t] != 0.0 else 0.0
            W[_HD * B + t] = _mul_add(W[_HD * B + t], yt, W[_HV * B + t])
            W[_HV * B + t] = _mul_add(W[_HV * B + t], yt, ck)
    for t in range(B):
        yt = W[_YR * B + t] if W[_SMALL * B + t] != 0.0 else 0.0
        inv = W[_INV * B + t]
        sv = W[_HV * B + t]
        W[_HV * B + t] = sv * inv
        W[_HD * B + t] = (W[_HD * B + t] - mpow * sv / (1.0 + yt)) * inv


@njit(cache=True, inline="always", error_model="numpy")
def _cayley_coefficients(kind, n, check, tol, apply, rc, sc, W):
    """W[_CA … _CCD] ← the coefficients of dcay_n (Eq. 88) or dcay_n⁻¹ (Eq. 89); returns the
    block flag.

    P = cos nφ, Q = sin(nφ)/|v| (n at 0), P′ = −nQ/(2N), Q′ = −s/(2N), and r, s from the
    quotients for Y ≥ min(0.1, 1/n), from the exact polynomials over Nⁿ, N^{n/2} below
    (:func:`dualkin.kinematics.polynomials.scalar_arrays`).
    """
    nf = float(n)
    pb = min(0.1, 1.0 / nf)
    inverse = kind == DCAY_INV
    nsmall = 0
    for t in range(B):
        yr = W[_YR * B + t]
        xm = np.sqrt(yr)
        phi = _atan(xm)
        nphi = nf * phi
        sn, cs = sincos(nphi)
        q = sn / xm if xm > 0.0 else nf
        N = 1.0 + yr
        iN = 1.0 / N
        dp = -nf * q * (0.5 * iN)
        small = yr < pb
        iys = 1.0 if small else 1.0 / yr
        s = (N * q - nf * cs) * iys
        W[_PHI * B + t] = phi
        W[_NPHI * B + t] = nphi
        W[_P * B + t] = cs
        W[_Q * B + t] = q
        W[_DP * B + t] = dp
        W[_S * B + t] = s
        W[_DS * B + t] = (q - 0.5 * s - nf * dp - s) * iys
        W[_IN * B + t] = iN
        W[_IYS * B + t] = iys
        W[_SMALL * B + t] = 1.0 if small else 0.0
        nsmall += 1 if small else 0
    if not inverse:
        for t in range(B):
            iN, iys = W[_IN * B + t], W[_IYS * B + t]
            p, q, dp = W[_P * B + t], W[_Q * B + t], W[_DP * B + t]
            dq = -W[_S * B + t] * (0.5 * iN)
            r = (nf * iN - p * q) * iys
            W[_R * B + t] = r
            W[_DR * B + t] = (-nf * (iN * iN) - dp * q - p * dq - r) * iys
    flag = 0
    if check and apply:  # the chart margin of dcay_inv_kernel: min(|φ − m π/n|, π/2 − φ)
        step = _PI / nf
        for t in range(B):
            phi = W[_PHI * B + t]
            mm = max(np.rint(phi / step), 1.0)
            d = min(abs(phi - mm * step), _HALF_PI - phi)
            flag |= 0 if d > tol else 1
    elif check:  # q_n = 0: nφ = mπ with 1 ≤ m < n/2 (check_dcay_invertible)
        for t in range(B):
            nphi = W[_NPHI * B + t]
            mm = np.rint(nphi / _PI)
            near = (mm >= 1.0) & (2.0 * mm < nf) & (abs(nphi - mm * _PI) <= tol)
            flag |= 1 if near else 0
            flag |= 0 if abs(nphi) < np.inf else 1
    if nsmall > 0:
        # Nⁿ by binary powering (N = 1 + y with y < 1/n: no overflow), then N^−n/2, N^−n
        for t in range(B):
            W[_BASE * B + t] = 1.0 + (W[_YR * B + t] if W[_SMALL * B + t] != 0.0 else 0.0)
            W[_POW * B + t] = 1.0
        k = n
        while True:
            if k & 1:
                for t in range(B):
                    W[_POW * B + t] = W[_POW * B + t] * W[_BASE * B + t]
            k >>= 1
            if k == 0:
                break
            for t in range(B):
                W[_BASE * B + t] = W[_BASE * B + t] * W[_BASE * B + t]
        for t in range(B):
            W[_INV * B + t] = 1.0 / np.sqrt(W[_POW * B + t])
        _horner_over_power(sc, W, 0.5 * nf)
        for t in range(B):
            sm = W[_SMALL * B + t] != 0.0
            W[_S * B + t] = W[_HV * B + t] if sm else W[_S * B + t]
            W[_DS * B + t] = W[_HD * B + t] if sm else W[_DS * B + t]
        if not inverse:
            for t in range(B):
                W[_INV * B + t] = 1.0 / W[_POW * B + t]
            _horner_over_power(rc, W, nf)
            for t in range(B):
                sm = W[_SMALL * B + t] != 0.0
                W[_R * B + t] = W[_HV * B + t] if sm else W[_R * B + t]
                W[_DR * B + t] = W[_HD * B + t] if sm else W[_DR * B + t]
    half_over_n = 0.5 / nf
    if inverse and apply:  # the arrangement of dcay_inv_kernel
        for t in range(B):
            yd = W[_YD * B + t]
            p, q, dp = W[_P * B + t], W[_Q * B + t], W[_DP * B + t]
            s = W[_S * B + t]
            dq = -s * (0.5 * W[_IN * B + t])
            iq = 1.0 / q
            a = 0.5 * p * iq
            c = half_over_n * s * iq
            W[_CA * B + t] = a
            W[_CAD * B + t] = yd * (0.5 * dp * iq - a * dq * iq)
            W[_CB * B + t] = -0.5
            W[_CBD * B + t] = 0.0
            W[_CC * B + t] = c
            W[_CCD * B + t] = yd * (half_over_n * W[_DS * B + t] * iq - c * dq * iq)
    elif inverse:  # dcay_inv_axial: P·(1/Q)·½, −½, s·(1/Q)·(½n) in dual numbers
        for t in range(B):
            yd = W[_YD * B + t]
            p, q = W[_P * B + t], W[_Q * B + t]
            pd = yd * W[_DP * B + t]
            s = W[_S * B + t]
            qd = yd * (-s * (0.5 * W[_IN * B + t]))
            iq = 1.0 / q
            iqd = -qd * iq * iq
            W[_CA * B + t] = p * iq * 0.5
            W[_CAD * B + t] = (p * iqd + pd * iq) * 0.5
            W[_CB * B + t] = -0.5
            W[_CBD * B + t] = 0.0
            W[_CC * B + t] = s * iq * half_over_n
            W[_CCD * B + t] = (s * iqd + (yd * W[_DS * B + t]) * iq) * half_over_n
    else:  # dcay_axial: 2PQ, 2Q², 2r in dual numbers
        for t in range(B):
            yd = W[_YD * B + t]
            p, q = W[_P * B + t], W[_Q * B + t]
            pd = yd * W[_DP * B + t]
            qd = yd * (-W[_S * B + t] * (0.5 * W[_IN * B + t]))
            W[_CA * B + t] = p * q * 2.0
            W[_CAD * B + t] = (p * qd + pd * q) * 2.0
            W[_CB * B + t] = q * q * 2.0
            W[_CBD * B + t] = (q * qd + qd * q) * 2.0
            W[_CC * B + t] = W[_R * B + t] * 2.0
            W[_CCD * B + t] = (yd * W[_DR * B + t]) * 2.0
    return flag


@njit(cache=True, inline="always", error_model="numpy")
def _exp_coefficients(kind, check, tol, ec, series_below, W):
    """W[_CA … _CCD] ← the coefficients of dexp (Eq. 82) or dexp⁻¹ (Eq. 84); returns the
    block flag.

    Each even function of s = θ² by its Taylor series below ``series_below`` and by the
    closed forms of :mod:`dualkin.algebra.even` above, with the same safe arguments.
    """
    inverse = kind == DEXP_INV
    nfun = 2 if inverse else 6
    ne = ec.shape[1]
    flag = 0
    nsmall = 0
    for t in range(B):
        s = W[_YR * B + t]
        nsmall += 1 if s < series_below else 0
        flag |= 0 if np.sqrt(s) < SINCOS_LIMIT else 1  # also NaN and ∞
    if check and inverse:  # check_dexp_invertible: |θ − 2kπ| ≤ 1e-12·max(1, θ), k ≥ 1
        for t in range(B):
            th = np.sqrt(W[_YR * B + t])
            k = np.rint(th / _TWO_PI)
            near = (k >= 1.0) & (abs(th - _TWO_PI * k) <= tol * max(1.0, th))
            flag |= 1 if near else 0
    if nsmall > 0:
        for j in range(nfun):
            last = ec[j, ne - 1]
            for t in range(B):
                W[(_F + j) * B + t] = last
            for k in range(ne - 2, -1, -1):
                ck = ec[j, k]
                for t in range(B):
                    s = W[_YR * B + t]
                    ss = s if s < series_below else 0.0
                    W[(_F + j) * B + t] = _mul_add(W[(_F + j) * B + t], ss, ck)
    if nsmall < B and inverse:
        for t in range(B):
            s = W[_YR * B + t]
            sb = 2.0 * series_below if s < series_below else s
            th = np.sqrt(sb)
            isb = 1.0 / sb
            half = 0.5 * th
            sh, ch = sincos(half)
            ish = 1.0 / sh
            cot = ch * ish
            g = 1.0 - half * cot
            W[_G * B + t] = g * isb
            dg = -0.5 * cot + 0.25 * th * (ish * ish)
            W[(_G + 1) * B + t] = (dg * (0.5 / th)) * isb - g * (isb * isb)
    elif nsmall < B:
        for t in range(B):
            s = W[_YR * B + t]
            sb = 2.0 * series_below if s < series_below else s
            th = np.sqrt(sb)
            isb = 1.0 / sb
            h = 0.5 * isb
            sn, cs = sincos(th)
            sinc = sn / th
            omc = 1.0 - cs
            oms = 1.0 - sinc
            W[_G * B + t] = sinc
            W[(_G + 1) * B + t] = (cs - sinc) * h
            W[(_G + 2) * B + t] = omc * isb
            W[(_G + 3) * B + t] = (sinc - 2.0 * omc * isb) * h
            W[(_G + 4) * B + t] = oms * isb
            W[(_G + 5) * B + t] = ((sinc - cs) - 2.0 * oms) * (h * isb)
    if inverse:  # 1 − c₃Y, −½, c₃ in dual numbers
        for t in range(B):
            s = W[_YR * B + t]
            yd = W[_YD * B + t]
            small = s < series_below
            c3 = W[_F * B + t] if small else W[_G * B + t]
            c3d = yd * (W[(_F + 1) * B + t] if small else W[(_G + 1) * B + t])
            W[_CA * B + t] = 1.0 - c3 * s
            W[_CAD * B + t] = -(c3 * yd + c3d * s)
            W[_CB * B + t] = -0.5
            W[_CBD * B + t] = 0.0
            W[_CC * B + t] = c3
            W[_CCD * B + t] = c3d
    else:  # sinc θ, c₁, c₂
        for t in range(B):
            s = W[_YR * B + t]
            yd = W[_YD * B + t]
            small = s < series_below
            W[_CA * B + t] = W[_F * B + t] if small else W[_G * B + t]
            W[_CAD * B + t] = yd * (W[(_F + 1) * B + t] if small else W[(_G + 1) * B + t])
            W[_CB * B + t] = W[(_F + 2) * B + t] if small else W[(_G + 2) * B + t]
            W[_CBD * B + t] = yd * (W[(_F + 3) * B + t] if small else W[(_G + 3) * B + t])
            W[_CC * B + t] = W[(_F + 4) * B + t] if small else W[(_G + 4) * B + t]
            W[_CCD * B + t] = yd * (W[(_F + 5) * B + t] if small else W[(_G + 5) * B + t])
    return flag


@njit(cache=True, inline="always", error_model="numpy")
def _tensor_block(W, sign):
    """W[_O …] ← T = a I + b ṽ + c **v**⊗**v** (b ← sign·b), real then dual, row-major 3×3,
    summed as the reference's ``I*a + (~v)*b + v.outer(v)*c`` sums (copied out by
    :func:`_copy_rows`)."""
    for t in range(B):
        x, y, z = W[_VX * B + t], W[_VY * B + t], W[_VZ * B + t]
        u, v, w = W[_VU * B + t], W[_VV * B + t], W[_VW * B + t]
        a, ad = W[_CA * B + t], W[_CAD * B + t]
        b, bd = sign * W[_CB * B + t], sign * W[_CBD * B + t]
        c, cd = W[_CC * B + t], W[_CCD * B + t]
        # a δ + b ṽ + c v vᵀ, ṽ = [[0, −z, y], [z, 0, −x], [−y, x, 0]]
        W[(_O + 0) * B + t] = a + x * x * c
        W[(_O + 1) * B + t] = -z * b + x * y * c
        W[(_O + 2) * B + t] = y * b + x * z * c
        W[(_O + 3) * B + t] = z * b + y * x * c
        W[(_O + 4) * B + t] = a + y * y * c
        W[(_O + 5) * B + t] = -x * b + y * z * c
        W[(_O + 6) * B + t] = -y * b + z * x * c
        W[(_O + 7) * B + t] = x * b + z * y * c
        W[(_O + 8) * B + t] = a + z * z * c
        # a⁰ δ + (ṽ b⁰ + ṽ⁰ b) + (v vᵀ c⁰ + (v wᵀ + w vᵀ) c)
        W[(_O + 9) * B + t] = ad + (x * x * cd + (x * u + u * x) * c)
        W[(_O + 10) * B + t] = (-z * bd + -w * b) + (x * y * cd + (x * v + u * y) * c)
        W[(_O + 11) * B + t] = (y * bd + v * b) + (x * z * cd + (x * w + u * z) * c)
        W[(_O + 12) * B + t] = (z * bd + w * b) + (y * x * cd + (y * u + v * x) * c)
        W[(_O + 13) * B + t] = ad + (y * y * cd + (y * v + v * y) * c)
        W[(_O + 14) * B + t] = (-x * bd + -u * b) + (y * z * cd + (y * w + v * z) * c)
        W[(_O + 15) * B + t] = (-y * bd + -v * b) + (z * x * cd + (z * u + w * x) * c)
        W[(_O + 16) * B + t] = (x * bd + u * b) + (z * y * cd + (z * v + w * y) * c)
        W[(_O + 17) * B + t] = ad + (z * z * cd + (z * w + w * z) * c)


@njit(cache=True, inline="always", error_model="numpy")
def _apply_block(W, sign):
    """W[_O …] ← T **x** = a **x** + b **v**×**x** + c (**v**·**x**) **v** (b ← sign·b), real
    then dual, as :func:`dualkin.kinematics.axial.apply_arrays` computes it."""
    for t in range(B):
        x, y, z = W[_VX * B + t], W[_VY * B + t], W[_VZ * B + t]
        u, v, w = W[_VU * B + t], W[_VV * B + t], W[_VW * B + t]
        p, q, r = W[_XP * B + t], W[_XQ * B + t], W[_XR * B + t]
        pd, qd, rd = W[_XPD * B + t], W[_XQD * B + t], W[_XRD * B + t]
        a, ad = W[_CA * B + t], W[_CAD * B + t]
        b, bd = sign * W[_CB * B + t], sign * W[_CBD * B + t]
        c, cd = W[_CC * B + t], W[_CCD * B + t]
        # v × x and its dual part v × x⁰ + v⁰ × x
        c0 = y * r - z * q
        c1 = z * p - x * r
        c2 = x * q - y * p
        e0 = (y * rd - z * qd) + (v * r - w * q)
        e1 = (z * pd - x * rd) + (w * p - u * r)
        e2 = (x * qd - y * pd) + (u * q - v * p)
        dr = _dot3(x, y, z, p, q, r)
        dd = _dot3(x, y, z, pd, qd, rd) + _dot3(u, v, w, p, q, r)
        kr = c * dr
        kd = c * dd + cd * dr
        W[(_O + 0) * B + t] = a * p + b * c0 + kr * x
        W[(_O + 1) * B + t] = a * q + b * c1 + kr * y
        W[(_O + 2) * B + t] = a * r + b * c2 + kr * z
        W[(_O + 3) * B + t] = a * pd + ad * p + b * e0 + bd * c0 + kr * u + kd * x
        W[(_O + 4) * B + t] = a * qd + ad * q + b * e1 + bd * c1 + kr * v + kd * y
        W[(_O + 5) * B + t] = a * rd + ad * r + b * e2 + bd * c2 + kr * w + kd * z


@njit(cache=True, inline="always", error_model="numpy")
def _copy_rows(W, width, m, out_r, out_d, s0):
    """out_r[s0 + t, j] = W[(_O + j)·B + t], out_d[…] = W[(_O + width + j)·B + t], t < m."""
    if width == 9:
        for t in range(m):
            i = s0 + t
            out_r[i, 0] = W[(_O + 0) * B + t]
            out_r[i, 1] = W[(_O + 1) * B + t]
            out_r[i, 2] = W[(_O + 2) * B + t]
            out_r[i, 3] = W[(_O + 3) * B + t]
            out_r[i, 4] = W[(_O + 4) * B + t]
            out_r[i, 5] = W[(_O + 5) * B + t]
            out_r[i, 6] = W[(_O + 6) * B + t]
            out_r[i, 7] = W[(_O + 7) * B + t]
            out_r[i, 8] = W[(_O + 8) * B + t]
        for t in range(m):
            i = s0 + t
            out_d[i, 0] = W[(_O + 9) * B + t]
            out_d[i, 1] = W[(_O + 10) * B + t]
            out_d[i, 2] = W[(_O + 11) * B + t]
            out_d[i, 3] = W[(_O + 12) * B + t]
            out_d[i, 4] = W[(_O + 13) * B + t]
            out_d[i, 5] = W[(_O + 14) * B + t]
            out_d[i, 6] = W[(_O + 15) * B + t]
            out_d[i, 7] = W[(_O + 16) * B + t]
            out_d[i, 8] = W[(_O + 17) * B + t]
    else:
        for t in range(m):
            i = s0 + t
            out_r[i, 0] = W[(_O + 0) * B + t]
            out_r[i, 1] = W[(_O + 1) * B + t]
            out_r[i, 2] = W[(_O + 2) * B + t]
        for t in range(m):
            i = s0 + t
            out_d[i, 0] = W[(_O + 3) * B + t]
            out_d[i, 1] = W[(_O + 4) * B + t]
            out_d[i, 2] = W[(_O + 5) * B + t]


def _build(stamp: str):
    """The entry-point kernel, closing over ``stamp`` (its cache key, see the module)."""

    @njit(cache=True, nogil=True, error_model="numpy")
    def tangent_blocks(b0, b1, kind, n, sign, check, tol, rc, sc, ec, series_below, vr, vd,
                       xr, xd, out_r, out_d, bad):
        """The operator ``kind`` of the coordinates ``vr + ε vd`` ``(N, 3)``, blocks b0 … b1 − 1.

        Args:
            kind: :data:`DCAY`, :data:`DCAY_INV`, :data:`DEXP` or :data:`DEXP_INV`.
            n: the Cayley order (ignored by dexp).
            sign: +1.0, or −1.0 for the transpose (the body operator).
            check: flag poses near the reference's singular set (dcay_n⁻¹: q_n = 0, with the
                chart-margin rule of ``dcay_inv_kernel`` in apply mode; dexp⁻¹: θ = 2kπ).
            tol: the flagging tolerance (wider than the reference's own, see the caller).
            rc, sc: ascending coefficients of r_n and s_n (float64, Cayley kinds).
            ec: (6, T) Taylor coefficients (value, derivative) of the even functions — dexp:
                sinc, c₁, c₂; dexp⁻¹: c₃ — in ascending powers of θ².
            series_below: θ² below which the series are used.
            xr, xd: ``(N, 3)`` vectors to apply the operator to (apply mode), or ``(0, 3)``.
            out_r, out_d: ``(N, 9)`` row-major tensors (tensor mode) or ``(N, 3)`` (apply
                mode), C-contiguous.
            bad: ``(nblocks,)`` int8 block flags (see the module).
        """
        if stamp == "":
            return
        prefer_wide_vectors()
        N = vr.shape[0]
        apply = xr.shape[0] > 0
        cayley = kind == DCAY or kind == DCAY_INV
        W = np.empty(_ROWS * B)
        width = out_r.shape[1]
        for blk in range(b0, b1):
            s0 = blk * B
            m = min(B, N - s0)
            if m < B:  # the last block: zero coordinates in the unused lanes (finite results)
                for j in range(12):
                    for t in range(B):
                        W[j * B + t] = 0.0
            _load3(vr, s0, m, W, _VX)
            _load3(vd, s0, m, W, _VU)
            if apply:
                _load3(xr, s0, m, W, _XP)
                _load3(xd, s0, m, W, _XPD)
            for t in range(B):
                x, y, z = W[_VX * B + t], W[_VY * B + t], W[_VZ * B + t]
                u, v, w = W[_VU * B + t], W[_VV * B + t], W[_VW * B + t]
                W[_YR * B + t] = _dot3(x, y, z, x, y, z)
                W[_YD * B + t] = 2.0 * _dot3(x, y, z, u, v, w)
            if cayley:
                badb = _cayley_coefficients(kind, n, check, tol, apply, rc, sc, W)
            else:
                badb = _exp_coefficients(kind, check, tol, ec, series_below, W)
            if apply:
                _apply_block(W, sign)
            else:
                _tensor_block(W, sign)
            _copy_rows(W, width, m, out_r, out_d, s0)
            bad[blk] = badb

    return tangent_blocks


tangent_blocks = _build(source_stamp(__file__, _jit.__file__))
