"""The compiled kernels of the bridge (numba; imported lazily by :mod:`dualkin.bridge.engine`).

Every kernel is ``kernel(b0, b1, *args)``: it processes blocks ``b0 … b1 − 1`` of
:data:`B` configurations, releases the GIL, and is shared between threads by
:func:`dualkin._threads.run_blocks`. The joint formulas are not written here: the kernels
compile the functions of the joint-kind table (:mod:`dualkin.bridge.joints`) that the numpy
reference runs on arrays.

Layout (docs/design.md, docs/performance.md). Results are structure-of-arrays with the
batch last: placements ``(n_nodes, 8, n)``, twists ``(n_nodes, 6, n)``, Jacobians
``(6, ncols, n)``. Inside a block every loop runs over the block's configurations t with
the rows it touches at fixed offsets, so that LLVM vectorises it; the half-angle sine and
cosine of one-dof joints come from the vectorisable :func:`dualkin._jit.sincos`. A loop
touches at most twenty rows: beyond that LLVM gives up proving that the rows it writes do
not overlap those it reads, which is why products are split into a real and a dual loop.

Per node (paper notation): the parent-relative placement A = P ⊗ M_j(q) = Σ_m c_m(q) P⊗E_m
(the node's table of P ⊗ E_m, :attr:`DualModel.nodes_basis`), the world placement
oMᵢ = oM_parent ⊗ A (Eq. 21) and the LOCAL twist vᵢ = Δ(A)ᵀ v_parent + S(q) q̇ (Pinocchio's
``liMi.actInv(v[parent]) + jdata.v``), with Δ(A)ᵀ(ω + εv) = Rᵀω + ε(Rᵀv − p' × Rᵀω),
p' = Rᵀp = 2 vec(r* s).

Input checks live in the kernel too, so that a small call costs little: q and v are scanned
for NaN/inf and the unit blocks of q normalised (scaled by their largest entry: no overflow
or underflow); ``flags[block]`` bit 0 marks a non-finite entry, bit 1 a unit block off by
more than the tolerance, bit 2 an angle beyond :data:`dualkin._jit.SINCOS_LIMIT`; the
engine reports them with the numpy checks' messages.
"""

from __future__ import annotations

from types import FunctionType

import numpy as np
from numba import njit

from .. import _jit
from .._compiled import source_stamp
from .._jit import _FM, SINCOS_LIMIT, prefer_wide_vectors, sincos
from ..cayley import _fast_kernels as cayley_kernels
from ..cayley._fast_kernels import principal_high, principal_low
from . import joints

__all__ = ["B", "cayley_blocks", "fk_blocks", "frame_blocks", "jacobian_blocks", "new_scratch",
           "pack", "twist_blocks"]

#: configurations per block (the 14 rows of a node then take 15 kB; 64 was as fast on
#: panda, 512 slower: the block's rows of every node no longer fit the L2)
B = 128

_OPTS = {"fastmath": _FM, "error_model": "numpy"}


def _compile_table():
    """numba versions of the joint table's functions (same code, helpers compiled inline)."""
    names = ("qmul", "_pose", "_half", "joint_angle", "unbounded_half_angles",
             "one_dof_coefficients", "one_dof_subspace", "coefficients", "subspace_velocity")
    scope = dict(vars(joints))
    out = {}
    for name in names:
        f = getattr(joints, name)
        # the small functions are inlined where they are called with constant kinds (then
        # folded to one kind's formula); the two big ones are compiled once and called
        inline = "never" if name in ("coefficients", "subspace_velocity") else "always"
        out[name] = scope[name] = njit(inline=inline, **_OPTS)(
            FunctionType(f.__code__, scope, name, f.__defaults__))
    return out


_TABLE = _compile_table()
_coefficients = _TABLE["coefficients"]
_one_dof_coefficients = _TABLE["one_dof_coefficients"]
_subspace = _TABLE["subspace_velocity"]
_one_dof_subspace = _TABLE["one_dof_subspace"]
_angle = _TABLE["joint_angle"]
_unbounded_half_angles = _TABLE["unbounded_half_angles"]
_qmul = _TABLE["qmul"]

_ONE_DOF_MAX = 3  # kinds 1 (revolute), 2 (prismatic), 3 (helical)


def pack(dm) -> tuple:
    """The kernels' model arrays of a DualModel: ``(ints (n_nodes, 8), reals (n_nodes, 76))``.

    ``ints`` columns: kind, parent, idx_q, idx_v, mode, basis size, nv, ext_v;
    ``reals[i, :64]`` is P ⊗ E_m row-major (m, component), ``reals[i, 64:]`` the node's
    parameter row (:data:`dualkin.bridge.joints.PARAMETERS`).
    """
    ints = np.stack([dm.nodes_kind.astype(np.int64), dm.nodes_parent, dm.nodes_idx_q,
                     dm.nodes_idx_v, dm.nodes_mode, dm.nodes_basis_size, dm.nodes_nv,
                     dm.nodes_ext_v], axis=1)
    reals = np.concatenate([dm.nodes_basis.reshape(dm.n_nodes, 64), dm.nodes_params], axis=1)
    return np.ascontiguousarray(ints), np.ascontiguousarray(reals)


