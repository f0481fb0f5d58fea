"""Compiled batched dual FK (numba), with the numpy reference as the fallback and the judge.

``forward_kinematics(dm, q, v=None, backend="auto")`` returns the same
:class:`~dualkin.bridge.fk.KinematicsResult` as the numpy reference
(:func:`dualkin.bridge.fk.forward_kinematics`): placements of every joint (and frame)
as unit dual quaternions and LOCAL twists, in the reference's buffers (node, component,
batch). It is also reached as ``DualModel.forward_kinematics(q, v, backend=...)``.

Backends:

* ``"numba"``: the kernel of :mod:`dualkin.bridge.fast._fk` (structure-of-arrays blocks
  of 512 configurations, the batch innermost, 512-bit vector loops, a vectorised
  ``sincos``, blocks shared by :func:`threads` threads through an atomic counter).
  Raises ``ImportError`` with an install hint when numba is missing.
* ``"numpy"``: the reference.
* ``"auto"`` (default here): numba when it is importable and the batch has at least
  :data:`AUTO_MIN_BATCH` elements, else numpy.

Every node kind of DualModel is handled by the kernel (every Pinocchio 4.1 joint type,
mimic and composite joints included), so no model falls back; batch elements with an
angle beyond the kernel's trusted sincos range (|θ| > 2⁴⁰ rad) are recomputed with the
reference. numba is imported on the first call only: ``import dualkin`` and ``import
dualkin.bridge`` never import it. The first call on a machine compiles the kernel
(tens of seconds) and caches it (numba ``cache=True``, in ``__pycache__`` or
``NUMBA_CACHE_DIR``); later processes load it in well under a second (:func:`warm_up`
reports both).

The kernel and the reference agree to ≤ 1e-14 (scale-relative) on every robot of
``dualkin validate --all`` (tests/test_kernel.py; :func:`compare_with_reference`).

Lower levels, for loops that call the kernel many times: :func:`kernel_arrays` (checked
inputs, the output arrays, no result object; the chunked driver's per-chunk call),
:func:`run_kernel` (already checked ``(n, nq)`` rows) and :func:`empty_outputs` (output
arrays to reuse: a call checks their layout once per kind of call, then only that they
are the same arrays, still writeable and of the same shape; see :class:`_Call`).
"""

from __future__ import annotations

import math
import time
import weakref

import numpy as np

from ... import _parallel as _threads
from ..._buffers import address
from ..._parallel import set_threads, threads
from ..fk import KinematicsResult
from ..fk import forward_kinematics as reference_forward_kinematics
from .buffers import aligned_empty, empty_outputs, set_pool_bytes, streamable
from .pack import PackedModel, packed

__all__ = [
    "AUTO_MIN_BATCH",
    "BACKENDS",
    "FastKinematicsResult",
    "PackedModel",
    "STREAM_MIN_BYTES",
    "aligned_empty",
    "block_step",
    "compare_with_reference",
    "empty_outputs",
    "forward_kinematics",
    "kernel_arrays",
    "numba_available",
    "packed",
    "resolve_backend",
    "run_kernel",
    "set_pool_bytes",
    "set_threads",
    "streamable",
    "threads",
    "warm_up",
]

#: accepted ``backend`` values
BACKENDS = ("auto", "numba", "numpy")

#: ``backend="auto"`` uses the kernel from this many batch elements on
AUTO_MIN_BATCH = 64

_NUMBA_HINT = (
    "the 'numba' backend needs numba: pip install 'dualkin[fast]' (or pip install numba)"
)


_NUMBA_FOUND = None


def numba_available() -> bool:
    """True when numba can be imported (looked up once, without importing it)."""
    global _NUMBA_FOUND
    if _NUMBA_FOUND is None:
        import importlib.util

        _NUMBA_FOUND = importlib.util.find_spec("numba") is not None
    return _NUMBA_FOUND


def resolve_backend(backend: str | None, n: int) -> str:
    """'numba' or 'numpy' for ``backend`` and a batch of n elements (see module doc)."""
    if backend is None:
        backend = "auto"
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if backend == "auto":
        return "numba" if (n >= AUTO_MIN_BATCH and numba_available()) else "numpy"
    if backend == "numba" and not numba_available():
        raise ImportError(_NUMBA_HINT)
    return backend


_FK = None
_SHARED = None


