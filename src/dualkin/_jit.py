"""numba helpers for dualkin's compiled kernels (imports numba: import it lazily, never from
``dualkin/__init__``): a vectorisable ``sincos`` and ``atan2``, ``fma``, the wide-vector
hint, atomics and the helper threads' spin, non-temporal stores, and loads/stores declared
independent to LLVM (scoped no-alias, :func:`row_load`).

A vectorisable ``sincos``.

numba finds no SVML on this machine, so a loop that calls ``np.sin``/``np.cos`` stays
scalar (≈ 10 ns a call, PERF.md). :func:`sincos` is branch-free straight-line code that
LLVM vectorises inside a loop over the batch:

* range reduction x = k·π/2 + y by fused multiply-adds with π/2 split into three doubles
  (``_PIO2_1 + _PIO2_2 + _PIO2_3``); the first step is exact (the difference is a
  multiple of 2⁻⁵² below 1, or Sterbenz for |k| = 1), so y carries one or two roundings;
* the minimax polynomials of fdlibm/musl (``__sin``, ``__cos`` on |y| ≤ π/4) without the
  argument-tail terms (half an ulp given up for a quarter fewer operations), cos with
  musl's compensated 1 − z/2;
* the quadrant k mod 4 by selects.

Measured against 80-bit ``np.sin``/``np.cos`` of ``np.longdouble`` (tests/test_fast_trig.py):
≤ 1.5 ulp for every |x| ≤ 10¹² tried (glibc's own: ≤ 0.52), ≈ 1.2 ns a pair in a
vectorised loop with 512-bit vectors against ≈ 20 ns for ``np.sin`` + ``np.cos``. Arguments beyond :data:`SINCOS_LIMIT`
(2⁴⁰ ≈ 1.1·10¹² rad, past anything measured) are not trusted: the kernels flag the batch
elements that have one and recompute them with the numpy reference.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = [
    "ATAN_COEFFICIENTS",
    "SINCOS_LIMIT",
    "STREAM_ALIGN",
    "atan2_nonneg",
    "array_at",
    "atomic_add",
    "atomic_cas",
    "cpu_relax",
    "fma",
    "no_inline",
    "prefer_wide_vectors",
    "row_load",
    "row_store",
    "sincos",
    "sincos_array",
    "store_fence",
    "stream_store",
    "stream_store8",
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


@njit(cache=True, fastmath=_FM, error_model="numpy")
def sincos_array(x, s, c):
    """Vectorised loop: s[i], c[i] = sincos(x[i]) for 1-d float64 arrays (tests, benchmarks)."""
    prefer_wide_vectors()
    for i in range(x.size):
        a, b = sincos(x[i])
        s[i] = a
        c[i] = b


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


@njit(cache=True, fastmath=_FM, error_model="numpy")
def atan2_nonneg_array(y, x, out):
    """Vectorised loop of :func:`atan2_nonneg` over 1-d float64 arrays (tests)."""
    prefer_wide_vectors()
    for i in range(y.size):
        out[i] = atan2_nonneg(y[i], x[i])


@intrinsic
def atomic_add(typingctx, arr, idx, val):
    """``old = arr[idx]; arr[idx] += val`` atomically (sequentially consistent); int64 arrays."""
    sig = types.int64(arr, types.intp, types.int64)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]])
        return builder.atomic_rmw("add", ptr, args[2], "seq_cst")

    return sig, codegen


@intrinsic
def atomic_cas(typingctx, arr, idx, expected, new):
    """``old = arr[idx]; if old == expected: arr[idx] = new``, atomically; returns old.

    Sequentially consistent compare-and-swap on an int64 array element.
    """
    sig = types.int64(arr, types.intp, types.int64, types.int64)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]])
        pair = builder.cmpxchg(ptr, args[2], args[3], "seq_cst", "seq_cst")
        return builder.extract_value(pair, 0)

    return sig, codegen


@intrinsic
def array_at(typingctx, addr, shape, dtype):
    """A C-contiguous array of ``dtype`` and ``shape`` (an int or a tuple of ints) at the
    integer address ``addr``, with no reference count (what ``numba.carray`` of a
    pointer gives, but usable in functions compiled without NRT, ``_nrt=False``).

    The caller guarantees that the memory stays alive while the array is used and holds
    that many elements of that dtype (the helper threads' job slots and the arguments
    published there, :mod:`dualkin._parallel`).
    """
    if isinstance(shape, types.Integer):
        ndim = 1
    elif isinstance(shape, types.BaseTuple) and all(isinstance(t, types.Integer)
                                                     for t in shape):
        ndim = len(shape)
    else:
        return None
    if isinstance(dtype, types.NumberClass):
        element = dtype.instance_type
    elif isinstance(dtype, types.DType):
        element = dtype.dtype
    else:
        return None
    retty = types.Array(element, ndim, "C")
    sig = retty(types.int64, shape, dtype)

    def codegen(context, builder, signature, args):
        from numba.np.arrayobj import populate_array

        intp = context.get_value_type(types.intp)
        if ndim == 1:
            dims = [context.cast(builder, args[1], signature.args[1], types.intp)]
        else:
            dims = [context.cast(builder, d, t, types.intp) for d, t in
                    zip(cgutils.unpack_tuple(builder, args[1], ndim), signature.args[1])]
        itemsize = context.get_abi_sizeof(context.get_data_type(element))
        strides = [ir.Constant(intp, itemsize)]
        for d in reversed(dims[1:]):
            strides.insert(0, builder.mul(strides[0], d))
        ary = context.make_array(retty)(context, builder)
        data = builder.inttoptr(args[0], ary.data.type)
        populate_array(ary, data=data, shape=cgutils.pack_array(builder, dims),
                       strides=cgutils.pack_array(builder, strides),
                       itemsize=ir.Constant(intp, itemsize), meminfo=None)
        return ary._getvalue()

    return sig, codegen


#: bytes a :func:`stream_store8` destination must be aligned to (one cache line, one zmm)
STREAM_ALIGN = 64


@intrinsic
def stream_store8(typingctx, arr, offset, v0, v1, v2, v3, v4, v5, v6, v7):
    """Store v0…v7 at elements ``offset … offset + 7`` of ``arr``'s buffer, non-temporally.

    One aligned 64-byte vector store with LLVM's ``!nontemporal`` hint (``vmovntpd`` on
    x86-64): the line goes to memory through the write-combining buffers without being
    read first (a normal store of a line that is not cached reads it: half the bandwidth)
    and without evicting the cache. Measured here writing 640 B per configuration:
    ≈ 20 GB/s per core whatever N, against 20 GB/s (N = 10⁴) down to 7 GB/s (N = 10⁶) for
    ordinary stores, and 43 vs 12 GB/s with both cores at N = 10⁶.

    ``offset`` counts float64 elements from ``arr``'s data pointer (any number of
    dimensions: the caller computes it from the strides). The address must be
    :data:`STREAM_ALIGN`-byte aligned — not checked here: the caller guarantees it — and
    the stores are weakly ordered: call :func:`store_fence` before another thread may
    read them.
    """
    sig = types.void(arr, types.intp, *(types.float64,) * 8)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = builder.gep(ary.data, [args[1]])
        vty = ir.VectorType(ir.DoubleType(), 8)
        vec = ir.Constant(vty, ir.Undefined)
        for k in range(8):
            vec = builder.insert_element(vec, args[2 + k], ir.Constant(ir.IntType(32), k))
        store = builder.store(vec, builder.bitcast(ptr, vty.as_pointer()), align=STREAM_ALIGN)
        store.set_metadata("nontemporal", builder.module.add_metadata([ir.Constant(ir.IntType(32), 1)]))
        return context.get_dummy_value()

    return sig, codegen


# --- loads and stores whose independence LLVM is told (scoped no-alias) -----------------
#
# A loop that reads a parent's rows of the kernel's scratch, writes its node's rows and
# streams them to the output touches 25–40 rows; LLVM cannot prove those rows apart (they
# are views of one buffer at offsets known only at run time) and gives up vectorising such
# a loop rather than check every pair at run time ("too many memory checks", "too many
# SCEV assumptions"). The accesses below carry LLVM's scoped no-alias metadata instead:
# each belongs to one of three scopes — ``read`` (loads), ``node`` (stores to the
# scratch), ``out`` (streamed stores to a result array) — and is declared not to alias
# the other two, so the loop vectorises with no run-time check at all.
#
# The promise, which the caller keeps: within one call of the function that uses them, no
# ``read`` load touches memory that a ``node`` or ``out`` store of that call writes, and
# ``node`` and ``out`` stores never touch the same memory. The metadata holds for the
# whole function it ends up in, so such a function must also call :func:`no_inline`
# (inlined into its caller, its promise would extend to the caller's other accesses).

_SCOPE_NAMES = ("read", "node", "out")


def _tag_scope(builder, inst, scope: str) -> None:
    module = builder.module
    domain = module.add_metadata([ir.MetaDataString(module, "dualkin.kernel.rows")])
    scopes = {k: module.add_metadata([ir.MetaDataString(module, f"dualkin.kernel.{k}"), domain])
              for k in _SCOPE_NAMES}
    inst.set_metadata("alias.scope", module.add_metadata([scopes[scope]]))
    inst.set_metadata("noalias", module.add_metadata([scopes[k] for k in _SCOPE_NAMES
                                                      if k != scope]))


def _element_pointer(context, builder, aryty, ary, idx):
    data = context.make_array(aryty)(context, builder, ary).data
    return builder.gep(data, [idx], inbounds=True)


@intrinsic
def row_load(typingctx, arr, idx):
    """``arr.flat[idx]`` (a float64 of a contiguous buffer) in the scope ``read``.

    No bounds check, no negative-index wraparound. See the scoped no-alias note above.
    """
    sig = types.float64(arr, types.intp)

    def codegen(context, builder, signature, args):
        value = builder.load(_element_pointer(context, builder, signature.args[0], *args),
                             align=8)
        _tag_scope(builder, value, "read")
        return value

    return sig, codegen


@intrinsic
def row_store(typingctx, arr, idx, value):
    """``arr.flat[idx] = value`` (float64, contiguous buffer) in the scope ``node``."""
    sig = types.void(arr, types.intp, types.float64)

    def codegen(context, builder, signature, args):
        ptr = _element_pointer(context, builder, signature.args[0], args[0], args[1])
        _tag_scope(builder, builder.store(args[2], ptr, align=8), "node")
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def stream_store(typingctx, arr, idx, value):
    """``arr.flat[idx] = value``, non-temporal, in the scope ``out``, inside a vector loop.

    Meant for a loop over t (the innermost index, step 1) that LLVM vectorises with up to
    8 doubles a vector and unrolls up to 4 times: the store is declared 64-byte aligned,
    so that the vector stores become aligned non-temporal ones (``vmovntpd``, as
    :func:`stream_store8`). The caller guarantees that element ``idx`` at the loop's first
    t is 64-byte aligned and that the loop runs a multiple of 32 times (so every vector
    store starts on a line and no scalar remainder is left), and calls
    :func:`store_fence` before another thread reads the stores.
    """
    sig = types.void(arr, types.intp, types.float64)

    def codegen(context, builder, signature, args):
        ptr = _element_pointer(context, builder, signature.args[0], args[0], args[1])
        store = builder.store(args[2], ptr, align=STREAM_ALIGN)
        store.set_metadata("nontemporal", builder.module.add_metadata([ir.Constant(ir.IntType(32), 1)]))
        _tag_scope(builder, store, "out")
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def no_inline(typingctx):
    """Mark the calling function ``noinline`` (an LLVM attribute; see the note above)."""
    sig = types.none()

    def codegen(context, builder, signature, args):
        builder.function.attributes.add("noinline")
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def store_fence(typingctx):
    """``sfence``: make this thread's non-temporal stores visible before later stores.

    A no-op (a plain release fence) on CPUs other than x86-64.
    """
    sig = types.void()

    def codegen(context, builder, signature, args):
        import platform

        if platform.machine().lower() in ("x86_64", "amd64"):
            fnty = ir.FunctionType(ir.VoidType(), [])
            fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.x86.sse.sfence")
            builder.call(fn, [])
        else:  # pragma: no cover - other architectures
            builder.fence("release")
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def cpu_relax(typingctx):
    """The x86 ``pause`` hint inside a spin loop (nothing elsewhere)."""
    sig = types.void()

    def codegen(context, builder, signature, args):
        import platform

        if platform.machine().lower() in ("x86_64", "amd64"):
            fnty = ir.FunctionType(ir.VoidType(), [])
            fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.x86.sse2.pause")
            builder.call(fn, [])
        return context.get_dummy_value()

    return sig, codegen


@njit(cache=True, nogil=True)
def spin_until_above(counter, value, max_spins):
    """Spin (without the GIL) until ``counter[0] > value`` or ``max_spins`` rounds pass.

    Returns whether the counter moved. Used by the kernels' helper threads
    (:mod:`dualkin._parallel`) to wait a little for the next job instead of sleeping: a
    sleeping thread takes 50–100 µs to wake here, as long as a whole 10³-configuration call.
    One round is a ``pause`` and an atomic read (≈ 25 ns on this machine).
    """
    for _ in range(max_spins):
        if atomic_add(counter, 0, 0) > value:
            return True
        cpu_relax()
    return False