@njit(inline="always", **_OPTS)
def _dq_rows(X, t):
    return (X[0, t], X[1, t], X[2, t], X[3, t], X[4, t], X[5, t], X[6, t], X[7, t])


@njit(inline="always", **_OPTS)
def _rotation(rw, rx, ry, rz):
    """The rotation matrix of a unit quaternion, row by row (9-tuple)."""
    return (1.0 - 2.0 * (ry * ry + rz * rz), 2.0 * (rx * ry - rw * rz), 2.0 * (rx * rz + rw * ry),
            2.0 * (rx * ry + rw * rz), 1.0 - 2.0 * (rx * rx + rz * rz), 2.0 * (ry * rz - rw * rx),
            2.0 * (rx * rz - rw * ry), 2.0 * (ry * rz + rw * rx), 1.0 - 2.0 * (rx * rx + ry * ry))


@njit(inline="always", **_OPTS)
def _act_inv(a, w0, w1, w2, u0, u1, u2):
    """Δ(â)ᵀ (ω + εv) = Δ(â*)(ω + εv) for a unit dual quaternion â = [r; s] (8-tuple):
    ``M.actInv`` on (ω; v), Rᵀω + ε Rᵀ(v − p × ω)."""
    rw, rx, ry, rz, sw, sx, sy, sz = a
    return _act((rw, -rx, -ry, -rz, sw, -sx, -sy, -sz), w0, w1, w2, u0, u1, u2)


@njit(inline="always", **_OPTS)
def _act(a, w0, w1, w2, u0, u1, u2):
    """Δ(â)(ω + εv): ω' = Rω, v' = Rv + p × Rω (``M.act`` on (ω; v)), p = 2 s r*."""
    rw, rx, ry, rz, sw, sx, sy, sz = a
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = _rotation(rw, rx, ry, rz)
    o0 = R00 * w0 + R01 * w1 + R02 * w2
    o1 = R10 * w0 + R11 * w1 + R12 * w2
    o2 = R20 * w0 + R21 * w1 + R22 * w2
    v0 = R00 * u0 + R01 * u1 + R02 * u2
    v1 = R10 * u0 + R11 * u1 + R12 * u2
    v2 = R20 * u0 + R21 * u1 + R22 * u2
    _, p0, p1, p2 = _qmul(sw, sx, sy, sz, rw, -rx, -ry, -rz)
    p0, p1, p2 = 2.0 * p0, 2.0 * p1, 2.0 * p2
    return o0, o1, o2, v0 + p1 * o2 - p2 * o1, v1 + p2 * o0 - p0 * o2, v2 + p0 * o1 - p1 * o0


#: distance of two rows of a block in the scratch: B plus one cache line, so that rows
#: are not a multiple of 4 kB apart (the loads of a parent's rows would alias the
#: stores to its child's in the L1 and stall; measured on panda and talos_full)
R = B + 8
_ROWS = 14  # a node's rows in a block: 8 placement components, 6 twist components
_HELICAL = 3
_A, _S = 8 * R, 16 * R  # rows of the per-node scratch X: coefficients (from 0), A, S(q) q̇


@njit(inline="always")
def _u(i):
    """An index as unsigned: numba then emits no negative-index wraparound (which would
    stop LLVM from vectorising the loop)."""
    return np.uint64(i)


@njit(**_OPTS)
def _normalise(QT, o, length, m, tol):
    """Normalise the unit block of ``length`` rows at ``QT[o:]``, scaled by its largest
    entry (no overflow or underflow); True if a norm was off by more than ``tol``."""
    off = False
    for t in range(m):
        big = 0.0
        for j in range(length):
            big = max(big, abs(QT[_u(o + j * R + t)]))
        inv = 1.0 / big if big > 0.0 else 0.0
        ss = 0.0
        for j in range(length):
            y = QT[_u(o + j * R + t)] * inv
            ss += y * y
        norm = np.sqrt(ss)
        if not abs(big * norm - 1.0) <= tol:
            off = True
        k = inv / norm if norm > 0.0 else 0.0
        for j in range(length):
            QT[_u(o + j * R + t)] *= k
    return off


@njit(inline="always")
def _params(reals, i):
    """Node i's parameter row as a tuple (:data:`dualkin.bridge.joints.PARAMETERS`)."""
    return (reals[i, 64], reals[i, 65], reals[i, 66], reals[i, 67], reals[i, 68], reals[i, 69],
            reals[i, 70], reals[i, 71], reals[i, 72], reals[i, 73], reals[i, 74], reals[i, 75])