def _shared_module():
    """The kernel module with its helper wait compiled (or loaded) and registered (once)."""
    global _SHARED
    if _SHARED is None:
        from ..._parallel import SLOT_SIZE

        fk = _kernel_module()
        fk.serve(np.zeros(SLOT_SIZE, dtype=np.int64), 0, 0, 0)  # compile here, not in a helper
        _threads.set_native_server(fk.serve)
        _SHARED = fk
    return _SHARED


def _kernel_module():
    global _FK
    if _FK is None:
        try:
            from . import _fk
        except ImportError as exc:  # pragma: no cover - numba missing
            raise ImportError(f"{_NUMBA_HINT} ({exc})") from None
        _FK = _fk
    return _FK


class _LazyCoefficients:
    """``coefs[k]`` of the reference (local-transform coefficients), computed on first use.

    The kernel does not keep them; only ``KinematicsResult.parent_placements`` reads them.
    """

    def __init__(self, dm, q2, normalise=False):
        self._dm = dm
        self._q2 = q2
        self._normalise = normalise
        self._coefs = None

    def __getitem__(self, k):
        if self._coefs is None:
            from ..fk import _coefficients, _plan

            q2 = _normalised_units(self._dm, self._q2) if self._normalise else self._q2
            qT = np.ascontiguousarray(q2.T)
            self._coefs = _coefficients(self._dm, _plan(self._dm), qT, qT.shape[1], False)[0]
        return self._coefs[k]


class FastKinematicsResult(KinematicsResult):
    """A :class:`~dualkin.bridge.fk.KinematicsResult` filled by the compiled kernel.

    Same attributes and methods; frame placements and LOCAL frame twists come from the
    kernel when it computed them (``frames=True``), else they are derived on demand as in
    the reference.
    """

    backend = "numba"

    def __init__(self, dm, batch, q, v, node_dq, node_twist, q2, frame_dq=None, frame_tw=None,
                 normalise=False):
        # normalise: q2's unit blocks were normalised by the kernel only (q is then
        # normalised when first read, like the reference's check_configuration does)
        self._q_normalise = bool(normalise and dm.unit_blocks)
        super().__init__(dm, batch, q, v, node_dq, node_twist,
                         _LazyCoefficients(dm, q2, self._q_normalise), None)
        self._frame_dq = frame_dq
        self._frame_tw = frame_tw

    @property
    def q(self):
        """The configurations, unit blocks normalised (as used by the kernel)."""
        if self._q_normalise:
            nq = self.model.nq
            self._q_raw = _normalised_units(self.model, self._q_raw.reshape(-1, nq)).reshape(
                self._q_raw.shape)
            self._q_normalise = False
        return self._q_raw

    @q.setter
    def q(self, value):
        self._q_raw = value

    def _frame_rows(self) -> np.ndarray:
        if self._frame_dq is not None:
            return self._frame_dq
        return super()._frame_rows()

    def _frame_twist_ref_rows(self, ref: str) -> np.ndarray:
        if ref == "local" and self._frame_tw is not None:
            return self._frame_tw
        if ref == "local_world_aligned" and self._frame_tw is not None:
            from ..fk import rotate_rows

            return self._cached(
                "ft_lwa",
                lambda: rotate_rows(
                    np.moveaxis(self._frame_rows(), 1, 0), np.moveaxis(self._frame_tw, 1, 0)
                ).swapaxes(0, 1),
            )
        return super()._frame_twist_ref_rows(ref)


_F64 = np.dtype(np.float64)


def _prepare(dm, q, v, non_unit, finite=True):
    """Checked, broadcast, C-contiguous ``(n, nq)`` / ``(n, nv)`` arrays and the batch shape.

    ``finite=False`` leaves the NaN/inf scan and the normalisation of q's unit blocks to
    the kernel (:func:`run_kernel` raises :class:`_NonFinite` / :class:`_NonUnit` and the
    caller reports or handles them with the full check).
    """
    if (not finite and type(q) is np.ndarray and q.dtype is _F64 and q.ndim == 2
            and q.shape[1] == dm.nq and q.flags.c_contiguous and non_unit in ("warn", "raise")
            and (v is None or (type(v) is np.ndarray and v.dtype is _F64
                               and v.shape == (q.shape[0], dm.nv) and v.flags.c_contiguous))):
        n = q.shape[0]  # the common case, what the checks below would return (3–8 µs less)
        return q, v, q, v, (n,), n
    q = dm.check_configuration(q, non_unit, finite=finite, unit=finite)
    q, v, batch = dm.broadcast_batches(q, None if v is None else dm.check_velocity(v, finite=finite))
    n = math.prod(batch)
    q2 = np.ascontiguousarray(q.reshape(n, dm.nq))
    v2 = None if v is None else np.ascontiguousarray(v.reshape(n, dm.nv))
    return q, v, q2, v2, batch, n


