"""The numba FK kernel: placements and LOCAL twists of every node and frame (imports numba).

Loaded lazily by :mod:`dualkin.bridge.fast`; see there for the public entry point and the
packing of a :class:`~dualkin.bridge.model.DualModel` into the arrays used here
(:class:`dualkin.bridge.fast.pack.PackedModel`).

Layout. The batch is cut into blocks of :data:`BLOCK` configurations, claimed by the
threads from an atomic counter (:func:`fk_blocks`, :mod:`dualkin._parallel`; numba's
``prange`` cost 45–90 µs per call to start on this machine). Inside a block everything is
structure-of-arrays with the batch innermost and contiguous: the block's q and v transposed into ``QV[(row)·BLOCK + t]``, and
node i's 8 dual-quaternion components then 6 twist components (ω, v) in
``W[(14·i + row)·BLOCK + t]``. BLOCK is a compile-time constant, so all rows of one node
sit at constant distances and LLVM needs few overlap checks per loop to vectorise it
(the rules the loops follow are listed below ``_tuple8``): every per-node loop is
straight-line code over t, its trig the branch-free :func:`dualkin._jit.sincos`. The
output arrays are (node, component, batch) — the layout of the numpy reference
(:mod:`dualkin.bridge.fk`). When they are laid out for non-temporal stores (large
outputs), a one-dof node's loops write its rows there as they compute them, in runs of 32
configurations (loads and stores declared independent to LLVM, :func:`dualkin._jit.row_load`,
so that such a loop of 25–40 rows still vectorises); every other node is copied out
after its loops, while its rows are still in L1.

Per node (paper notation; DESIGN.md conventions): the local transform A = P ⊗ M_j(q) of
the node (P its constant placement, M_j its joint motion), the world placement
oMᵢ = oM_parent ⊗ A (Eq. 21 product), and the LOCAL twist
vᵢ = Δ(A)ᵀ v_parent + S(q) q̇ (Pinocchio's ``liMi.actInv(v[parent]) + jdata.v``), with
Δ(A)ᵀ(ω + εv) = Rᵀω + ε(Rᵀv − p' × Rᵀω), p' = Rᵀp = 2 vec(r* s). Revolute and prismatic
nodes use the precomputed P and P ⊗ E₁ (A = cos(θ/2) P + sin(θ/2) P⊗u, A = P + x P⊗(ε½u));
the other kinds build M_j and multiply.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..._jit import (
    _FM,
    SINCOS_LIMIT,
    array_at,
    atomic_cas,
    cpu_relax,
    no_inline,
    prefer_wide_vectors,
    row_load,
    row_store,
    sincos,
    store_fence,
    stream_store,
    stream_store8,
)
from ..._jit import atomic_add as _atomic_add
from ..._parallel import (
    SLOT_ACCEPTED,
    SLOT_ARGS,
    SLOT_FINISHED,
    SLOT_POSTED,
    SLOT_PYJOBS,
    SLOT_SIZE,
)

# Every function here is compiled with ``_nrt=False``: no reference counting of arrays.
# With numba's runtime (NRT) on, each array view (a row slice, an argument passed on)
# costs an atomic increment and decrement of its owner's count: at 8 configurations a
# call, 57 % of the kernel's time went to NRT_incref / NRT_decref, ≈ 0.46 µs per node and
# block (≈ 0.9 ns per node and configuration at blocks of 512), and the counts of the
# model and output arrays are shared by both threads' cache lines. Without NRT the
# kernel's fixed cost at 8 configurations fell from 7.0 to 3.5 µs (ur5), a 50-joint
# chain from 30.8 to 13.9 µs, and numba's unboxing of a call's array arguments no
# longer allocates a MemInfo for each (dispatch 2.1 → 1.1 µs for 17 arrays). The price:
# these functions allocate no arrays and return none (the caller's arrays, views of
# them and :func:`dualkin._jit.array_at` views of published memory only), which is how
# they were written anyway.

#: configurations per block (compile-time constant), and the stride of the block's rows.
#: Measured on panda, talos_full and tiago_dual (benchmarks/README.md): 256 was 1.5–2×
#: faster than 64 (longer vector loops, fewer per-node overheads, longer contiguous runs in
#: the output rows) and 512 another 3–9 % faster than 256; each node's rows are copied out
#: while still in cache, so the block's W may exceed L2 for large robots. 528 = 512 + 16
#: rather than 512: with rows exactly 4 kB apart every row's element t falls in the same
#: L1 set (48 kB, 12 ways: 4 kB per way) and a node's loop streams 15–17 rows, more than
#: the ways; rows 4224 B apart (still 64-byte multiples) were 3–7 % faster with two
#: threads (panda with v, tiago_dual; alternating processes, medians).
BLOCK = 528

_ROWS = 14

#: |norm − 1| of a unit block of q beyond which the block is flagged (the value of
#: dualkin.bridge.model.UNIT_BLOCK_TOLERANCE; tests/test_kernel.py checks they agree)
UNIT_TOLERANCE = 1e-10

#: the largest finite float64 (|x| beyond it: inf or NaN)
_FINITE_MAX = 1.7976931348623157e308

# node kinds: same codes as dualkin.bridge.model.JointKind
K_FIXED = 0
K_REVOLUTE = 1
K_PRISMATIC = 2
K_HELICAL = 3
K_TRANSLATION = 4
K_SPHERICAL = 5
K_FREEFLYER = 6
K_PLANAR = 7
K_SPHERICAL_ZYX = 8
K_UNIVERSAL = 9
K_ELLIPSOID = 10

# how a one-dof node gets its angle (or displacement): bit 0 unbounded (cos, sin) pair,
# bit 1 mimic (θ = scaling·q + offset)
M_UNBOUNDED = 1
M_MIMIC = 2


@njit(_nrt=False, cache=True, inline="always", fastmath=_FM, error_model="numpy")
def _qmul(a0, a1, a2, a3, b0, b1, b2, b3):
    return (
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    )


@njit(_nrt=False, cache=True, inline="always", fastmath=_FM, error_model="numpy")
def _dqmul(a, b):
    """Dual-quaternion product of 8-tuples [r; s] (Eq. 21): r_a r_b + ε(r_a s_b + s_a r_b)."""
    r = _qmul(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3])
    d1 = _qmul(a[0], a[1], a[2], a[3], b[4], b[5], b[6], b[7])
    d2 = _qmul(a[4], a[5], a[6], a[7], b[0], b[1], b[2], b[3])
    return (r[0], r[1], r[2], r[3], d1[0] + d2[0], d1[1] + d2[1], d1[2] + d2[2], d1[3] + d2[3])


@njit(_nrt=False, cache=True, inline="always", fastmath=_FM, error_model="numpy")
def _one_dof_product(X, c, s, Pt, E):
    """X ⊗ (c P + s P⊗E₁): a one-dof node's placement from its parent's, as 8-tuples."""
    A = (c * Pt[0] + s * E[0], c * Pt[1] + s * E[1], c * Pt[2] + s * E[2],
         c * Pt[3] + s * E[3], c * Pt[4] + s * E[4], c * Pt[5] + s * E[5],
         c * Pt[6] + s * E[6], c * Pt[7] + s * E[7])
    return _dqmul(X, A)


@njit(_nrt=False, cache=True, inline="always", fastmath=_FM, error_model="numpy")
def _act_inv(a, w0, w1, w2, u0, u1, u2):
    """Δ(â)ᵀ (ω + εv) for a unit dual quaternion â = [r; s]: ``M.actInv`` on [ω; v]."""
    rw, rx, ry, rz = a[0], a[1], a[2], a[3]
    sw, sx, sy, sz = a[4], a[5], a[6], a[7]
    xx, yy, zz = rx * rx, ry * ry, rz * rz
    xy, xz, yz = rx * ry, rx * rz, ry * rz
    wx, wy, wz = rw * rx, rw * ry, rw * rz
    R00 = 1.0 - 2.0 * (yy + zz)
    R01 = 2.0 * (xy - wz)
    R02 = 2.0 * (xz + wy)
    R10 = 2.0 * (xy + wz)
    R11 = 1.0 - 2.0 * (xx + zz)
    R12 = 2.0 * (yz - wx)
    R20 = 2.0 * (xz - wy)
    R21 = 2.0 * (yz + wx)
    R22 = 1.0 - 2.0 * (xx + yy)
    o0 = R00 * w0 + R10 * w1 + R20 * w2
    o1 = R01 * w0 + R11 * w1 + R21 * w2
    o2 = R02 * w0 + R12 * w1 + R22 * w2
    # p' = Rᵀp = 2 vec(r* s) = 2 (rw s_v − sw r_v − r_v × s_v)
    p0 = 2.0 * (rw * sx - sw * rx - (ry * sz - rz * sy))
    p1 = 2.0 * (rw * sy - sw * ry - (rz * sx - rx * sz))
    p2 = 2.0 * (rw * sz - sw * rz - (rx * sy - ry * sx))
    l0 = R00 * u0 + R10 * u1 + R20 * u2 - (p1 * o2 - p2 * o1)
    l1 = R01 * u0 + R11 * u1 + R21 * u2 - (p2 * o0 - p0 * o2)
    l2 = R02 * u0 + R12 * u1 + R22 * u2 - (p0 * o1 - p1 * o0)
    return o0, o1, o2, l0, l1, l2


@njit(_nrt=False, cache=True, inline="always", fastmath=_FM, error_model="numpy")
def _half_from_unit(c, s):
    """(cos θ/2, sin θ/2) of θ = atan2(s, c) ∈ (−π, π] from a unit (c, s), without atan2.

    Two stable branches chosen by selects: c ≥ 0 from √((1 + c)/2), c < 0 from √((1 − c)/2);
    the sign of sin θ/2 follows s (copysign, so s = −0 gives −π like atan2).
    """
    hp = np.sqrt(0.5 * (1.0 + c)) if c >= 0.0 else 1.0
    hm = np.sqrt(0.5 * (1.0 - c)) if c < 0.0 else 1.0
    sgn = np.copysign(1.0, s)
    ch = hp if c >= 0.0 else abs(s) / (2.0 * hm)
    sh = s / (2.0 * hp) if c >= 0.0 else sgn * hm
    return ch, sh


@njit(_nrt=False, cache=True, inline="always", fastmath=_FM, error_model="numpy")
def _tuple8(a, k):
    return (a[k, 0], a[k, 1], a[k, 2], a[k, 3], a[k, 4], a[k, 5], a[k, 6], a[k, 7])


@njit(_nrt=False, cache=True, inline="always", fastmath=_FM, error_model="numpy")
def _tuple21(a, k):
    return (a[k, 0], a[k, 1], a[k, 2], a[k, 3], a[k, 4], a[k, 5], a[k, 6], a[k, 7], a[k, 8],
            a[k, 9], a[k, 10], a[k, 11], a[k, 12], a[k, 13], a[k, 14], a[k, 15], a[k, 16],
            a[k, 17], a[k, 18], a[k, 19], a[k, 20])


# How the loops over t are written, so that LLVM vectorises them (checked with
# -pass-remarks=loop-vectorize on numba 0.68 / LLVM 20):
# * no array is passed to another function inside a loop (numba reference-counts it there);
#   helpers take and return scalars and tuples only (but for the inline="always" store
#   helpers _store8/_store6, inlined by numba before it counts references), and tuples are
#   never indexed by a loop variable (numba spills them to the stack; the store helpers'
#   constant-count loops are unrolled first);
# * arrays are indexed by a non-negative constant + t, t from 0, through views (no
#   wraparound select; a loop over range(m32, m) lost its vectorisation to it, 3× slower);
# * a loop touches at most ≈ 20 rows in all: LLVM cannot prove that a node's rows and its
#   parent's rows in W are disjoint and gives up ("too many memory checks") beyond that, so
#   placements and twists are separate loops, and a generic node's product is split in
#   two (real part, dual part). The streamed loops of the one-dof nodes (25–40 rows) get
#   round it: every load and store there is one of dualkin._jit's scoped no-alias
#   accesses (row_load, row_store, stream_store), which need no run-time check, in a
#   function marked no_inline (the promise holds within one call).


@njit(_nrt=False, cache=True, inline="always", fastmath=_FM, error_model="numpy")
def _store8(W, oi, out, base, s1, t, O):
    """Rows oi + r·BLOCK of W and ``out[base + r·s1 + t]`` (streamed) = O[r], r < 8."""
    for r in range(8):
        row_store(W, oi + r * BLOCK + t, O[r])
        stream_store(out, base + r * s1 + t, O[r])


@njit(_nrt=False, cache=True, inline="always", fastmath=_FM, error_model="numpy")
def _store6(W, oi, out, base, s1, t, O):
    """:func:`_store8` for the six twist rows."""
    for r in range(6):
        row_store(W, oi + r * BLOCK + t, O[r])
        stream_store(out, base + r * s1 + t, O[r])


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _copy_tail(W, src, out, base, s1, rows, t0, m):
    """out[base + r·s1 + t] = W[src + r·BLOCK + t] for r < rows, t0 ≤ t < m (ordinary
    stores: the configurations after the streamed loop's last multiple of 32)."""
    for r in range(rows):
        for t in range(t0, m):
            out[base + r * s1 + t] = W[src + r * BLOCK + t]


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _coef_one_dof(QV, CS, iq, kind, mode, scale, offset, m):
    """Rows c₀, c₁ of CS with A = c₀ P + c₁ (P ⊗ E₁): (cos θ/2, sin θ/2) or (1, x)."""
    prefer_wide_vectors()
    Q = QV[iq * BLOCK : (iq + 2) * BLOCK]
    C0 = CS[:BLOCK]
    C1 = CS[BLOCK : 2 * BLOCK]
    if kind == K_PRISMATIC:
        for t in range(m):
            C0[t] = 1.0
            C1[t] = scale * Q[t] + offset if mode & M_MIMIC else Q[t]
    elif mode == 0:
        for t in range(m):
            sh, ch = sincos(0.5 * Q[t])
            C0[t] = ch
            C1[t] = sh
    elif mode == M_UNBOUNDED:
        for t in range(m):
            ch, sh = _half_from_unit(Q[t], Q[BLOCK + t])
            C0[t] = ch
            C1[t] = sh
    elif mode == M_MIMIC:
        for t in range(m):
            sh, ch = sincos(0.5 * (scale * Q[t] + offset))
            C0[t] = ch
            C1[t] = sh
    else:
        for t in range(m):
            sh, ch = sincos(0.5 * (scale * np.arctan2(Q[BLOCK + t], Q[t]) + offset))
            C0[t] = ch
            C1[t] = sh


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _place_one_dof(W, CS, i, p, Pt, E, m, out, base, s1, stream):
    """oMᵢ = oM_p ⊗ (c₀ P + c₁ P⊗E₁); streamed to ``out`` as well with ``stream``.

    ``out``, ``base``, ``s1``: the output array (flat), the element of node i's first
    component at the block's first configuration, the component stride (see
    :func:`_copy_rows`). With ``stream`` the first ``m − m mod 32`` configurations are
    computed by a loop that also writes ``out`` with non-temporal stores (scoped
    no-alias accesses, :func:`dualkin._jit.row_load`), the rest as without and copied
    out with ordinary stores; returns whether ``out`` was written (else the caller
    copies the rows, :func:`_put_rows`).
    """
    prefer_wide_vectors()
    no_inline()
    op = _ROWS * p * BLOCK
    oi = _ROWS * i * BLOCK
    m32 = m - m % 32 if stream else 0
    for t in range(m32):
        c = row_load(CS, t)
        s = row_load(CS, BLOCK + t)
        X = (row_load(W, op + t), row_load(W, op + BLOCK + t), row_load(W, op + 2 * BLOCK + t),
             row_load(W, op + 3 * BLOCK + t), row_load(W, op + 4 * BLOCK + t),
             row_load(W, op + 5 * BLOCK + t), row_load(W, op + 6 * BLOCK + t),
             row_load(W, op + 7 * BLOCK + t))
        O = _one_dof_product(X, c, s, Pt, E)
        _store8(W, oi, out, base, s1, t, O)
    Wp = W[op + m32 : op + 8 * BLOCK]
    Wi = W[oi + m32 : oi + 8 * BLOCK]
    C0 = CS[m32:BLOCK]
    C1 = CS[BLOCK + m32 : 2 * BLOCK]
    for t in range(m - m32):
        c = C0[t]
        s = C1[t]
        X = (Wp[t], Wp[BLOCK + t], Wp[2 * BLOCK + t], Wp[3 * BLOCK + t], Wp[4 * BLOCK + t],
             Wp[5 * BLOCK + t], Wp[6 * BLOCK + t], Wp[7 * BLOCK + t])
        O = _one_dof_product(X, c, s, Pt, E)
        Wi[t] = O[0]
        Wi[BLOCK + t] = O[1]
        Wi[2 * BLOCK + t] = O[2]
        Wi[3 * BLOCK + t] = O[3]
        Wi[4 * BLOCK + t] = O[4]
        Wi[5 * BLOCK + t] = O[5]
        Wi[6 * BLOCK + t] = O[6]
        Wi[7 * BLOCK + t] = O[7]
    if stream:
        _copy_tail(W, oi, out, base, s1, 8, m32, m)
    return stream


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _place_revolute_q(W, QV, i, p, iq, Pt, E, m, out, base, s1, stream):
    """oMᵢ = oM_p ⊗ (cos θ/2 · P + sin θ/2 · P⊗E₁) with the sincos in the same loop.

    One pass instead of :func:`_coef_one_dof` + :func:`_place_one_dof` (storing c, s as
    well in this loop stopped LLVM from vectorising it: too many rows to check for
    overlap); the twist pass, if any, takes its own sincos of q (:func:`_twist_revolute`).
    ``out``, ``base``, ``s1``, ``stream`` and the return value as in
    :func:`_place_one_dof`.
    """
    prefer_wide_vectors()
    no_inline()
    op = _ROWS * p * BLOCK
    oi = _ROWS * i * BLOCK
    oq = iq * BLOCK
    m32 = m - m % 32 if stream else 0
    for t in range(m32):
        s, c = sincos(0.5 * row_load(QV, oq + t))
        X = (row_load(W, op + t), row_load(W, op + BLOCK + t), row_load(W, op + 2 * BLOCK + t),
             row_load(W, op + 3 * BLOCK + t), row_load(W, op + 4 * BLOCK + t),
             row_load(W, op + 5 * BLOCK + t), row_load(W, op + 6 * BLOCK + t),
             row_load(W, op + 7 * BLOCK + t))
        O = _one_dof_product(X, c, s, Pt, E)
        _store8(W, oi, out, base, s1, t, O)
    Wp = W[op + m32 : op + 8 * BLOCK]
    Wi = W[oi + m32 : oi + 8 * BLOCK]
    Q = QV[oq + m32 : oq + BLOCK]
    for t in range(m - m32):
        s, c = sincos(0.5 * Q[t])
        X = (Wp[t], Wp[BLOCK + t], Wp[2 * BLOCK + t], Wp[3 * BLOCK + t], Wp[4 * BLOCK + t],
             Wp[5 * BLOCK + t], Wp[6 * BLOCK + t], Wp[7 * BLOCK + t])
        O = _one_dof_product(X, c, s, Pt, E)
        Wi[t] = O[0]
        Wi[BLOCK + t] = O[1]
        Wi[2 * BLOCK + t] = O[2]
        Wi[3 * BLOCK + t] = O[3]
        Wi[4 * BLOCK + t] = O[4]
        Wi[5 * BLOCK + t] = O[5]
        Wi[6 * BLOCK + t] = O[6]
        Wi[7 * BLOCK + t] = O[7]
    if stream:
        _copy_tail(W, oi, out, base, s1, 8, m32, m)
    return stream


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _twist_one_dof(W, QV, CS, i, p, ivr, Pt, E, w, m, out, base, s1, stream):
    """vᵢ = Δ(A)ᵀ v_p + screw · q̇ with A = c₀ P + c₁ P⊗E₁ (``out`` … as in
    :func:`_place_one_dof`, for the twist rows)."""
    prefer_wide_vectors()
    no_inline()
    op = (_ROWS * p + 8) * BLOCK
    oi = (_ROWS * i + 8) * BLOCK
    ov = ivr * BLOCK
    m32 = m - m % 32 if stream else 0
    for t in range(m32):
        c = row_load(CS, t)
        s = row_load(CS, BLOCK + t)
        A = (c * Pt[0] + s * E[0], c * Pt[1] + s * E[1], c * Pt[2] + s * E[2],
             c * Pt[3] + s * E[3], c * Pt[4] + s * E[4], c * Pt[5] + s * E[5],
             c * Pt[6] + s * E[6], c * Pt[7] + s * E[7])
        T = _act_inv(A, row_load(W, op + t), row_load(W, op + BLOCK + t),
                     row_load(W, op + 2 * BLOCK + t), row_load(W, op + 3 * BLOCK + t),
                     row_load(W, op + 4 * BLOCK + t), row_load(W, op + 5 * BLOCK + t))
        vq = row_load(QV, ov + t)
        _store6(W, oi, out, base, s1, t, (T[0] + w[0] * vq, T[1] + w[1] * vq, T[2] + w[2] * vq,
                                          T[3] + w[3] * vq, T[4] + w[4] * vq, T[5] + w[5] * vq))
    Wp = W[op + m32 : op + 6 * BLOCK]
    Wi = W[oi + m32 : oi + 6 * BLOCK]
    V = QV[ov + m32 : ov + BLOCK]
    C0 = CS[m32:BLOCK]
    C1 = CS[BLOCK + m32 : 2 * BLOCK]
    for t in range(m - m32):
        c = C0[t]
        s = C1[t]
        A = (c * Pt[0] + s * E[0], c * Pt[1] + s * E[1], c * Pt[2] + s * E[2],
             c * Pt[3] + s * E[3], c * Pt[4] + s * E[4], c * Pt[5] + s * E[5],
             c * Pt[6] + s * E[6], c * Pt[7] + s * E[7])
        T = _act_inv(A, Wp[t], Wp[BLOCK + t], Wp[2 * BLOCK + t], Wp[3 * BLOCK + t],
                     Wp[4 * BLOCK + t], Wp[5 * BLOCK + t])
        vq = V[t]
        Wi[t] = T[0] + w[0] * vq
        Wi[BLOCK + t] = T[1] + w[1] * vq
        Wi[2 * BLOCK + t] = T[2] + w[2] * vq
        Wi[3 * BLOCK + t] = T[3] + w[3] * vq
        Wi[4 * BLOCK + t] = T[4] + w[4] * vq
        Wi[5 * BLOCK + t] = T[5] + w[5] * vq
    if stream:
        _copy_tail(W, oi, out, base, s1, 6, m32, m)
    return stream


@njit(_nrt=False, cache=True, inline="always", fastmath=_FM, error_model="numpy")
def _ad_inv_const(G, w0, w1, w2, u0, u1, u2):
    """Δ(P)ᵀ (ω + εv) of the constant placement P from its packed 3×3 blocks.

    ``G`` = (Rᵀ row-major (9), C = −Rᵀ p̂ row-major (9)): (Rᵀω, Rᵀv + Cω).
    """
    o0 = G[0] * w0 + G[1] * w1 + G[2] * w2
    o1 = G[3] * w0 + G[4] * w1 + G[5] * w2
    o2 = G[6] * w0 + G[7] * w1 + G[8] * w2
    l0 = G[0] * u0 + G[1] * u1 + G[2] * u2 + G[9] * w0 + G[10] * w1 + G[11] * w2
    l1 = G[3] * u0 + G[4] * u1 + G[5] * u2 + G[12] * w0 + G[13] * w1 + G[14] * w2
    l2 = G[6] * u0 + G[7] * u1 + G[8] * u2 + G[15] * w0 + G[16] * w1 + G[17] * w2
    return o0, o1, o2, l0, l1, l2


@njit(_nrt=False, cache=True, inline="always", fastmath=_FM, error_model="numpy")
def _full_angle(x, ch, sh, from_q):
    """(cos θ, sin θ): of the angle x itself (``from_q``) or from its half-angle (ch, sh)."""
    s, c = sincos(x)
    if from_q:
        return c, s
    return ch * ch - sh * sh, 2.0 * ch * sh


@njit(_nrt=False, cache=True, inline="always", fastmath=_FM, error_model="numpy")
def _rotated_twist(ax, c, sn, T, w, vq):
    """R_u(θ)ᵀ T + screw · q̇ for an aligned axis (ax 1, 2, 3 = ±e_x, ±e_y, ±e_z; sn signed)."""
    if ax == 3:
        return (c * T[0] + sn * T[1] + w[0] * vq, c * T[1] - sn * T[0] + w[1] * vq,
                T[2] + w[2] * vq, c * T[3] + sn * T[4] + w[3] * vq,
                c * T[4] - sn * T[3] + w[4] * vq, T[5] + w[5] * vq)
    if ax == 1:
        return (T[0] + w[0] * vq, c * T[1] + sn * T[2] + w[1] * vq,
                c * T[2] - sn * T[1] + w[2] * vq, T[3] + w[3] * vq,
                c * T[4] + sn * T[5] + w[4] * vq, c * T[5] - sn * T[4] + w[5] * vq)
    return (c * T[0] - sn * T[2] + w[0] * vq, T[1] + w[1] * vq,
            c * T[2] + sn * T[0] + w[2] * vq, c * T[3] - sn * T[5] + w[3] * vq,
            T[4] + w[4] * vq, c * T[5] + sn * T[3] + w[5] * vq)


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _twist_revolute_streamed(W, QV, CS, i, p, iq, ivr, G, ax, sg, w, m32, from_q, out, base,
                             s1):
    """The first m32 configurations of :func:`_twist_revolute` for an aligned axis, written
    to W and streamed to ``out`` (scoped no-alias accesses; m32 a multiple of 32).

    The three loops differ only in the literal axis given to :func:`_rotated_twist`, so
    that each is straight-line code (with ``ax`` itself there, LLVM would have to unswitch
    the loop to vectorise it).
    """
    prefer_wide_vectors()
    no_inline()
    op = (_ROWS * p + 8) * BLOCK
    oi = (_ROWS * i + 8) * BLOCK
    ov = ivr * BLOCK
    oq = iq * BLOCK
    if ax == 3:
        for t in range(m32):
            c, sn = _full_angle(row_load(QV, oq + t), row_load(CS, t), row_load(CS, BLOCK + t),
                                from_q)
            T = _ad_inv_const(G, row_load(W, op + t), row_load(W, op + BLOCK + t),
                              row_load(W, op + 2 * BLOCK + t), row_load(W, op + 3 * BLOCK + t),
                              row_load(W, op + 4 * BLOCK + t), row_load(W, op + 5 * BLOCK + t))
            _store6(W, oi, out, base, s1, t, _rotated_twist(3, c, sg * sn, T, w,
                                                            row_load(QV, ov + t)))
    elif ax == 1:
        for t in range(m32):
            c, sn = _full_angle(row_load(QV, oq + t), row_load(CS, t), row_load(CS, BLOCK + t),
                                from_q)
            T = _ad_inv_const(G, row_load(W, op + t), row_load(W, op + BLOCK + t),
                              row_load(W, op + 2 * BLOCK + t), row_load(W, op + 3 * BLOCK + t),
                              row_load(W, op + 4 * BLOCK + t), row_load(W, op + 5 * BLOCK + t))
            _store6(W, oi, out, base, s1, t, _rotated_twist(1, c, sg * sn, T, w,
                                                            row_load(QV, ov + t)))
    else:
        for t in range(m32):
            c, sn = _full_angle(row_load(QV, oq + t), row_load(CS, t), row_load(CS, BLOCK + t),
                                from_q)
            T = _ad_inv_const(G, row_load(W, op + t), row_load(W, op + BLOCK + t),
                              row_load(W, op + 2 * BLOCK + t), row_load(W, op + 3 * BLOCK + t),
                              row_load(W, op + 4 * BLOCK + t), row_load(W, op + 5 * BLOCK + t))
            _store6(W, oi, out, base, s1, t, _rotated_twist(2, c, sg * sn, T, w,
                                                            row_load(QV, ov + t)))


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _twist_revolute(W, QV, CS, i, p, iq, ivr, G, ax, sg, w, m, from_q, out, base, s1,
                    stream):
    """vᵢ = Δ(M(θ))ᵀ Δ(P)ᵀ v_p + screw · q̇ of a revolute node (A = P ⊗ M(θ)).

    M(θ) is a rotation by θ about the node's unit axis **u**, so Δ(M)ᵀ rotates both parts
    of the twist by −θ: R_u(θ)ᵀx = c x − s (**u** × x) + (1 − c)(**u**·x) **u** with
    (c, s) = (cos θ, sin θ) of the angle in q's row ``iq`` (``from_q``: a revolute joint
    whose placement loop left no half-angle rows) or from the half-angle rows of CS (mimic
    and unbounded joints, :func:`_coef_one_dof`). ``ax`` 1, 2, 3 for **u** = ±e_x,
    ±e_y, ±e_z (``sg`` the sign; 4 multiply-adds per vector), 0 for any other axis (in
    ``w[0:3]``/``|w|``: the general formula). 30 % fewer operations than
    :func:`_twist_one_dof` (which rebuilds A and the rotation of its quaternion).
    ``out``, ``base``, ``s1``, ``stream`` and the return value as in
    :func:`_place_one_dof`, for an aligned axis (the streamed part:
    :func:`_twist_revolute_streamed`); a general axis is left to the caller's copy.
    """
    prefer_wide_vectors()
    streamed = stream and ax != 0
    m32 = m - m % 32 if streamed else 0
    if m32:
        _twist_revolute_streamed(W, QV, CS, i, p, iq, ivr, G, ax, sg, w, m32, from_q, out,
                                 base, s1)
    Wp = W[(_ROWS * p + 8) * BLOCK + m32 : _ROWS * (p + 1) * BLOCK]
    Wi = W[(_ROWS * i + 8) * BLOCK + m32 : _ROWS * (i + 1) * BLOCK]
    V = QV[ivr * BLOCK + m32 : (ivr + 1) * BLOCK]
    Q = QV[iq * BLOCK + m32 : (iq + 1) * BLOCK]
    C0 = CS[m32:BLOCK]
    C1 = CS[BLOCK + m32 : 2 * BLOCK]
    if ax == 3:
        for t in range(m - m32):
            c, sn = _full_angle(Q[t], C0[t], C1[t], from_q)
            sn = sg * sn
            T = _ad_inv_const(G, Wp[t], Wp[BLOCK + t], Wp[2 * BLOCK + t], Wp[3 * BLOCK + t],
                              Wp[4 * BLOCK + t], Wp[5 * BLOCK + t])
            vq = V[t]
            Wi[t] = c * T[0] + sn * T[1] + w[0] * vq
            Wi[BLOCK + t] = c * T[1] - sn * T[0] + w[1] * vq
            Wi[2 * BLOCK + t] = T[2] + w[2] * vq
            Wi[3 * BLOCK + t] = c * T[3] + sn * T[4] + w[3] * vq
            Wi[4 * BLOCK + t] = c * T[4] - sn * T[3] + w[4] * vq
            Wi[5 * BLOCK + t] = T[5] + w[5] * vq
    elif ax == 1:
        for t in range(m - m32):
            c, sn = _full_angle(Q[t], C0[t], C1[t], from_q)
            sn = sg * sn
            T = _ad_inv_const(G, Wp[t], Wp[BLOCK + t], Wp[2 * BLOCK + t], Wp[3 * BLOCK + t],
                              Wp[4 * BLOCK + t], Wp[5 * BLOCK + t])
            vq = V[t]
            Wi[t] = T[0] + w[0] * vq
            Wi[BLOCK + t] = c * T[1] + sn * T[2] + w[1] * vq
            Wi[2 * BLOCK + t] = c * T[2] - sn * T[1] + w[2] * vq
            Wi[3 * BLOCK + t] = T[3] + w[3] * vq
            Wi[4 * BLOCK + t] = c * T[4] + sn * T[5] + w[4] * vq
            Wi[5 * BLOCK + t] = c * T[5] - sn * T[4] + w[5] * vq
    elif ax == 2:
        for t in range(m - m32):
            c, sn = _full_angle(Q[t], C0[t], C1[t], from_q)
            sn = sg * sn
            T = _ad_inv_const(G, Wp[t], Wp[BLOCK + t], Wp[2 * BLOCK + t], Wp[3 * BLOCK + t],
                              Wp[4 * BLOCK + t], Wp[5 * BLOCK + t])
            vq = V[t]
            Wi[t] = c * T[0] - sn * T[2] + w[0] * vq
            Wi[BLOCK + t] = T[1] + w[1] * vq
            Wi[2 * BLOCK + t] = c * T[2] + sn * T[0] + w[2] * vq
            Wi[3 * BLOCK + t] = c * T[3] - sn * T[5] + w[3] * vq
            Wi[4 * BLOCK + t] = T[4] + w[4] * vq
            Wi[5 * BLOCK + t] = c * T[5] + sn * T[3] + w[5] * vq
    else:
        u0, u1, u2 = G[18], G[19], G[20]
        for t in range(m - m32):
            c, sn = _full_angle(Q[t], C0[t], C1[t], from_q)
            e = 1.0 - c
            T = _ad_inv_const(G, Wp[t], Wp[BLOCK + t], Wp[2 * BLOCK + t], Wp[3 * BLOCK + t],
                              Wp[4 * BLOCK + t], Wp[5 * BLOCK + t])
            vq = V[t]
            d = e * (u0 * T[0] + u1 * T[1] + u2 * T[2])
            Wi[t] = c * T[0] - sn * (u1 * T[2] - u2 * T[1]) + d * u0 + w[0] * vq
            Wi[BLOCK + t] = c * T[1] - sn * (u2 * T[0] - u0 * T[2]) + d * u1 + w[1] * vq
            Wi[2 * BLOCK + t] = c * T[2] - sn * (u0 * T[1] - u1 * T[0]) + d * u2 + w[2] * vq
            d = e * (u0 * T[3] + u1 * T[4] + u2 * T[5])
            Wi[3 * BLOCK + t] = c * T[3] - sn * (u1 * T[5] - u2 * T[4]) + d * u0 + w[3] * vq
            Wi[4 * BLOCK + t] = c * T[4] - sn * (u2 * T[3] - u0 * T[5]) + d * u1 + w[4] * vq
            Wi[5 * BLOCK + t] = c * T[5] - sn * (u0 * T[4] - u1 * T[3]) + d * u2 + w[5] * vq
    if streamed:
        _copy_tail(W, (_ROWS * i + 8) * BLOCK, out, base, s1, 6, m32, m)
    return streamed


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _place_generic(W, AS, i, p, m):
    """oMᵢ = oM_p ⊗ A with A in rows 0–7 of AS (real part, then dual part: two loops)."""
    prefer_wide_vectors()
    Wp = W[_ROWS * p * BLOCK : (_ROWS * p + 8) * BLOCK]
    Wi = W[_ROWS * i * BLOCK : (_ROWS * i + 8) * BLOCK]
    for t in range(m):
        r = _qmul(Wp[t], Wp[BLOCK + t], Wp[2 * BLOCK + t], Wp[3 * BLOCK + t], AS[t],
                  AS[BLOCK + t], AS[2 * BLOCK + t], AS[3 * BLOCK + t])
        Wi[t] = r[0]
        Wi[BLOCK + t] = r[1]
        Wi[2 * BLOCK + t] = r[2]
        Wi[3 * BLOCK + t] = r[3]
    for t in range(m):
        d1 = _qmul(Wp[t], Wp[BLOCK + t], Wp[2 * BLOCK + t], Wp[3 * BLOCK + t],
                   AS[4 * BLOCK + t], AS[5 * BLOCK + t], AS[6 * BLOCK + t], AS[7 * BLOCK + t])
        d2 = _qmul(Wp[4 * BLOCK + t], Wp[5 * BLOCK + t], Wp[6 * BLOCK + t], Wp[7 * BLOCK + t],
                   AS[t], AS[BLOCK + t], AS[2 * BLOCK + t], AS[3 * BLOCK + t])
        Wi[4 * BLOCK + t] = d1[0] + d2[0]
        Wi[5 * BLOCK + t] = d1[1] + d2[1]
        Wi[6 * BLOCK + t] = d1[2] + d2[2]
        Wi[7 * BLOCK + t] = d1[3] + d2[3]


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _twist_generic(W, AS, i, p, m):
    """vᵢ = Δ(A)ᵀ v_p + S q̇ with A in rows 0–7 and S q̇ in rows 8–13 of AS."""
    prefer_wide_vectors()
    Wp = W[(_ROWS * p + 8) * BLOCK : _ROWS * (p + 1) * BLOCK]
    Wi = W[(_ROWS * i + 8) * BLOCK : _ROWS * (i + 1) * BLOCK]
    for t in range(m):
        A = (AS[t], AS[BLOCK + t], AS[2 * BLOCK + t], AS[3 * BLOCK + t], AS[4 * BLOCK + t],
             AS[5 * BLOCK + t], AS[6 * BLOCK + t], AS[7 * BLOCK + t])
        T = _act_inv(A, Wp[t], Wp[BLOCK + t], Wp[2 * BLOCK + t], Wp[3 * BLOCK + t],
                     Wp[4 * BLOCK + t], Wp[5 * BLOCK + t])
        Wi[t] = T[0]
        Wi[BLOCK + t] = T[1]
        Wi[2 * BLOCK + t] = T[2]
        Wi[3 * BLOCK + t] = T[3]
        Wi[4 * BLOCK + t] = T[4]
        Wi[5 * BLOCK + t] = T[5]
    S = AS[8 * BLOCK : 14 * BLOCK]
    for t in range(m):
        Wi[t] += S[t]
        Wi[BLOCK + t] += S[BLOCK + t]
        Wi[2 * BLOCK + t] += S[2 * BLOCK + t]
        Wi[3 * BLOCK + t] += S[3 * BLOCK + t]
        Wi[4 * BLOCK + t] += S[4 * BLOCK + t]
        Wi[5 * BLOCK + t] += S[5 * BLOCK + t]


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _local_generic(QV, AS, i, kind, mode, iq, ivr, Pt, scale, offset, pitch, vecs, screw, m,
                   with_v):
    """Rows 0–7 of AS: the local transform A = P ⊗ M_j(q) of a multi-dof (or fixed) node;
    rows 8–13: S(q) q̇ (as :func:`dualkin.bridge.fk.motion_subspace`), zero without v."""
    prefer_wide_vectors()
    zero = 0.0
    Q = QV[iq * BLOCK :]
    V = QV[ivr * BLOCK :] if with_v else QV[:0]
    for t in range(m):
        s0 = s1 = s2 = s3 = s4 = s5 = zero
        if kind == K_TRANSLATION:
            A = _dqmul(Pt, (1.0, zero, zero, zero, zero, 0.5 * Q[t], 0.5 * Q[BLOCK + t],
                            0.5 * Q[2 * BLOCK + t]))
            if with_v:
                s3, s4, s5 = V[t], V[BLOCK + t], V[2 * BLOCK + t]
        elif kind == K_SPHERICAL:
            A = _dqmul(Pt, (Q[3 * BLOCK + t], Q[t], Q[BLOCK + t], Q[2 * BLOCK + t], zero,
                            zero, zero, zero))
            if with_v:
                s0, s1, s2 = V[t], V[BLOCK + t], V[2 * BLOCK + t]
        elif kind == K_FREEFLYER:
            r0 = Q[6 * BLOCK + t]
            r1 = Q[3 * BLOCK + t]
            r2 = Q[4 * BLOCK + t]
            r3 = Q[5 * BLOCK + t]
            d = _qmul(zero, 0.5 * Q[t], 0.5 * Q[BLOCK + t], 0.5 * Q[2 * BLOCK + t], r0, r1, r2,
                      r3)
            A = _dqmul(Pt, (r0, r1, r2, r3, d[0], d[1], d[2], d[3]))
            if with_v:
                s0, s1, s2 = V[3 * BLOCK + t], V[4 * BLOCK + t], V[5 * BLOCK + t]
                s3, s4, s5 = V[t], V[BLOCK + t], V[2 * BLOCK + t]
        elif kind == K_PLANAR:
            x = Q[t]
            y = Q[BLOCK + t]
            ch, sh = _half_from_unit(Q[2 * BLOCK + t], Q[3 * BLOCK + t])
            A = _dqmul(Pt, (ch, zero, zero, sh, zero, 0.5 * (x * ch + y * sh),
                            0.5 * (y * ch - x * sh), zero))
            if with_v:
                s2, s3, s4 = V[2 * BLOCK + t], V[t], V[BLOCK + t]
        elif kind == K_SPHERICAL_ZYX:
            sa, ca = sincos(0.5 * Q[t])
            sb, cb = sincos(0.5 * Q[BLOCK + t])
            sg, cg = sincos(0.5 * Q[2 * BLOCK + t])
            rzy = _qmul(ca, zero, zero, sa, cb, zero, sb, zero)
            r = _qmul(rzy[0], rzy[1], rzy[2], rzy[3], cg, sg, zero, zero)
            A = _dqmul(Pt, (r[0], r[1], r[2], r[3], zero, zero, zero, zero))
            if with_v:
                # S columns (ω): (−sin b, cos b sin g, cos b cos g), (0, cos g, −sin g), e_x
                Cb = cb * cb - sb * sb
                Sb = 2.0 * cb * sb
                Cg = cg * cg - sg * sg
                Sg = 2.0 * cg * sg
                q0, q1, q2 = V[t], V[BLOCK + t], V[2 * BLOCK + t]
                s0 = -Sb * q0 + q2
                s1 = Cb * Sg * q0 + Cg * q1
                s2 = Cb * Cg * q0 - Sg * q1
        elif kind == K_UNIVERSAL:
            a0, a1, a2 = vecs[i, 0], vecs[i, 1], vecs[i, 2]
            b0, b1, b2 = vecs[i, 3], vecs[i, 4], vecs[i, 5]
            ab = _qmul(zero, a0, a1, a2, zero, b0, b1, b2)
            sn1, cs1 = sincos(0.5 * Q[t])
            sn2, cs2 = sincos(0.5 * Q[BLOCK + t])
            k0, k1, k2, k3 = cs1 * cs2, cs1 * sn2, sn1 * cs2, sn1 * sn2
            A = _dqmul(Pt, (k0 + k3 * ab[0], k1 * b0 + k2 * a0 + k3 * ab[1],
                            k1 * b1 + k2 * a1 + k3 * ab[2], k1 * b2 + k2 * a2 + k3 * ab[3],
                            zero, zero, zero, zero))
            if with_v:
                C2 = cs2 * cs2 - sn2 * sn2
                S2 = 2.0 * cs2 * sn2
                # column 1: R(a2, θ2)ᵀ a1 = c a1 − s (a2 × a1) + (1 − c)(a2·a1) a2
                e = (1.0 - C2) * (a0 * b0 + a1 * b1 + a2 * b2)
                x0 = b1 * a2 - b2 * a1
                x1 = b2 * a0 - b0 * a2
                x2 = b0 * a1 - b1 * a0
                q0, q1 = V[t], V[BLOCK + t]
                s0 = (C2 * a0 - S2 * x0 + e * b0) * q0 + b0 * q1
                s1 = (C2 * a1 - S2 * x1 + e * b1) * q0 + b1 * q1
                s2 = (C2 * a2 - S2 * x2 + e * b2) * q0 + b2 * q1
        elif kind == K_ELLIPSOID:
            ra, rb, rc = vecs[i, 6], vecs[i, 7], vecs[i, 8]
            sa, ca = sincos(0.5 * Q[t])
            sb, cb = sincos(0.5 * Q[BLOCK + t])
            sg, cg = sincos(0.5 * Q[2 * BLOCK + t])
            rxy = _qmul(ca, sa, zero, zero, cb, zero, sb, zero)
            r = _qmul(rxy[0], rxy[1], rxy[2], rxy[3], cg, zero, zero, sg)
            Ca = ca * ca - sa * sa
            Sa = 2.0 * ca * sa
            Cb = cb * cb - sb * sb
            Sb = 2.0 * cb * sb
            # p = diag(r) (sin b, −sin a cos b, cos a cos b)
            d = _qmul(zero, 0.5 * ra * Sb, -0.5 * rb * Sa * Cb, 0.5 * rc * Ca * Cb, r[0], r[1],
                      r[2], r[3])
            A = _dqmul(Pt, (r[0], r[1], r[2], r[3], d[0], d[1], d[2], d[3]))
            if with_v:
                Cg = cg * cg - sg * sg
                Sg = 2.0 * cg * sg
                q0, q1, q2 = V[t], V[BLOCK + t], V[2 * BLOCK + t]
                # R = R_x(a) R_y(b) R_z(c); v-part Rᵀ ∂p/∂a q̇0 + Rᵀ ∂p/∂b q̇1
                R00, R01, R02 = Cb * Cg, -Cb * Sg, Sb
                R10 = Ca * Sg + Sa * Sb * Cg
                R11 = Ca * Cg - Sa * Sb * Sg
                R12 = -Sa * Cb
                R20 = Sa * Sg - Ca * Sb * Cg
                R21 = Sa * Cg + Ca * Sb * Sg
                R22 = Ca * Cb
                da1, da2 = -rb * Ca * Cb, -rc * Sa * Cb
                db0, db1, db2 = ra * Cb, rb * Sa * Sb, -rc * Ca * Sb
                s0 = Cb * Cg * q0 + Sg * q1
                s1 = -Cb * Sg * q0 + Cg * q1
                s2 = Sb * q0 + q2
                s3 = (R10 * da1 + R20 * da2) * q0 + (R00 * db0 + R10 * db1 + R20 * db2) * q1
                s4 = (R11 * da1 + R21 * da2) * q0 + (R01 * db0 + R11 * db1 + R21 * db2) * q1
                s5 = (R12 * da1 + R22 * da2) * q0 + (R02 * db0 + R12 * db1 + R22 * db2) * q1
        elif kind == K_HELICAL:
            th = scale * Q[t] + offset if mode & M_MIMIC else Q[t]
            sh, ch = sincos(0.5 * th)
            a0, a1, a2 = vecs[i, 0], vecs[i, 1], vecs[i, 2]
            tau = 0.5 * pitch * th
            # M = (c + s u) + ε(−τ s + τ c u), τ = hθ/2
            A = _dqmul(Pt, (ch, sh * a0, sh * a1, sh * a2, -tau * sh, tau * ch * a0,
                            tau * ch * a1, tau * ch * a2))
            if with_v:
                vq = V[t]
                s0, s1, s2 = screw[i, 0] * vq, screw[i, 1] * vq, screw[i, 2] * vq
                s3, s4, s5 = screw[i, 3] * vq, screw[i, 4] * vq, screw[i, 5] * vq
        else:  # K_FIXED
            A = Pt
        AS[t] = A[0]
        AS[BLOCK + t] = A[1]
        AS[2 * BLOCK + t] = A[2]
        AS[3 * BLOCK + t] = A[3]
        AS[4 * BLOCK + t] = A[4]
        AS[5 * BLOCK + t] = A[5]
        AS[6 * BLOCK + t] = A[6]
        AS[7 * BLOCK + t] = A[7]
        AS[8 * BLOCK + t] = s0
        AS[9 * BLOCK + t] = s1
        AS[10 * BLOCK + t] = s2
        AS[11 * BLOCK + t] = s3
        AS[12 * BLOCK + t] = s4
        AS[13 * BLOCK + t] = s5


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _node(W, QV, AS, i, p, kind, mode, iq, ivr, P, L1, scale, offset, pitch, vecs, screw, G,
          axis_code, axis_sign, m, with_v, out_dq, out_tw, L, a, stream):
    """Fill node i of the block (its m configurations) from its parent p, and write its
    rows to ``out_dq`` (and ``out_tw``) at configuration ``a`` (layout ``L``).

    With ``stream`` (outputs laid out for non-temporal stores) the one-dof nodes' loops
    stream their results as they compute them (:func:`_place_one_dof`); every other
    node's rows are copied out afterwards, while still in L1 (:func:`_put_rows`). Writing
    from the loops was 14–20 % faster than the copy with two threads (panda at N = 10⁴,
    tiago_dual at 3·10³, with and without v; panda on one thread 19–21 %): the streamed
    stores then overlap the arithmetic instead of coming in bursts.
    """
    Pt = _tuple8(P, i)
    bq = i * L[0] + a
    bt = i * L[2] + a
    placed = twisted = False
    if kind == K_REVOLUTE and mode == 0:
        # the sincos inside the placement loop (no half-angle rows: with them stored too
        # LLVM gave up vectorising it, too many rows to check for overlap), the twist
        # loop takes cos θ, sin θ of q itself: 4–13 % less time per configuration with v
        # than a separate sincos pass (panda, tiago_dual; one thread, measured)
        placed = _place_revolute_q(W, QV, i, p, iq, Pt, _tuple8(L1, i), m, out_dq, bq, L[1],
                                   stream)
        if with_v:
            w = (screw[i, 0], screw[i, 1], screw[i, 2], screw[i, 3], screw[i, 4], screw[i, 5])
            twisted = _twist_revolute(W, QV, AS[: 2 * BLOCK], i, p, iq, ivr, _tuple21(G, i),
                                      axis_code[i], axis_sign[i], w, m, True, out_tw, bt,
                                      L[3], stream)
    elif kind == K_REVOLUTE or kind == K_PRISMATIC:
        E = _tuple8(L1, i)
        CS = AS[: 2 * BLOCK]
        _coef_one_dof(QV, CS, iq, kind, mode, scale, offset, m)
        placed = _place_one_dof(W, CS, i, p, Pt, E, m, out_dq, bq, L[1], stream)
        if with_v:
            w = (screw[i, 0], screw[i, 1], screw[i, 2], screw[i, 3], screw[i, 4], screw[i, 5])
            if kind == K_REVOLUTE:
                twisted = _twist_revolute(W, QV, CS, i, p, iq, ivr, _tuple21(G, i),
                                          axis_code[i], axis_sign[i], w, m, False, out_tw, bt,
                                          L[3], stream)
            else:
                twisted = _twist_one_dof(W, QV, CS, i, p, ivr, Pt, E, w, m, out_tw, bt, L[3],
                                         stream)
    else:
        _local_generic(QV, AS, i, kind, mode, iq, ivr, Pt, scale, offset, pitch, vecs, screw,
                       m, with_v)
        _place_generic(W, AS, i, p, m)
        if with_v:
            _twist_generic(W, AS, i, p, m)
    if not placed:
        _put_rows(W, out_dq, L[0], L[1], i, a, m, 8, 0, stream)
    if with_v and not twisted:
        _put_rows(W, out_tw, L[2], L[3], i, a, m, 6, 8, stream)


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _frame(W, FW, f, node, F, m, with_v):
    """oM_f = oM_node ⊗ F and the frame's LOCAL twist Δ(F)ᵀ v_node."""
    prefer_wide_vectors()
    Ft = _tuple8(F, f)
    Wn = W[_ROWS * node * BLOCK : (_ROWS * node + 8) * BLOCK]
    Wf = FW[_ROWS * f * BLOCK : (_ROWS * f + 8) * BLOCK]
    for t in range(m):
        X = (Wn[t], Wn[BLOCK + t], Wn[2 * BLOCK + t], Wn[3 * BLOCK + t], Wn[4 * BLOCK + t],
             Wn[5 * BLOCK + t], Wn[6 * BLOCK + t], Wn[7 * BLOCK + t])
        O = _dqmul(X, Ft)
        Wf[t] = O[0]
        Wf[BLOCK + t] = O[1]
        Wf[2 * BLOCK + t] = O[2]
        Wf[3 * BLOCK + t] = O[3]
        Wf[4 * BLOCK + t] = O[4]
        Wf[5 * BLOCK + t] = O[5]
        Wf[6 * BLOCK + t] = O[6]
        Wf[7 * BLOCK + t] = O[7]
    if with_v:
        Vn = W[(_ROWS * node + 8) * BLOCK : _ROWS * (node + 1) * BLOCK]
        Vf = FW[(_ROWS * f + 8) * BLOCK : _ROWS * (f + 1) * BLOCK]
        for t in range(m):
            T = _act_inv(Ft, Vn[t], Vn[BLOCK + t], Vn[2 * BLOCK + t], Vn[3 * BLOCK + t],
                         Vn[4 * BLOCK + t], Vn[5 * BLOCK + t])
            Vf[t] = T[0]
            Vf[BLOCK + t] = T[1]
            Vf[2 * BLOCK + t] = T[2]
            Vf[3 * BLOCK + t] = T[3]
            Vf[4 * BLOCK + t] = T[4]
            Vf[5 * BLOCK + t] = T[5]


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _copy_rows(Wb, out, s0, s1, k, a, m, rows, first):
    """Rows ``first … first + rows − 1`` of block object k (node or frame) into ``out``.

    ``out`` is an output array flattened to 1-d with its element strides ``s0`` (object)
    and ``s1`` (component): element (k, r, a + t) sits at ``k·s0 + r·s1 + a + t``.
    """
    prefer_wide_vectors()
    for r in range(rows):
        src = Wb[(_ROWS * k + first + r) * BLOCK : (_ROWS * k + first + r) * BLOCK + m]
        off = k * s0 + r * s1 + a
        dst = out[off : off + m]
        for t in range(m):
            dst[t] = src[t]


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _stream_rows(Wb, out, s0, s1, k, a, m, rows, first):
    """:func:`_copy_rows` with non-temporal stores (:func:`dualkin._jit.stream_store8`).

    The caller guarantees that ``out``'s data pointer and ``8·s0``, ``8·s1`` are multiples
    of 64 bytes (and ``a`` of 8), so that every group of 8 elements from ``a`` is one
    aligned cache line; the last ``m mod 8`` elements are stored normally.
    """
    m8 = m - m % 8
    for r in range(rows):
        src = Wb[(_ROWS * k + first + r) * BLOCK : (_ROWS * k + first + r) * BLOCK + m]
        off = k * s0 + r * s1 + a
        for t in range(0, m8, 8):
            stream_store8(out, off + t, src[t], src[t + 1], src[t + 2], src[t + 3], src[t + 4],
                          src[t + 5], src[t + 6], src[t + 7])
        for t in range(m8, m):
            out[off + t] = src[t]


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _put_rows(Wb, out, s0, s1, k, a, m, rows, first, stream):
    """out[k, r, a:a+m] = block rows ``first + r`` of object k, streamed when allowed."""
    if stream:
        _stream_rows(Wb, out, s0, s1, k, a, m, rows, first)
    else:
        _copy_rows(Wb, out, s0, s1, k, a, m, rows, first)


@njit(_nrt=False, cache=True, fastmath=_FM, error_model="numpy")
def _normalise_units(QV, units, m):
    """Divide each unit-norm block of q (rows ``units[b, 0] …`` of length ``units[b, 1]``:
    quaternions, (cos θ, sin θ) pairs) by its norm, as ``DualModel.check_configuration``
    does; 1 if a norm differs from 1 by more than :data:`UNIT_TOLERANCE` (or is NaN)."""
    prefer_wide_vectors()
    bad = 0
    for b in range(units.shape[0]):
        st = units[b, 0]
        if units[b, 1] == 2:
            X = QV[st * BLOCK : (st + 2) * BLOCK]
            for t in range(m):
                nrm = np.sqrt(X[t] * X[t] + X[BLOCK + t] * X[BLOCK + t])
                bad |= 0 if abs(nrm - 1.0) <= UNIT_TOLERANCE else 1
                X[t] = X[t] / nrm
                X[BLOCK + t] = X[BLOCK + t] / nrm
        else:
            X = QV[st * BLOCK : (st + 4) * BLOCK]
            for t in range(m):
                nrm = np.sqrt(X[t] * X[t] + X[BLOCK + t] * X[BLOCK + t]
                              + X[2 * BLOCK + t] * X[2 * BLOCK + t]
                              + X[3 * BLOCK + t] * X[3 * BLOCK + t])
                bad |= 0 if abs(nrm - 1.0) <= UNIT_TOLERANCE else 1
                X[t] = X[t] / nrm
                X[BLOCK + t] = X[BLOCK + t] / nrm
                X[2 * BLOCK + t] = X[2 * BLOCK + t] / nrm
                X[3 * BLOCK + t] = X[3 * BLOCK + t] / nrm
    return bad


# column layout of PackedModel.ints / .reals (see pack.py)
I_KIND, I_PARENT, I_MODE, I_IQ, I_IVR, I_AXIS = 0, 1, 2, 3, 4, 5
R_P, R_L1, R_SCALE, R_OFFSET, R_PITCH, R_VECS, R_SCREW = 0, 8, 16, 17, 18, 19, 28
R_ADJ, R_AXIS_SIGN = 34, 55


@njit(_nrt=False, cache=True, nogil=True, fastmath=_FM, error_model="numpy")
def fk_blocks(q, v, opts, ints, reals, row_limit, frame_node, F, units, out_dq, out_tw,
              out_f, out_ft, layout, flags, sync, scratch):
    """Batched FK of the packed model over q ``(n, nq)`` (and v ``(n, nv)``), block by block.

    ``opts`` int64 ``[with_v, with_frames, wait, stream, step]`` (``stream``: every output
    array is 64-byte aligned in its object and component strides, see :func:`_stream_rows`;
    ``step``: configurations per block, a multiple of 8 up to :data:`BLOCK`, chosen by the
    caller so that the threads get equal shares of a small batch). Blocks
    are claimed from the shared counter ``sync[0]`` (atomic), so that any number of
    threads can run this function on the same arrays at once, each taking blocks until
    none is left (work sharing with no scheduler: a thread that starts late just takes
    fewer blocks); ``sync[1]`` counts finished blocks and with ``wait`` the caller spins
    until every block is done; ``sync[2]`` counts flagged blocks (see ``flags``). Writes
    ``out_dq[i, :, k]`` (node i, 8 components),
    ``out_tw[i, :, k]`` (ω, v) with v, per frame ``out_f``/``out_ft`` with frames — each
    passed flattened to 1-d, its (object, component) element strides in ``layout`` int64
    ``[dq₀, dq₁, tw₀, tw₁, f₀, f₁, ft₀, ft₁]`` — and
    ``flags[b]`` bit 0 for a block holding an angle beyond ``row_limit`` or a NaN or
    infinite entry of q or v (the caller checks those configurations and recomputes them
    with the numpy reference), bit 1 for one with a unit block (``units``) whose norm is
    not 1 within :data:`UNIT_TOLERANCE` (every unit block is normalised, as the reference
    does; the caller reports larger defects). ``scratch``: this thread's
    work array from :func:`new_scratch` (not shared between threads; node 0's rows, the
    identity and a zero twist, are set there once and only read here).
    """
    prefer_wide_vectors()
    n, nq = q.shape
    nv = v.shape[1]
    nn = ints.shape[0]
    nf = frame_node.shape[0]
    with_v = opts[0] != 0
    with_frames = opts[1] != 0
    stream = opts[3] != 0
    L = (layout[0], layout[1], layout[2], layout[3], layout[4], layout[5], layout[6],
         layout[7])
    step = opts[4]
    if step < 8 or step > BLOCK or step % 8:
        step = BLOCK
    nblocks = (n + step - 1) // step
    kind = ints[:, I_KIND]
    parent = ints[:, I_PARENT]
    mode = ints[:, I_MODE]
    iq = ints[:, I_IQ]
    ivr = ints[:, I_IVR]
    P = reals[:, R_P : R_P + 8]
    L1 = reals[:, R_L1 : R_L1 + 8]
    vecs = reals[:, R_VECS : R_VECS + 9]
    screw = reals[:, R_SCREW : R_SCREW + 6]
    G = reals[:, R_ADJ : R_ADJ + 21]
    axis_code = ints[:, I_AXIS]
    axis_sign = reals[:, R_AXIS_SIGN]
    # the thread's scratch (reused across calls: at 528 configurations per block it is
    # 0.3–3 MB, which malloc would map and the OS zero on every call): W first, so that
    # node 0's rows (set once by new_scratch) sit at the same place with or without v
    o1 = nn * _ROWS * BLOCK
    o2 = o1 + (nq + nv) * BLOCK
    o3 = o2 + _ROWS * BLOCK
    W = scratch[:o1]
    QV = scratch[o1:o2]
    AS = scratch[o2:o3]
    FW = scratch[o3 : o3 + nf * _ROWS * BLOCK] if with_frames else scratch[:0]
    while True:
        blk = _atomic_add(sync, 0, 1)
        if blk >= nblocks:
            break
        a = blk * step
        m = min(step, n - a)
        qa = q[a : a + m]
        for j in range(nq):
            row = QV[j * BLOCK : (j + 1) * BLOCK]
            for t in range(m):
                row[t] = qa[t, j]
        # flag the block if an entry is beyond its row's limit, or NaN or infinite (the
        # caller then finds the culprit: it checks inputs only when a block is flagged)
        bad = 0
        for j in range(nq):
            lim = min(row_limit[j], _FINITE_MAX)
            row = QV[j * BLOCK : (j + 1) * BLOCK]
            for t in range(m):
                bad |= 0 if abs(row[t]) <= lim else 1
        if with_v:
            va = v[a : a + m]
            for j in range(nv):
                row = QV[(nq + j) * BLOCK : (nq + j + 1) * BLOCK]
                for t in range(m):
                    row[t] = va[t, j]
                for t in range(m):
                    bad |= 0 if abs(row[t]) <= _FINITE_MAX else 1
        flag = bad | (2 * _normalise_units(QV, units, m))
        flags[blk] = flag
        if flag != 0:
            _atomic_add(sync, 2, 1)
        _put_rows(W, out_dq, L[0], L[1], 0, a, m, 8, 0, stream)
        if with_v:
            _put_rows(W, out_tw, L[2], L[3], 0, a, m, 6, 8, stream)
        for i in range(1, nn):
            # written out while the node's rows are still in L1 (a block's W of a large
            # robot does not fit in L2: 102 nodes × 14 rows × 528 × 8 B = 6 MB)
            _node(W, QV, AS, i, parent[i], kind[i], mode[i], iq[i], ivr[i], P, L1,
                  reals[i, R_SCALE], reals[i, R_OFFSET], reals[i, R_PITCH], vecs, screw, G,
                  axis_code, axis_sign, m, with_v, out_dq, out_tw, L, a, stream)
        if with_frames:
            for f in range(nf):
                _frame(W, FW, f, frame_node[f], F, m, with_v)
                _put_rows(FW, out_f, L[4], L[5], f, a, m, 8, 0, stream)
                if with_v:
                    _put_rows(FW, out_ft, L[6], L[7], f, a, m, 6, 8, stream)
        if stream:
            store_fence()  # the block's streamed lines reach memory before it counts as done
        _atomic_add(sync, 1, 1)
    if opts[2] != 0:
        while _atomic_add(sync, 1, 0) < nblocks:
            pass


def scratch_size(nq: int, nv: int, n_nodes: int, nframes: int) -> int:
    """Doubles of scratch one thread of :func:`fk_blocks` needs (frames included)."""
    return ((nq + nv) + n_nodes * _ROWS + _ROWS + nframes * _ROWS) * BLOCK


def new_scratch(nq: int, nv: int, n_nodes: int, nframes: int) -> np.ndarray:
    """A work array for :func:`fk_blocks` on a model of these sizes, node 0 filled in.

    Node 0 (the universe) is the identity [1, 0, 0, 0; 0, 0, 0, 0] with a zero twist in
    every configuration; its rows are written here once, not on every call (they were a
    57 kB fill per call and thread).
    """
    scratch = np.empty(scratch_size(nq, nv, n_nodes, nframes))
    scratch[: _ROWS * BLOCK] = 0.0  # W comes first (fk_blocks), node 0 first in W
    scratch[:BLOCK] = 1.0
    return scratch


#: angle rows are checked against this (sincos is trusted to SINCOS_LIMIT, see _trig)
ANGLE_LIMIT = SINCOS_LIMIT


# ---------------------------------------------------------------------------------------
# One call, shared with the helper threads without the GIL.
#
# These functions live in this file on purpose: numba's cache checks only the source file
# of the function it loads, and they embed fk_blocks — kept elsewhere, an edit of the
# kernel would leave them running the old one from the cache.
#
# A call is described by a *call block*: an int64 array of CALL_SIZE words holding the
# address and shape of every argument of :func:`fk_blocks` except q, v and the scratch
# (:func:`fill_block`, layout ``B_*`` below). :mod:`dualkin.bridge.fast` fills one per
# kind of call and set of output arrays and keeps it, so a call that repeats (the chunked
# driver's chunks, a loop over batches of one size) passes numba six arguments, not 20:
# :func:`fk_call` is what the calling thread runs. It clears the block's counters,
# publishes the job — q, v, the helper's scratch and the block's words — in each
# helper's job slot (an int64 array, layout in :mod:`dualkin._parallel`), rings the
# slot's doorbell, takes blocks itself, and before returning either withdraws the job from
# a helper that never picked it up or waits until the helper is out of it.
# :func:`serve` is what a helper runs between jobs: it spins on its slot (``pause``),
# accepts a posted job with a compare-and-swap, views the published memory as arrays
# (:func:`dualkin._jit.array_at`) and runs ``fk_blocks`` on it.
#
# Why: handing a job to a helper through Python (a queue, the GIL, numba's argument
# unboxing in the helper) made the helper join 25–50 µs after the caller, most of a call at
# N = 10³; a helper spinning here joins within a microsecond. The caller never waits for a
# helper that has not started: the job is withdrawn (CAS) and the caller has done every
# block itself.
#
# Memory safety: every array the helper views belongs to the caller's Python frame, which
# stays inside :func:`fk_call` until each helper has either been withdrawn or marked the
# job finished; the block, its counters and flags and the helpers' scratch (published too)
# are kept alive by :mod:`dualkin.bridge.fast`'s call records and scratch store. After
# fk_call returns no thread touches the block's counters, so the next call may reuse them.

# words of a call block (each array: its address then its shape, one word per axis)
B_OPTS = 0  # the caller's opts (wait set)
B_HELPER_OPTS = 2  # the helpers' opts (wait clear); from here to B_TABLE: what is published
B_INTS = 4
B_REALS = 7
B_ROW_LIMIT = 10
B_FRAME_NODE = 12
B_F = 14
B_UNITS = 17
B_OUT_DQ = 20
B_OUT_TW = 22
B_OUT_F = 24
B_OUT_FT = 26
B_LAYOUT = 28
B_FLAGS = 30
B_SYNC = 32
B_TABLE = 34  # the helpers' scratch: int64 (helpers, 2), address and size in doubles
B_DENSE = 37  # 1 when every array above is contiguous (the helpers may view them)
CALL_SIZE = 38

# a job in a helper's slot, from SLOT_ARGS: q, v (address, rows, columns), the helper's
# scratch (address, doubles), then the block's words B_HELPER_OPTS … B_TABLE − 1
J_Q = SLOT_ARGS
J_V = SLOT_ARGS + 3
J_SCRATCH = SLOT_ARGS + 6
J_BLOCK = SLOT_ARGS + 8
assert J_BLOCK + B_TABLE - B_HELPER_OPTS <= SLOT_SIZE


@njit(_nrt=False, cache=True, nogil=True)
def _put1(block, k, arr):
    """Publish a contiguous 1-d array at block[k]: address, length."""
    block[k] = arr.ctypes.data
    block[k + 1] = arr.shape[0]


@njit(_nrt=False, cache=True, nogil=True)
def _put2(block, k, arr):
    """Publish a C-contiguous 2-d array at block[k]: address, rows, columns."""
    block[k] = arr.ctypes.data
    block[k + 1] = arr.shape[0]
    block[k + 2] = arr.shape[1]


@njit(_nrt=False, cache=True, nogil=True)
def _dense1(a):
    """Whether the 1-d array ``a`` is contiguous (what its published address means)."""
    return a.shape[0] <= 1 or a.strides[0] == a.itemsize


@njit(_nrt=False, cache=True, nogil=True)
def _dense2(a):
    """Whether the 2-d array ``a`` is C-contiguous."""
    return ((a.shape[1] <= 1 or a.strides[1] == a.itemsize)
            and (a.shape[0] <= 1 or a.strides[0] == a.shape[1] * a.itemsize))


@njit(_nrt=False, cache=True, nogil=True, inline="always")
def _f1(w, k):
    return array_at(w[k], w[k + 1], np.float64)


@njit(_nrt=False, cache=True, nogil=True, inline="always")
def _i1(w, k):
    return array_at(w[k], w[k + 1], np.int64)


@njit(_nrt=False, cache=True, nogil=True, inline="always")
def _f2(w, k):
    return array_at(w[k], (w[k + 1], w[k + 2]), np.float64)


@njit(_nrt=False, cache=True, nogil=True, inline="always")
def _i2(w, k):
    return array_at(w[k], (w[k + 1], w[k + 2]), np.int64)


@njit(_nrt=False, cache=True, nogil=True)
def fill_block(block, helper_scratch, opts, helper_opts, ints, reals, row_limit, frame_node,
               F, units, out_dq, out_tw, out_f, out_ft, layout, flags, sync):
    """Write a call's arguments (those of :func:`fk_blocks` but q, v and scratch) into
    ``block`` (int64, :data:`CALL_SIZE` words, layout ``B_*``).

    ``opts`` is the caller's (``wait`` set), ``helper_opts`` the helpers' (``wait``
    clear); ``helper_scratch`` int64 ``(helpers, 2)``: address and size (doubles) of each
    helper's scratch. The arrays must outlive every call made with the block.
    """
    _put1(block, B_OPTS, opts)
    _put1(block, B_HELPER_OPTS, helper_opts)
    _put2(block, B_INTS, ints)
    _put2(block, B_REALS, reals)
    _put1(block, B_ROW_LIMIT, row_limit)
    _put1(block, B_FRAME_NODE, frame_node)
    _put2(block, B_F, F)
    _put2(block, B_UNITS, units)
    _put1(block, B_OUT_DQ, out_dq)
    _put1(block, B_OUT_TW, out_tw)
    _put1(block, B_OUT_F, out_f)
    _put1(block, B_OUT_FT, out_ft)
    _put1(block, B_LAYOUT, layout)
    block[B_FLAGS] = flags.ctypes.data
    block[B_FLAGS + 1] = flags.shape[0]
    _put1(block, B_SYNC, sync)
    _put2(block, B_TABLE, helper_scratch)
    dense = (_dense2(ints) and _dense2(reals) and _dense2(F) and _dense2(units)
             and _dense1(opts) and _dense1(helper_opts) and _dense1(row_limit)
             and _dense1(frame_node) and _dense1(out_dq) and _dense1(out_tw)
             and _dense1(out_f) and _dense1(out_ft) and _dense1(layout) and _dense1(flags)
             and _dense1(sync) and _dense2(helper_scratch))
    block[B_DENSE] = 1 if dense else 0


@njit(_nrt=False, cache=True, nogil=True, inline="always")
def _run(q, v, scratch, w, k, opts_at):
    """fk_blocks with q, v, scratch and the other arguments from the words ``w`` (a call
    block at k = 0, or a slot's copy of its words from B_HELPER_OPTS at k = J_BLOCK −
    B_HELPER_OPTS), opts at word ``opts_at``."""
    fk_blocks(q, v, _i1(w, opts_at), _i2(w, k + B_INTS), _f2(w, k + B_REALS),
              _f1(w, k + B_ROW_LIMIT), _i1(w, k + B_FRAME_NODE), _f2(w, k + B_F),
              _i2(w, k + B_UNITS), _f1(w, k + B_OUT_DQ), _f1(w, k + B_OUT_TW),
              _f1(w, k + B_OUT_F), _f1(w, k + B_OUT_FT), _i1(w, k + B_LAYOUT),
              array_at(w[k + B_FLAGS], w[k + B_FLAGS + 1], np.int8), _i1(w, k + B_SYNC),
              scratch)


@njit(_nrt=False, cache=True, nogil=True)
def _publish(slot, block, q, v, scratch_address, scratch_size):
    """Write one job into ``slot`` from SLOT_ARGS: q, v, the helper's scratch, the block's
    words (layout ``J_*``); the doorbell is rung by the caller."""
    _put2(slot, J_Q, q)
    _put2(slot, J_V, v)
    slot[J_SCRATCH] = scratch_address
    slot[J_SCRATCH + 1] = scratch_size
    for k in range(B_HELPER_OPTS, B_TABLE):
        slot[J_BLOCK + k - B_HELPER_OPTS] = block[k]


@njit(_nrt=False, cache=True, nogil=True, inline="always")
def _run_posted(slot):
    """Run the job published in ``slot`` (layout ``J_*``, :func:`_publish`)."""
    k = J_BLOCK - B_HELPER_OPTS
    _run(_f2(slot, J_Q), _f2(slot, J_V), _f1(slot, J_SCRATCH), slot, k, k + B_HELPER_OPTS)


@njit(_nrt=False, cache=True, nogil=True)
def fk_call(block, q, v, scratch, slots, fresh):
    """:func:`fk_blocks` of the call ``block`` on this thread and the helpers of ``slots``.

    ``block``: a call block (:func:`fill_block`); its flags are written (read
    ``sync[2]``, flagged blocks, after the call). ``q``, ``v``, ``scratch``: this call's
    inputs and this thread's work array. ``slots``: int64 addresses of the helpers' job
    slots (as many as the block's scratch table has rows at most; none: this thread
    alone). If an argument is not contiguous the call runs here alone (the helpers view
    published memory as dense arrays). Returns the number of helpers that took part.

    ``fresh`` False: the block's counters are cleared first, so that a kept block serves
    call after call. True: they are left as they are, for a call shared through Python
    jobs (the slots were taken by another call), where every thread runs this function
    with no slots on a fresh block (zeroed counters, never reused: a Python job may
    start after the call is over, and must find its blocks all done) and may start
    before the caller does.
    """
    sync = _i1(block, B_SYNC)
    if not fresh:
        sync[0] = 0
        sync[1] = 0
        sync[2] = 0
    nh = min(slots.shape[0], block[B_TABLE + 1])
    if not (block[B_DENSE] == 1 and _dense2(q) and _dense2(v)):
        nh = 0
    table = _i2(block, B_TABLE)
    for h in range(nh):
        slot = array_at(slots[h], SLOT_SIZE, np.int64)
        _publish(slot, block, q, v, table[h, 0], table[h, 1])
        _atomic_add(slot, SLOT_POSTED, 1)  # the doorbell (publishes the job)
    _run(q, v, scratch, block, 0, B_OPTS)
    joined = 0
    for h in range(nh):
        slot = array_at(slots[h], SLOT_SIZE, np.int64)
        s = _atomic_add(slot, SLOT_POSTED, 0)  # (only this call posts here: its job's number)
        if atomic_cas(slot, SLOT_ACCEPTED, s - 1, s) == s - 1:
            continue  # withdrawn: the helper never started on it
        joined += 1
        while _atomic_add(slot, SLOT_FINISHED, 0) < s:
            cpu_relax()
    return joined


@njit(_nrt=False, cache=True, nogil=True)
def serve(slot, seen, python_jobs, max_spins):
    """A helper's wait: run the FK jobs posted in ``slot`` until it is idle or needed elsewhere.

    Spins (``pause``) until ``max_spins`` rounds pass without a job, or a job for Python
    is announced (``slot[SLOT_PYJOBS] > python_jobs``). A posted job (sequence number above
    ``seen``) is run if the helper wins it (CAS on ``SLOT_ACCEPTED``; the caller withdraws
    it the same way when it finished first), then marked finished. Returns the last
    sequence number seen.
    """
    idle = 0
    while idle < max_spins:
        posted = _atomic_add(slot, SLOT_POSTED, 0)
        if posted > seen:
            seen = posted
            if atomic_cas(slot, SLOT_ACCEPTED, posted - 1, posted) == posted - 1:
                _run_posted(slot)
                _atomic_add(slot, SLOT_FINISHED, posted - _atomic_add(slot, SLOT_FINISHED, 0))
            idle = 0
            continue
        if _atomic_add(slot, SLOT_PYJOBS, 0) > python_jobs:
            break
        cpu_relax()
        idle += 1
    return seen