@njit(inline="always")
def _two_terms(reals, i):
    """P ⊗ E₀ and P ⊗ E₁ of node i as a 16-tuple (what a two-term basis needs)."""
    return (reals[i, 0], reals[i, 1], reals[i, 2], reals[i, 3], reals[i, 4], reals[i, 5],
            reals[i, 6], reals[i, 7], reals[i, 8], reals[i, 9], reals[i, 10], reals[i, 11],
            reals[i, 12], reals[i, 13], reals[i, 14], reals[i, 15])


@njit(inline="always", **_OPTS)
def _one_dof_rows(kind, mode, prm, QT, oq, X, m):
    """Coefficient rows of a one-dof node (:func:`joints.coefficients` of θ); flag 4 if
    some |θ| is beyond SINCOS_LIMIT. Inlined with a constant kind and mode, the common
    nodes (mode 0: θ read from q as it is) get one vectorised loop."""
    over = 0
    scale, offset = prm[10], prm[11]
    for t in range(m):
        th = _angle(mode, scale, offset, QT[_u(oq + t)], QT[_u(oq + R + t)])
        sh, ch = sincos(0.5 * th)
        c = _one_dof_coefficients(kind, ch, sh, th, prm[6])
        X[_u(t)], X[_u(R + t)] = c[0], c[1]
        if kind == _HELICAL:
            X[_u(2 * R + t)], X[_u(3 * R + t)] = c[2], c[3]
        over += abs(th) > SINCOS_LIMIT
    return 0 if over == 0 else 4


@njit(**_OPTS)
def _coefficient_rows(kind, mode, prm, QT, oq, X, m):
    """Coefficient rows c_m (:func:`joints.coefficients`) of node of ``kind``; returns the
    flags (4: an angle beyond SINCOS_LIMIT)."""
    prefer_wide_vectors()
    if kind == 1 and mode == 0:  # (most nodes)
        return _one_dof_rows(1, 0, prm, QT, oq, X, m)
    if kind == 1 and mode == 1:  # unbounded: (cos θ, sin θ) read as they are, no atan2
        for t in range(m):
            X[_u(t)], X[_u(R + t)] = _unbounded_half_angles(QT[_u(oq + t)], QT[_u(oq + R + t)])
        return 0
    if kind >= 1 and kind <= _ONE_DOF_MAX:
        return _one_dof_rows(kind, mode, prm, QT, oq, X, m)
    for t in range(m):
        c = _coefficients(kind, prm, 0.0, 0.0, 0.0, QT[_u(oq + t)], QT[_u(oq + R + t)],
                          QT[_u(oq + 2 * R + t)], QT[_u(oq + 3 * R + t)],
                          QT[_u(oq + 4 * R + t)], QT[_u(oq + 5 * R + t)],
                          QT[_u(oq + 6 * R + t)])
        X[_u(t)], X[_u(R + t)], X[_u(2 * R + t)], X[_u(3 * R + t)] = c[0], c[1], c[2], c[3]
        X[_u(4 * R + t)], X[_u(5 * R + t)], X[_u(6 * R + t)], X[_u(7 * R + t)] = \
            c[4], c[5], c[6], c[7]
    return 0


@njit(**_OPTS)
def _local_rows(PE, kb, X, m):
    """A = Σ_{m<kb} c_m (P ⊗ E_m) into the A rows of X (``PE`` row-major (m, component))."""
    prefer_wide_vectors()
    for r in range(8):
        e0, e1, e2, e3 = PE[r], PE[8 + r], PE[16 + r], PE[24 + r]
        o = _A + r * R
        if kb <= 2:
            for t in range(m):
                X[_u(o + t)] = X[_u(t)] * e0 + X[_u(R + t)] * e1
        elif kb <= 4:
            for t in range(m):
                X[_u(o + t)] = (X[_u(t)] * e0 + X[_u(R + t)] * e1 + X[_u(2 * R + t)] * e2
                                + X[_u(3 * R + t)] * e3)
        else:
            e4, e5, e6, e7 = PE[32 + r], PE[40 + r], PE[48 + r], PE[56 + r]
            for t in range(m):
                X[_u(o + t)] = (X[_u(t)] * e0 + X[_u(R + t)] * e1 + X[_u(2 * R + t)] * e2
                                + X[_u(3 * R + t)] * e3 + X[_u(4 * R + t)] * e4
                                + X[_u(5 * R + t)] * e5 + X[_u(6 * R + t)] * e6
                                + X[_u(7 * R + t)] * e7)


@njit(inline="always", **_OPTS)
def _w8(W, o, t):
    return (W[_u(o + t)], W[_u(o + R + t)], W[_u(o + 2 * R + t)], W[_u(o + 3 * R + t)],
            W[_u(o + 4 * R + t)], W[_u(o + 5 * R + t)], W[_u(o + 6 * R + t)],
            W[_u(o + 7 * R + t)])