def run_kernel(dm, q2, v2=None, *, frames=False, out=None, threads=None):
    """Raw kernel call on checked ``(n, nq)`` / ``(n, nv)`` C-contiguous float64 arrays.

    Returns ``(node_dq, node_tw, frame_dq, frame_tw)`` in the reference's buffer layout
    (``(n_nodes, 8, n)``, ``(n_nodes, 6, n)``, ``(nframes, 8, n)``, ``(nframes, 6, n)``;
    None where not computed). ``out``: optional tuple of preallocated arrays of those
    shapes (reused across calls by the chunked driver, :mod:`dualkin.bridge.chunked`);
    arrays from :func:`empty_outputs` (64-byte aligned rows) let the kernel stream its
    stores to memory, which is faster for outputs beyond the caches (:mod:`.buffers`).
    Two calls must not write the same arrays at once. ``threads``: threads to share the
    blocks with (default :func:`threads`, the CPUs of this process); batches of fewer than
    :data:`PARALLEL_MIN_BATCH` run on the caller only. Inputs are not checked here: use
    :func:`forward_kinematics`.

    What a call derives from its output arrays — their layout, the plan of blocks, the
    call block the compiled side reads (:func:`~dualkin.bridge.fast._fk.fill_block`) — is
    kept per model for the next call of the same kind on the same arrays (:class:`_Call`),
    so that a loop over chunks, or over fresh results that it drops (the result pool then
    hands out the same arrays), pays for it once.
    """
    # (the module with the helpers' wait registered: without it they never serve a slot)
    fk = _SHARED if _SHARED is not None else _shared_module()
    n = q2.shape[0]
    if threads is None:
        nthreads = _threads.threads()
    elif isinstance(threads, (int, np.integer)) and not isinstance(threads, bool) and threads >= 1:
        nthreads = int(threads)
    else:
        raise ValueError(f"threads must be an int >= 1 or None, got {threads!r}")
    with_v = v2 is not None
    frames = bool(frames)
    store = _SCRATCH.get(id(dm))
    if store is None:
        store = _store(dm)
    trusted = out is None  # our own arrays: their layout needs no check
    if trusted:
        out = empty_outputs(dm, n, velocities=with_v, frames=frames, pool=True)
    node_dq, node_tw, frame_dq, frame_tw = out
    wanted = (node_dq, node_tw if with_v else None, frame_dq if frames else None,
              frame_tw if (frames and with_v) else None)
    calls = store["calls"]
    key = (id(node_dq), n, with_v, frames, nthreads)
    call = calls.get(key)
    if call is None or not call.fits(wanted):
        call = _new_call(fk, dm, store, out, wanted, n, with_v, frames, nthreads, trusted)
        if len(calls) >= 64:  # (many batch sizes or arrays: a dask array's blocks, say)
            calls.clear()
        calls[key] = call
    vx = v2 if with_v else _EMPTY2
    # the slots first: a sleeping helper is woken there, and wakes while this call starts
    slots = _threads.acquire_slots(call.nthreads - 1) if call.nthreads > 1 else _NO_SLOTS
    free = store["free"]
    try:
        mine = free.pop()
    except IndexError:  # (the first call, or calls from several Python threads at once)
        mine = fk.new_scratch(*store["sizes"])
    try:
        if slots is not None:  # helpers get the job in their slots (no GIL, _fk.fk_call)
            fk.fk_call(call.block, q2, vx, mine, slots, False)
            done = call
        else:  # another thread's call holds the slots: share through Python jobs, with a
            # block of its own (a late job must not meet a later call's counters)
            done = _new_call(fk, dm, store, out, wanted, n, with_v, frames, nthreads, True)
            jobs = [(fk, done, q2, vx, w) for w in store["helpers"][: done.nthreads - 1]]
            _threads.run_shared(_python_job, jobs, (fk, done, q2, vx, mine), done.nthreads)
    finally:
        if slots is not None and slots is not _NO_SLOTS:
            _threads.release_slots()
        free.append(mine)
    if done.sync[2]:
        _recompute_flagged(dm, q2, v2, done.flags, done.step, node_dq, node_tw, frame_dq,
                           frame_tw)
    return node_dq, node_tw, frame_dq, frame_tw