@njit(inline="always", **_OPTS)
def _a8(X, PE, t):
    """A = c₀ (P⊗E₀) + c₁ (P⊗E₁) of a node with a two-term basis (revolute, prismatic)."""
    c0, c1 = X[_u(t)], X[_u(R + t)]
    return (c0 * PE[0] + c1 * PE[8], c0 * PE[1] + c1 * PE[9], c0 * PE[2] + c1 * PE[10],
            c0 * PE[3] + c1 * PE[11], c0 * PE[4] + c1 * PE[12], c0 * PE[5] + c1 * PE[13],
            c0 * PE[6] + c1 * PE[14], c0 * PE[7] + c1 * PE[15])


@njit(inline="always", **_OPTS)
def _product_real(W, op, oi, A, t):
    x = _qmul(W[_u(op + t)], W[_u(op + R + t)], W[_u(op + 2 * R + t)], W[_u(op + 3 * R + t)],
              A[0], A[1], A[2], A[3])
    W[_u(oi + t)], W[_u(oi + R + t)], W[_u(oi + 2 * R + t)], W[_u(oi + 3 * R + t)] = x


@njit(inline="always", **_OPTS)
def _product_dual(W, op, oi, A, t):
    P = _w8(W, op, t)
    d1 = _qmul(P[0], P[1], P[2], P[3], A[4], A[5], A[6], A[7])
    d2 = _qmul(P[4], P[5], P[6], P[7], A[0], A[1], A[2], A[3])
    W[_u(oi + 4 * R + t)] = d1[0] + d2[0]
    W[_u(oi + 5 * R + t)] = d1[1] + d2[1]
    W[_u(oi + 6 * R + t)] = d1[2] + d2[2]
    W[_u(oi + 7 * R + t)] = d1[3] + d2[3]


@njit(**_OPTS)
def _placement_rows(W, op, oi, X, PE, kb, m):
    """oMᵢ = oM_parent ⊗ A (Eq. 21): the real part, then the dual part (fewer rows a loop).
    A node with a two-term basis forms A from its two coefficient rows in the same loops
    (no rows of A), any other reads the A rows of X (:func:`_local_rows`)."""
    prefer_wide_vectors()
    if kb <= 2:
        for t in range(m):
            _product_real(W, op, oi, _a8(X, PE, t), t)
        for t in range(m):
            _product_dual(W, op, oi, _a8(X, PE, t), t)
    else:
        for t in range(m):
            _product_real(W, op, oi, _w8(X, _A, t), t)
        for t in range(m):
            _product_dual(W, op, oi, _w8(X, _A, t), t)


@njit(inline="always", **_OPTS)
def _one_dof_subspace_loop(kind, prm, VT, ov, X, m):
    for t in range(m):
        s = _one_dof_subspace(kind, prm, VT[_u(ov + t)])
        X[_u(_S + t)], X[_u(_S + R + t)], X[_u(_S + 2 * R + t)] = s[0], s[1], s[2]
        X[_u(_S + 3 * R + t)], X[_u(_S + 4 * R + t)], X[_u(_S + 5 * R + t)] = s[3], s[4], s[5]


@njit(**_OPTS)
def _subspace_loop(kind, prm, QT, oq, VT, ov, X, m):
    for t in range(m):
        v0 = VT[_u(ov + t)]
        s = _subspace(kind, prm, v0, QT[_u(oq + t)], QT[_u(oq + R + t)], QT[_u(oq + 2 * R + t)],
                      v0, VT[_u(ov + R + t)], VT[_u(ov + 2 * R + t)], VT[_u(ov + 3 * R + t)],
                      VT[_u(ov + 4 * R + t)], VT[_u(ov + 5 * R + t)])
        X[_u(_S + t)], X[_u(_S + R + t)], X[_u(_S + 2 * R + t)] = s[0], s[1], s[2]
        X[_u(_S + 3 * R + t)], X[_u(_S + 4 * R + t)], X[_u(_S + 5 * R + t)] = s[3], s[4], s[5]


@njit(**_OPTS)
def _subspace_rows(kind, prm, QT, oq, VT, ov, X, m):
    """S(q) q̇ (:func:`joints.subspace_velocity`) into the S rows of X (one-dof kinds get a
    loop of their own, vectorised)."""
    prefer_wide_vectors()
    if kind == 1:
        _one_dof_subspace_loop(1, prm, VT, ov, X, m)
    elif kind >= 1 and kind <= _ONE_DOF_MAX:
        _one_dof_subspace_loop(kind, prm, VT, ov, X, m)
    else:
        _subspace_loop(kind, prm, QT, oq, VT, ov, X, m)


@njit(**_OPTS)
def _twist_rows(W, op, oi, X, PE, kb, m):
    """vᵢ = Δ(A)ᵀ v_parent + S(q) q̇: the angular part, then the linear part (A as in
    :func:`_placement_rows`)."""
    prefer_wide_vectors()
    tp = op + 8 * R
    ti = oi + 8 * R
    for t in range(m):
        A = _a8(X, PE, t) if kb <= 2 else _w8(X, _A, t)
        o = _act_inv((A[0], A[1], A[2], A[3], 0.0, 0.0, 0.0, 0.0), W[_u(tp + t)],
                     W[_u(tp + R + t)], W[_u(tp + 2 * R + t)], 0.0, 0.0, 0.0)
        W[_u(ti + t)] = o[0] + X[_u(_S + t)]
        W[_u(ti + R + t)] = o[1] + X[_u(_S + R + t)]
        W[_u(ti + 2 * R + t)] = o[2] + X[_u(_S + 2 * R + t)]
    for t in range(m):
        A = _a8(X, PE, t) if kb <= 2 else _w8(X, _A, t)
        o = _act_inv(A, W[_u(tp + t)], W[_u(tp + R + t)], W[_u(tp + 2 * R + t)],
                     W[_u(tp + 3 * R + t)], W[_u(tp + 4 * R + t)], W[_u(tp + 5 * R + t)])
        W[_u(ti + 3 * R + t)] = o[3] + X[_u(_S + 3 * R + t)]
        W[_u(ti + 4 * R + t)] = o[4] + X[_u(_S + 4 * R + t)]
        W[_u(ti + 5 * R + t)] = o[5] + X[_u(_S + 5 * R + t)]


@njit(**_OPTS)
def _transpose(flat, o, width, m, T, F):
    """T[r·R + t] = flat[o + t·width + r]: a block of ``(m, width)`` rows, transposed; F[t]
    accumulates 0·x, which stays 0 only if every x is finite."""
    prefer_wide_vectors()
    for r in range(width):
        for t in range(m):
            x = flat[_u(o + t * width + r)]
            T[_u(r * R + t)] = x
            F[_u(t)] += 0.0 * x


@njit(**_OPTS)
def _not_finite(F, m):
    """Whether some F[t] is not 0 (a NaN or an infinity went into it)."""
    bad = 0
    for t in range(m):
        bad |= F[_u(t)] != 0.0
    return bad != 0


@njit(inline="always")
def scratch_size(n_nodes, nq, nv):
    """float64 words of :func:`fk_blocks`' scratch: W, q and v transposed (padded), X, F."""
    return (n_nodes * _ROWS + nq + nv + 13 + 22 + 1) * R


@njit(cache=True)
def new_scratch(n_nodes, nq, nv):
    """A scratch for :func:`fk_blocks`, set up once: node 0 (the universe) has the identity
    placement and zero twist, the padding rows of q and v are zero."""
    out = np.zeros(scratch_size(n_nodes, nq, nv))
    out[:R] = 1.0
    return out


@njit(**_OPTS)
def _copy_rows(rows, a, m, S, o):
    """S[o + r·R + t] = rows[r, a + t] for the eight rows of a placement."""
    for r in range(8):
        row = rows[r, a : a + m]
        for t in range(m):
            S[_u(o + r * R + t)] = row[t]


@njit(inline="always", **_OPTS)
def _column(x, e, s0, s1, s2, s3, s4, s5, reference):
    """Δ(x)(s) (the WORLD screw of the joint screw s = (ω; v) at placement x), then
    expressed at e: ``reference`` 1 LOCAL Δ(e)ᵀ, 2 LOCAL_WORLD_ALIGNED v + ω × p_e."""
    w = _act(x, s0, s1, s2, s3, s4, s5)
    if reference == 1:
        return _act_inv(e, w[0], w[1], w[2], w[3], w[4], w[5])
    if reference == 2:
        _, p0, p1, p2 = _qmul(e[4], e[5], e[6], e[7], e[0], -e[1], -e[2], -e[3])
        p0, p1, p2 = 2.0 * p0, 2.0 * p1, 2.0 * p2
        return (w[0], w[1], w[2], w[3] + w[1] * p2 - w[2] * p1, w[4] + w[2] * p0 - w[0] * p2,
                w[5] + w[0] * p1 - w[1] * p0)
    return w