def _python_job(fk, call, q2, vx, scratch) -> None:
    """One thread's part of a call shared through Python jobs (:func:`run_kernel`).

    The job holds ``call`` itself, not only its block: the block addresses the record's
    counters and flags, and a job that starts after the call is over (the caller does
    not wait for Python jobs) must still find them alive — and every block done.
    """
    fk.fk_call(call.block, q2, vx, scratch, _NO_SLOTS, True)


class _Call:
    """One kind of kernel call (n, v, frames, threads) on one set of output arrays, made
    ready once by :func:`_new_call` and kept in the model's store (:func:`run_kernel`).

    ``block``: the call block (int64, :func:`~dualkin.bridge.fast._fk.fill_block`),
    ``flags``, ``sync``: the per-block flags and the counters it points to, ``step``,
    ``nthreads``: the plan. The output arrays are referred to weakly — a kept call must
    not keep a dropped result's buffers from the result pool — with their shapes and
    strides, so that :meth:`fits` tells whether the arrays of a call are the very ones
    the block addresses; ``keep`` holds the other arrays it addresses.
    """

    __slots__ = ("block", "flags", "sync", "step", "nthreads", "keep", "_checks")

    def fits(self, wanted) -> bool:
        """Whether a call writing ``wanted`` (the arrays used, None for the others) may
        use this one's block: the same array objects, still of the same geometry and
        writeable (a user may lock or reshape an array in place)."""
        for k, ref, geometry in self._checks:
            a = wanted[k]
            if ref() is not a or not a.flags.writeable or (a.shape, a.strides) != geometry:
                return False
        return True


_NO_SLOTS = np.zeros(0, dtype=np.int64)


def _new_call(fk, dm, store, out, wanted, n, with_v, frames, nthreads, trusted) -> _Call:
    """A :class:`_Call` for these arrays (checked unless ``trusted``: arrays of
    :func:`empty_outputs`), its block filled in."""
    plans = store["plans"]
    plan = plans.get((n, nthreads))
    if plan is None:
        if len(plans) > 256:  # (many batch sizes: a dask array's blocks)
            plans.clear()
        plan = plans[n, nthreads] = _plan(fk, n, nthreads)
    step, nblocks, nt = plan
    flats, layout, stream = _prepared_outputs(out, wanted, n, dm.n_nodes, dm.nframes, trusted)
    table = _helper_table(fk, store, nt - 1)
    call = _Call()
    call.step, call.nthreads = step, nt
    call.flags = np.empty(nblocks, dtype=np.int8)
    call.sync = np.zeros(3, dtype=np.int64)  # blocks claimed, blocks done, blocks flagged
    call.block = np.empty(fk.CALL_SIZE, dtype=np.int64)
    opts = _opts(with_v, frames, 1, stream, step)
    helper_opts = _opts(with_v, frames, 0, stream, step)
    model = store["model_args"]
    fk.fill_block(call.block, table, opts, helper_opts, *model, *flats, layout, call.flags,
                  call.sync)
    call.keep = (table, opts, helper_opts, model, layout)
    call._checks = [(k, weakref.ref(a), (a.shape, a.strides)) for k, a in enumerate(wanted)
                    if a is not None]
    return call


def _plan(fk, n: int, nthreads: int) -> tuple:
    """``(step, nblocks, threads)`` of a call on n configurations with nthreads threads."""
    if n < PARALLEL_MIN_BATCH:
        nthreads = 1
    step = block_step(n, nthreads, fk.BLOCK)
    nblocks = (n + step - 1) // step
    return step, nblocks, (1 if nblocks < 2 else nthreads)


class _NonFinite(ValueError):
    """q or v holds NaN or inf (found by the kernel); the caller reports where."""


class _NonUnit(ValueError):
    """A unit block of q has a norm ≠ 1 beyond the tolerance (found by the kernel)."""


#: batches below this run on the calling thread only (waking a helper costs more)
PARALLEL_MIN_BATCH = 256

#: outputs of at least this many bytes are written with streamed (non-temporal) stores
#: when they are laid out for it (:mod:`dualkin.bridge.fast.buffers`); smaller ones stay
#: in cache for whoever reads them next. Measured with fresh results at N = 10³ and
#: 3·10³ (ur5, panda, with and without v; medians of 150 interleaved calls): streamed
#: results made the call 12–25 % faster at 10³ and up to 34 % at 3·10³, and a caller that
#: then read every result (numpy sum) 3–9 % slower at 10³ and no slower at 3·10³; with
#: 2 MB (before the one-dof loops streamed their rows) only outputs from N ≈ 2·10³ on
#: were streamed.
STREAM_MIN_BYTES = 256 * 2**10