@njit(**_OPTS)
def _screw_column(S, s0, s1, s2, s3, s4, s5, reference, m):
    """The column of a constant screw s at the placements in S (rows 0–7, express 8–15)
    into the column rows of S (16–21): one loop per reference, vectorised."""
    prefer_wide_vectors()
    if reference == 0:
        for t in range(m):
            w = _column(_w8(S, 0, t), _w8(S, 8 * R, t), s0, s1, s2, s3, s4, s5, 0)
            S[_u(16 * R + t)], S[_u(17 * R + t)], S[_u(18 * R + t)] = w[0], w[1], w[2]
            S[_u(19 * R + t)], S[_u(20 * R + t)], S[_u(21 * R + t)] = w[3], w[4], w[5]
    elif reference == 1:
        for t in range(m):
            w = _column(_w8(S, 0, t), _w8(S, 8 * R, t), s0, s1, s2, s3, s4, s5, 1)
            S[_u(16 * R + t)], S[_u(17 * R + t)], S[_u(18 * R + t)] = w[0], w[1], w[2]
            S[_u(19 * R + t)], S[_u(20 * R + t)], S[_u(21 * R + t)] = w[3], w[4], w[5]
    else:
        for t in range(m):
            w = _column(_w8(S, 0, t), _w8(S, 8 * R, t), s0, s1, s2, s3, s4, s5, 2)
            S[_u(16 * R + t)], S[_u(17 * R + t)], S[_u(18 * R + t)] = w[0], w[1], w[2]
            S[_u(19 * R + t)], S[_u(20 * R + t)], S[_u(21 * R + t)] = w[3], w[4], w[5]


@njit(**_OPTS)
def _put_column(JF, S, base, row_stride, m, add):
    """Store (or add) the column rows of S (ω; v) into a Jacobian column, rows [v; ω]
    ``row_stride`` apart."""
    for r in range(6):
        o = base + ((r + 3) % 6) * row_stride
        if add:
            for t in range(m):
                JF[_u(o + t)] += S[_u(16 * R + r * R + t)]
        else:
            for t in range(m):
                JF[_u(o + t)] = S[_u(16 * R + r * R + t)]