def block_step(n: int, nthreads: int, block: int) -> int:
    """Configurations per block for a batch of n on nthreads threads.

    At most ``block`` (528: rows of the kernel's scratch are that far apart, see
    ``_fk.BLOCK``), and as equal as that allows over a number of blocks that is a
    multiple of nthreads: N = 10³ on two threads is two blocks of 504 and 496 rather than
    528 and 472, N = 1500 four of 384 rather than 528, 528, 444 (one thread doing two).
    A multiple of 8, and of 32 when each thread gets several blocks: the kernel streams a
    block's results from its vector loops in runs of 32 configurations and stores the
    rest normally (N = 10⁴ of panda and tiago_dual: blocks of 512 were 6–15 % faster than
    of 504). Shorter blocks cost more per configuration (per-node loop overheads:
    64-configuration blocks were 1.3–1.6× slower), so no more blocks than that.
    """
    if nthreads <= 1:
        return block - block % 32
    if n <= nthreads * block:  # one block per thread
        return min(block, -(-n // (8 * nthreads)) * 8)
    cap = block - block % 32
    rounds = -(-n // (nthreads * cap))
    return min(cap, -(-n // (32 * nthreads * rounds)) * 32)


_OPTS: dict = {}


def _opts(with_v, frames, wait, stream, step) -> np.ndarray:
    """The kernel's ``opts`` array (cached: a handful of distinct values occur)."""
    key = (bool(with_v), bool(frames), int(wait), bool(stream), int(step))
    arr = _OPTS.get(key)
    if arr is None:
        arr = _OPTS[key] = np.array(key, dtype=np.int64)
    return arr


_EMPTY2 = np.empty((0, 0))
_EMPTY1 = np.empty(0)
_OUT_NAMES = ("node placements", "node twists", "frame placements", "frame twists")


def _flat_view(arr, span):
    """A 1-d float64 view of ``span`` elements from ``arr``'s first element."""
    if arr.flags.c_contiguous:
        return arr.reshape(-1)
    base = arr.base
    if isinstance(base, np.ndarray) and base.dtype == np.uint8 and base.ndim == 1:  # ours
        offset = arr.__array_interface__["data"][0] - base.__array_interface__["data"][0]
        return np.ndarray((span,), dtype=np.float64, buffer=base, offset=offset)
    return np.lib.stride_tricks.as_strided(arr, shape=(span,), strides=(8,))


def _prepared_outputs(out, wanted, n, nn, nf, trusted):
    """``(flats, layout, stream)`` of the output arrays ``wanted`` (the arrays of ``out`` a
    call writes, None for the others), checked unless ``trusted``.

    An :class:`~dualkin.bridge.fast.buffers.Outputs` of :func:`empty_outputs` carries the
    flat views; its arrays are aligned and padded by construction, so only their shapes
    are checked.
    """
    used = [a for a in wanted if a is not None]
    known = getattr(out, "flats", None)
    if known is not None:  # (plain loops: generators cost ≈ 1 µs each here)
        shapes = ((nn, 8, n), (nn, 6, n), (nf, 8, n), (nf, 6, n))
        flats = [_EMPTY1, _EMPTY1, _EMPTY1, _EMPTY1]
        strides = [(0, 0), (0, 0), (0, 0), (0, 0)]
        nbytes = 0
        for k in range(4):
            a = wanted[k]
            if a is None:
                continue
            if a.shape != shapes[k] or not a.flags.writeable:
                known = None  # reported by the full check below
                break
            flats[k] = known[k]
            st = a.strides
            strides[k] = (st[0] // 8, st[1] // 8)
            nbytes += a.nbytes
    if known is not None:
        return flats, _layout(strides), nbytes >= STREAM_MIN_BYTES
    # (a wrong shape of an Outputs is reported here too)
    flats, layout = _flatten_outputs(wanted, (8, 6, 8, 6), (nn, nn, nf, nf), n, trusted)
    # arrays from empty_outputs are streamable by construction (checking costs 1 µs each)
    stream = (sum(a.nbytes for a in used) >= STREAM_MIN_BYTES
              and (trusted or all(streamable(a) for a in used)))
    return flats, layout, stream


def _layout(strides) -> np.ndarray:
    """The kernel's int64 ``layout [s0, s1]×4`` for four (object, component) strides
    (elements); a handful of distinct ones occur: kept, never written to."""
    (a, b), (c, d), (e, f), (g, h) = strides
    key = (a, b, c, d, e, f, g, h)
    layout = _LAYOUTS.get(key)
    if layout is None:
        if len(_LAYOUTS) > 256:
            _LAYOUTS.clear()
        layout = _LAYOUTS[key] = np.array(key, dtype=np.int64)
    return layout


def _flatten_outputs(arrays, comps, objects, n, trusted=False):
    """1-d views of the output arrays for the kernel and their element strides.

    Each array must be float64 ``(objects, comps, n)`` with a contiguous last axis (any
    other strides; checked unless ``trusted``: arrays from :func:`empty_outputs`); returns
    the four flat views (empty where None) and the int64 ``layout [s0, s1]×4`` that
    :func:`dualkin.bridge.fast._fk.fk_blocks` indexes them by.
    """
    flats = []
    strides = [(0, 0)] * 4
    for k, arr in enumerate(arrays):
        if arr is None:
            flats.append(_EMPTY1)
            continue
        shape = (objects[k], comps[k], n)
        if not trusted and (
                not isinstance(arr, np.ndarray) or arr.dtype != np.float64 or arr.shape != shape
                or not arr.flags.writeable or arr.strides[2] != 8
                or min(arr.strides) < 0 or arr.strides[0] % 8 or arr.strides[1] % 8):
            got = (f"{type(arr).__name__} {getattr(arr, 'dtype', '')} "
                   f"{getattr(arr, 'shape', '')} strides {getattr(arr, 'strides', '')}")
            raise ValueError(
                f"out[{k}] ({_OUT_NAMES[k]}) must be a writeable float64 array of shape "
                f"{shape} with a contiguous last axis, got {got}"
            )
        s0, s1 = arr.strides[0] // 8, arr.strides[1] // 8
        span = (shape[0] - 1) * s0 + (shape[1] - 1) * s1 + n if n else 0
        flats.append(_flat_view(arr, span))
        strides[k] = (s0, s1)
    return flats, _layout(strides)


_LAYOUTS: dict = {}


#: scratch stores by id of their model, dropped when the model is collected (not on the
#: model itself: it would then be pickled with it, 44 MB for tiago_dual, to every dask
#: worker; a WeakKeyDictionary lookup cost 1.5 µs a call)
_SCRATCH: dict = {}


def _store(dm) -> dict:
    """What the kernel keeps per model (in :data:`_SCRATCH`, dropped with the model)."""
    store = _SCRATCH.get(id(dm))
    if store is None:
        store = {"sizes": (dm.nq, dm.nv, dm.n_nodes, dm.nframes), "free": [], "helpers": [],
                 "table": np.zeros((0, 2), dtype=np.int64), "plans": {}, "calls": {},
                 "model_args": packed(dm).model_args()}
        _SCRATCH[id(dm)] = store
        weakref.finalize(dm, _SCRATCH.pop, id(dm), None)
    return store


def _helper_table(fk, store, nhelpers: int) -> np.ndarray:
    """The helpers' work arrays as an int64 ``(nhelpers, 2)`` table (address, size in
    doubles of each) for a call block (:func:`~dualkin.bridge.fast._fk.fill_block`).

    Each work array is made by :func:`~dualkin.bridge.fast._fk.new_scratch` (frames
    included) and kept between calls, per model (``store["helpers"]``; the caller's are
    taken from ``store["free"]`` for the call and given back, so that calls from several
    Python threads at once never share one): at 528 configurations per block it is
    0.6–6 MB (23 MB with the frames of tiago_dual), which malloc would map and the OS
    zero on every call, and node 0's rows are filled in once. A helper thread runs its
    jobs one after the other, so helper k always gets the same array.
    """
    helpers = store["helpers"]
    if len(helpers) < nhelpers:
        while len(helpers) < nhelpers:
            helpers.append(fk.new_scratch(*store["sizes"]))
        store["table"] = np.array([[address(w), w.size] for w in helpers], dtype=np.int64)
    return store["table"][:nhelpers]


def _recompute_flagged(dm, q2, v2, flags, block, node_dq, node_tw, frame_dq, frame_tw):
    """Batch elements of flagged blocks (an angle beyond the kernel's sincos range): numpy."""
    n = q2.shape[0]
    rows = np.concatenate(
        [np.arange(b * block, min((b + 1) * block, n)) for b in np.flatnonzero(flags)]
    )
    if not np.isfinite(q2[rows]).all() or (v2 is not None and not np.isfinite(v2[rows]).all()):
        raise _NonFinite("q or v holds NaN or inf")
    if (flags & 2).any():
        raise _NonUnit("a unit block of q is not normalised")
    rows = np.concatenate(
        [np.arange(b * block, min((b + 1) * block, n)) for b in np.flatnonzero(flags & 1)]
    )
    ref = reference_forward_kinematics(dm, q2[rows], None if v2 is None else v2[rows])
    node_dq[:, :, rows] = ref._node_dq
    if node_tw is not None:
        node_tw[:, :, rows] = ref._node_twist
    if frame_dq is not None:
        frame_dq[:, :, rows] = ref._frame_rows()
    if frame_tw is not None:
        frame_tw[:, :, rows] = ref._frame_twist_ref_rows("local")


def _normalised_units(dm, q2):
    """q2 with its unit blocks divided by their norms (what the kernel used); a copy."""
    q2 = q2.copy()
    for start, length, _, _ in dm.unit_blocks:
        block = q2[:, start : start + length]
        block /= np.sqrt(np.einsum("...i,...i->...", block, block))[:, None]
    return q2


def _batch_size(dm, q, v) -> int:
    """Number of batch elements of (q, v) after broadcasting (shapes only, no checks)."""
    sq = np.shape(q)[:-1]
    if v is None:
        return math.prod(sq)
    try:
        return math.prod(np.broadcast_shapes(sq, np.shape(v)[:-1]))
    except ValueError:
        return math.prod(sq)  # the checks will report it


def forward_kinematics(
    dm, q, v=None, *, frames: bool = False, non_unit: str = "warn", backend: str = "auto",
    out=None,
) -> KinematicsResult:
    """Placements (and with ``v`` LOCAL twists) of every joint, batched; compiled when asked.

    Args:
        dm: a :class:`~dualkin.bridge.model.DualModel`.
        q: configurations ``(*batch, nq)`` (Pinocchio's layout).
        v: velocities ``(*batch, nv)`` or None; batch shapes broadcast.
        frames: also compute every frame's placement (and LOCAL twist) in the kernel;
            otherwise they are derived on first access, as in the reference.
        non_unit: policy for non-unit quaternion / (cos, sin) blocks (see
            :meth:`DualModel.check_configuration`).
        backend: ``"auto"`` | ``"numba"`` | ``"numpy"`` (module docstring).
        out: the kernel's output arrays to write into (see :func:`run_kernel`,
            :func:`empty_outputs`; the chunked driver reuses one set), else fresh ones
            from the result pool; ignored by the numpy backend.

    Returns:
        a :class:`~dualkin.bridge.fk.KinematicsResult` (a :class:`FastKinematicsResult`
        from the kernel) — ``placements`` batch ``(*batch, njoints)`` == ``data.oMi``,
        ``twists`` == ``data.v``, ``frame_placements`` == ``data.oMf``.
    """
    if backend == "numba":  # (the batch size is only needed to decide "auto")
        if not numba_available():
            raise ImportError(_NUMBA_HINT)
    elif resolve_backend(backend, _batch_size(dm, q, v)) == "numpy":
        return reference_forward_kinematics(dm, q, v, non_unit=non_unit)
    q, v, q2, batch, arrays, normalise = kernel_arrays(dm, q, v, frames=frames,
                                                       non_unit=non_unit, out=out)
    # normalise: q's unit blocks were normalised inside the kernel only (the result's q is
    # normalised on demand)
    return FastKinematicsResult(dm, batch, q, v, *arrays[:2], q2, *arrays[2:],
                                normalise=normalise)


def kernel_arrays(dm, q, v=None, *, frames: bool = False, non_unit: str = "warn", out=None):
    """The kernel on checked inputs, without a result object: what
    :func:`forward_kinematics` runs (the chunked driver calls it per chunk).

    Returns ``(q, v, q2, batch, arrays, normalised_in_kernel)``: q and v checked and
    broadcast, ``q2`` the ``(n, nq)`` rows the kernel read, ``arrays`` the four output
    arrays of :func:`run_kernel`, and whether q's unit blocks were normalised only inside
    the kernel (q itself not: see :class:`FastKinematicsResult`). Raises as
    :func:`forward_kinematics` does (NaN/inf and wrong shapes or dtypes named; non-unit
    blocks warned about or rejected, by ``non_unit``).
    """
    # NaN/inf are found by the kernel's scan of its input (a separate pass here cost 10 %)
    q0, v0 = q, v
    q, v, q2, v2, batch, n = _prepare(dm, q, v, non_unit, finite=False)
    try:
        arrays = run_kernel(dm, q2, v2, frames=frames, out=out)
    except _NonFinite:
        dm.check_configuration(q, non_unit)  # raises, naming the entry
        if v is not None:
            dm.check_velocity(v)
        raise
    except _NonUnit:  # warn (or raise) as the reference does, then compute normalised q
        q, v, q2, v2, batch, n = _prepare(dm, q0, v0, non_unit)
        return q, v, q2, batch, run_kernel(dm, q2, v2, frames=frames, out=out), False
    return q, v, q2, batch, arrays, True


def warm_up() -> dict:
    """Compile (or load from numba's cache) every kernel; seconds spent, per kernel.

    The first call on a machine compiles; later processes load the cached machine code.
    Benchmarks call this first and report it, so that compile time never enters a timing.
    """
    fk = _kernel_module()
    out = {}
    t0 = time.perf_counter()
    _warm_fk(fk)
    out["fk_kernel"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    from ..._jit import spin_until_above  # the helper threads' wait (dualkin._parallel)

    spin_until_above(np.ones(1, dtype=np.int64), 0, 1)
    out["helper_spin"] = time.perf_counter() - t0
    return out


def _warm_fk(fk) -> None:
    """One tiny call of each compiled entry with the argument types used in production."""
    from ..model import JointKind

    nn, nf, nq, nv = 2, 1, 1, 1
    ints = np.zeros((nn, 6), dtype=np.int64)
    ints[1, 0] = JointKind.REVOLUTE
    ints[1, 4] = 1
    reals = np.zeros((nn, 56))
    reals[:, 0] = 1.0
    F = np.zeros((nf, 8))
    F[:, 0] = 1.0
    model = (ints, reals, np.full(nq, np.inf), np.zeros(nf, dtype=np.int64), F,
             np.zeros((0, 2), dtype=np.int64))
    outs = (np.empty((nn, 8, 1)), np.empty((nn, 6, 1)), np.empty((nf, 8, 1)),
            np.empty((nf, 6, 1)))
    flats, layout = _flatten_outputs(outs, (8, 6, 8, 6), (nn, nn, nf, nf), 1)
    opts = np.array([1, 1, 1, 0, 8], dtype=np.int64)
    block = np.empty(fk.CALL_SIZE, dtype=np.int64)
    fk.fill_block(block, np.zeros((0, 2), dtype=np.int64), opts, opts, *model, *flats, layout,
                  np.empty(1, dtype=np.int8), np.zeros(3, dtype=np.int64))
    q, v, scratch = np.zeros((1, nq)), np.zeros((1, nv)), fk.new_scratch(nq, nv, nn, nf)
    # the call with no helper (what the helpers run is compiled with serve)
    _shared_module().fk_call(block, q, v, scratch, _NO_SLOTS, False)


def compare_with_reference(dm, q, v=None, *, frames: bool = True) -> dict:
    """Largest scale-relative differences kernel vs numpy reference on the same inputs.

    For each output (``placements`` of every node, ``twists`` LOCAL, ``frames`` and
    ``frame_twists``): max over batch elements and objects of
    max|kernel − ref| / max(1, max|ref|) per object (one dual quaternion, one twist).
    """
    q, v, q2, v2, batch, n = _prepare(dm, q, v, "warn")
    ref = reference_forward_kinematics(dm, q2, v2)
    node_dq, node_tw, frame_dq, frame_tw = run_kernel(dm, q2, v2, frames=frames)

    def rel(a, b):
        if a.size == 0:
            return 0.0
        num = np.max(np.abs(a - b), axis=1)
        den = np.maximum(1.0, np.max(np.abs(b), axis=1))
        return float(np.max(num / den))

    out = {"placements": rel(node_dq, ref._node_dq)}
    if frames:
        out["frames"] = rel(frame_dq, ref._frame_rows())
    if v2 is not None:
        out["twists"] = rel(node_tw, ref._node_twist)
        if frames:
            out["frame_twists"] = rel(frame_tw, ref._frame_twist_ref_rows("local"))
    return out