def _build(stamp: str):
    """The entry kernels, closing over the stamp of the sources they compile (numba's cache
    key includes the closure: a change in joints.py or _jit.py recompiles them)."""

    @njit(cache=True, nogil=True, **_OPTS)
    def fk_blocks(b0, b1, q, v, ints, reals, units, unit_tol, out_dq, out_tw, flags, scratch):
        """Placements ``out_dq (n_nodes, 8, ≥n)`` and, if v has rows, LOCAL twists
        ``out_tw (n_nodes, 6, ≥n)`` of configurations ``q (n, nq)``, ``v (n, nv)``.

        ``units`` ``(k, 2)``: (start, length) of the unit blocks of q; ``unit_tol``: the
        tolerance of their norms; ``flags (nblocks,)``: see the module docstring. Returns
        the union of the blocks' flags. ``scratch``: :func:`new_scratch`, the calling
        thread's own (never shared between threads). A block's rows live in its part
        ``W`` (node i's eight placement rows then six twist rows from ``i·14·R``), every row
        ``R`` apart, and are copied out when the node is done.
        """
        if stamp == "":
            return 0
        prefer_wide_vectors()
        seen = 0
        n, nq = q.shape
        nv = v.shape[1]
        with_v = v.shape[0] > 0
        nn = ints.shape[0]
        cap = out_dq.shape[2]
        OD = out_dq.reshape(-1)
        OT = out_tw.reshape(-1)
        QF = q.reshape(-1)
        VF = v.reshape(-1)
        size = scratch_size(nn, nq, nv)
        W = scratch[: nn * _ROWS * R]
        QT = scratch[nn * _ROWS * R : (nn * _ROWS + nq + 7) * R]
        VT = scratch[(nn * _ROWS + nq + 7) * R : (nn * _ROWS + nq + nv + 13) * R]
        X = scratch[(nn * _ROWS + nq + nv + 13) * R : size - R]
        F = scratch[size - R : size]
        for blk in range(b0, b1):
            a = blk * B
            m = min(B, n - a)
            flag = 0
            # --- the block's q and v, transposed; NaN/inf; unit blocks -------------------
            F[:m] = 0.0
            _transpose(QF, a * nq, nq, m, QT, F)
            _transpose(VF, a * nv, nv if with_v else 0, m, VT, F)
            if _not_finite(F, m):
                flag |= 1
            for u in range(units.shape[0]):
                if _normalise(QT, units[u, 0] * R, units[u, 1], m, unit_tol):
                    flag |= 2
            # --- the nodes, parents first ------------------------------------------------
            for i in range(1, nn):
                kind, p, iq, iv, mode, kb = (ints[i, 0], ints[i, 1], ints[i, 2], ints[i, 3],
                                             ints[i, 4], ints[i, 5])
                oq = max(iq, 0) * R
                ov = max(iv, 0) * R
                oi = i * _ROWS * R
                op = p * _ROWS * R
                prm = _params(reals, i)  # (scalars, not views: a small call costs less)
                flag |= _coefficient_rows(kind, mode, prm, QT, oq, X, m)
                if kb > 2:
                    _local_rows(reals[i, :64], kb, X, m)
                PE = _two_terms(reals, i)
                _placement_rows(W, op, oi, X, PE, kb, m)
                for r in range(8):
                    base = (i * 8 + r) * cap + a
                    for t in range(m):
                        OD[_u(base + t)] = W[_u(oi + r * R + t)]
                if not with_v:
                    continue
                _subspace_rows(kind, prm, QT, oq, VT, ov, X, m)
                _twist_rows(W, op, oi, X, PE, kb, m)
                for r in range(6):
                    base = (i * 6 + r) * cap + a
                    for t in range(m):
                        OT[_u(base + t)] = W[_u(oi + (8 + r) * R + t)]
            flags[blk] = flag
            seen |= flag
        return seen

    @njit(cache=True, nogil=True, **_OPTS)
    def frame_blocks(b0, b1, n, node_dq, node_tw, frame_node, frame_dq, out_dq, out_tw):
        """Frame placements oM_f = oM_node ⊗ F ``out_dq (nf, 8, ≥n)`` and, if ``out_tw``
        has rows, LOCAL frame twists Δ(F)ᵀ v_node ``out_tw (nf, 6, ≥n)``."""
        if stamp == "":
            return 0
        prefer_wide_vectors()
        with_v = out_tw.shape[0] > 0
        for blk in range(b0, b1):
            a = blk * B
            m = min(B, n - a)
            for f in range(frame_node.shape[0]):
                k = frame_node[f]
                Fq = frame_dq[f]
                X = node_dq[k, :, a : a + m]
                O = out_dq[f, :, a : a + m]
                for t in range(m):
                    x = _qmul(X[0, t], X[1, t], X[2, t], X[3, t], Fq[0], Fq[1], Fq[2], Fq[3])
                    O[0, t], O[1, t], O[2, t], O[3, t] = x
                for t in range(m):
                    d1 = _qmul(X[0, t], X[1, t], X[2, t], X[3, t], Fq[4], Fq[5], Fq[6], Fq[7])
                    d2 = _qmul(X[4, t], X[5, t], X[6, t], X[7, t], Fq[0], Fq[1], Fq[2], Fq[3])
                    O[4, t] = d1[0] + d2[0]
                    O[5, t] = d1[1] + d2[1]
                    O[6, t] = d1[2] + d2[2]
                    O[7, t] = d1[3] + d2[3]
                if with_v:
                    T = node_tw[k, :, a : a + m]
                    OT = out_tw[f, :, a : a + m]
                    Ft = (Fq[0], Fq[1], Fq[2], Fq[3], Fq[4], Fq[5], Fq[6], Fq[7])
                    for t in range(m):
                        o = _act_inv(Ft, T[0, t], T[1, t], T[2, t], T[3, t], T[4, t], T[5, t])
                        OT[0, t], OT[1, t], OT[2, t], OT[3, t], OT[4, t], OT[5, t] = o
        return 0

    @njit(cache=True, nogil=True, **_OPTS)
    def jacobian_blocks(b0, b1, n, q, ints, reals, node_dq, nodes, adds, zero_cols, express,
                        reference, extended, out):
        """Jacobian columns ``out (6, ncols, ≥n)``, rows [v; ω] (Pinocchio's order).

        Column of dof j of every node in ``nodes``: its WORLD screw Δ(oM_node) S e_j
        (mimic nodes add theirs to the mimicked joint's column unless ``extended``, where
        every node has its own, Pinocchio's ``nvExtended`` layout); then expressed at the
        placements ``express (8, ≥n)``: ``reference`` 0 WORLD, 1 LOCAL (Δ(X)ᵀ), 2
        LOCAL_WORLD_ALIGNED (v + ω × p_X). One-dof nodes (a constant screw) take one
        vectorised loop per node; the others evaluate S(q) e_j per configuration. A node
        with ``adds[k]`` adds its columns to those already written (a mimic node), the others
        store theirs; the columns ``zero_cols`` that no node writes are zeroed.
        """
        if stamp == "":
            return 0
        prefer_wide_vectors()
        ncols, cap = out.shape[1], out.shape[2]
        nq = q.shape[1]
        JF = out.reshape(-1)
        S = np.empty(22 * R)  # the node's placement rows, the express rows, a column
        for blk in range(b0, b1):
            a = blk * B
            m = min(B, n - a)
            for c in zero_cols:
                for r in range(6):
                    base = (r * ncols + c) * cap + a
                    for t in range(m):
                        JF[_u(base + t)] = 0.0
            _copy_rows(express, a, m, S, 8 * R)
            for i in nodes:
                kind, iq, nvk = ints[i, 0], max(ints[i, 2], 0), ints[i, 6]
                col0 = ints[i, 7] if extended else ints[i, 3]
                prm = reals[i, 64:]
                _copy_rows(node_dq[i], a, m, S, 0)
                if kind >= 1 and kind <= _ONE_DOF_MAX:
                    sc = _one_dof_subspace(kind, prm, 1.0)
                    _screw_column(S, sc[0], sc[1], sc[2], sc[3], sc[4], sc[5], reference, m)
                    _put_column(JF, S, col0 * cap + a, ncols * cap, m, adds[i])
                    continue
                for j in range(nvk):
                    e = (1.0 if j == 0 else 0.0, 1.0 if j == 1 else 0.0, 1.0 if j == 2 else 0.0,
                         1.0 if j == 3 else 0.0, 1.0 if j == 4 else 0.0, 1.0 if j == 5 else 0.0)
                    for t in range(m):
                        s = _subspace(kind, prm, 1.0, q[a + t, min(iq, nq - 1)],
                                      q[a + t, min(iq + 1, nq - 1)],
                                      q[a + t, min(iq + 2, nq - 1)], e[0], e[1], e[2], e[3],
                                      e[4], e[5])
                        w = _column(_w8(S, 0, t), _w8(S, 8 * R, t), s[0], s[1], s[2], s[3],
                                    s[4], s[5], reference)
                        for r in range(6):
                            S[_u(16 * R + r * R + t)] = w[r]
                    _put_column(JF, S, (col0 + j) * cap + a, ncols * cap, m, adds[i])
        return 0

    @njit(cache=True, nogil=True, **_OPTS)
    def twist_blocks(b0, b1, n, dq, tw, reference, out):
        """LOCAL twists ``tw (k, 6, ≥n)`` of placements ``dq (k, 8, ≥n)`` re-expressed in
        ``out (k, 6, ≥n)``: ``reference`` 0 WORLD Δ(X)(ω + εv), else LOCAL_WORLD_ALIGNED
        (Rω, Rv)."""
        if stamp == "":
            return 0
        prefer_wide_vectors()
        for blk in range(b0, b1):
            a = blk * B
            m = min(B, n - a)
            for k in range(dq.shape[0]):
                X = dq[k, :, a : a + m]
                T = tw[k, :, a : a + m]
                O = out[k, :, a : a + m]
                for t in range(m):
                    x = _dq_rows(X, t)
                    if reference == 0:
                        o = _act(x, T[0, t], T[1, t], T[2, t], T[3, t], T[4, t], T[5, t])
                    else:
                        r = (x[0], x[1], x[2], x[3], 0.0, 0.0, 0.0, 0.0)
                        o = _act(r, T[0, t], T[1, t], T[2, t], T[3, t], T[4, t], T[5, t])
                    O[0, t], O[1, t], O[2, t], O[3, t], O[4, t], O[5, t] = o
        return 0

    @njit(cache=True, nogil=True, **_OPTS)
    def cayley_blocks(b0, b1, n, dq, nodes, order, g_series, out):
        """Principal Cayley-n coordinates (Eq. 47, :mod:`dualkin.cayley._fast_kernels`) of
        the placements ``dq[nodes[j]]`` (rows (8, ≥n)) into ``out (k, 6, ≥n)`` rows (v; v⁰).
        Returns 1 if a pose lies on the chart's singular set or gave a non-finite value."""
        if stamp == "":
            return 0
        prefer_wide_vectors()
        inv_n = 1.0 / order
        g0, g1, g2, g3 = g_series[0], g_series[1], g_series[2], g_series[3]
        S = np.empty(8 * B)
        O = np.empty(6 * B)
        bad = 0
        for blk in range(b0, b1):
            a = blk * B
            m = min(B, n - a)
            for j in range(nodes.shape[0]):
                X = dq[nodes[j]]
                for r in range(8):
                    row = X[r, a : a + m]
                    for t in range(m):
                        S[r * B + t] = row[t]
                if order <= 2:
                    for t in range(m):
                        v = principal_low(S[t], S[B + t], S[2 * B + t], S[3 * B + t],
                                          S[4 * B + t], S[5 * B + t], S[6 * B + t],
                                          S[7 * B + t], order)
                        O[t], O[B + t], O[2 * B + t] = v[0], v[1], v[2]
                        O[3 * B + t], O[4 * B + t], O[5 * B + t] = v[3], v[4], v[5]
                        bad |= v[6]
                else:
                    for t in range(m):
                        v = principal_high(S[t], S[B + t], S[2 * B + t], S[3 * B + t],
                                           S[4 * B + t], S[5 * B + t], S[6 * B + t],
                                           S[7 * B + t], inv_n, g0, g1, g2, g3)
                        O[t], O[B + t], O[2 * B + t] = v[0], v[1], v[2]
                        O[3 * B + t], O[4 * B + t], O[5 * B + t] = v[3], v[4], v[5]
                        bad |= v[6]
                for r in range(6):
                    row = out[j, r, a : a + m]
                    for t in range(m):
                        row[t] = O[r * B + t]
        return bad

    return fk_blocks, frame_blocks, jacobian_blocks, twist_blocks, cayley_blocks


fk_blocks, frame_blocks, jacobian_blocks, twist_blocks, cayley_blocks = _build(
    source_stamp(__file__, joints.__file__, _jit.__file__, cayley_kernels.__file__))
