"""The kinematics engine: one entry point, two backends, ordinary threads.

:func:`forward_kinematics` (also ``DualModel.forward_kinematics``) checks its inputs, picks
the backend and fills the node buffers of a :class:`~dualkin.bridge.data.DualData` (the
caller's, or fresh ones the result owns):

* ``"numba"``: the compiled kernels of :mod:`dualkin.bridge.kernels`, on one thread for small
  batches and on :func:`dualkin._threads.threads` threads from :data:`PARALLEL_MIN`
  configurations on. The kernels scan q and v for NaN/inf and normalise the unit blocks of
  q themselves; only when they flag something do the numpy checks run, to raise (or warn)
  with the message that names the joint. A small call therefore costs little more than
  numba's dispatch.
* ``"numpy"``: the reference (:mod:`dualkin.bridge.reference`), the readable judge.
* ``"auto"``: numba when it can be imported (it is a dependency; where it cannot, a
  one-time warning names the cost), else numpy.

The other batched entry points — frames, Jacobians, Cayley coordinates of results — are
methods of the result (:mod:`dualkin.bridge.result`) and run on the result's backend.
"""

from __future__ import annotations

import contextlib
import math

import numpy as np

from .. import _compiled, _threads
from .data import BLOCK, empty_node_buffers
from .result import KinematicsResult

__all__ = ["BACKENDS", "PARALLEL_MIN", "forward_kinematics", "kernels", "resolve_backend",
           "run"]

#: accepted ``backend`` values
BACKENDS = ("auto", "numba", "numpy")

#: from this many configurations on a call shares its blocks between threads (measured in
#: benchmarks/README.md: below it, handing blocks to a second thread costs more than it saves)
PARALLEL_MIN = 4096

_KERNELS = None
_F64 = np.dtype(np.float64)


def kernels():
    """The kernel module (imported, and with it numba, on first use)."""
    global _KERNELS
    if _KERNELS is None:
        try:
            from . import kernels as module
        except ImportError as exc:  # pragma: no cover - numba missing or broken
            raise ImportError(f"the numba backend needs numba: pip install numba ({exc})") \
                from None
        _KERNELS = module
    return _KERNELS


def resolve_backend(backend) -> str:
    """'numba' or 'numpy' for a ``backend`` argument (see the module docstring)."""
    if backend == "numpy" or backend == "numba":
        if backend == "numba" and not _compiled.numba_available():
            raise ImportError("backend='numba' needs numba: pip install numba")
        return backend
    if backend == "auto" or backend is None:
        if _compiled.numba_available():
            return "numba"
        _compiled.warn_numpy_fallback("dualkin.bridge")
        return "numpy"
    raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")


_FIRST = set()


def run(kernel, n: int, *args, per_thread=None) -> list:
    """Run a block kernel over n configurations: on the calling thread alone below
    :data:`PARALLEL_MIN`, else shared by :func:`dualkin._threads.run_blocks` (``per_thread``
    as there). Returns the kernel's return values, one per piece."""
    nblocks = -(-n // BLOCK)
    first = id(kernel) not in _FIRST  # the first call in a process compiles or loads the cache
    with _compiled.compiling("the kinematics kernels") if first else contextlib.nullcontext():
        out = _threads.run_blocks(kernel, nblocks, *args, per_thread=per_thread,
                                  nthreads=1 if first or n < PARALLEL_MIN else None)
    _FIRST.add(id(kernel))
    return out


def _packed(dm):
    """``(FK kernel, ints, reals, units, unit tolerance)`` of a model, made once, kept on it."""
    packed = dm.__dict__.get("_packed")
    if packed is None:
        from .joints import UNIT_BLOCK_TOLERANCE

        ints, reals = kernels().pack(dm)
        units = np.array([(s, n) for s, n, _, _ in dm.unit_blocks], dtype=np.int64)
        packed = dm.__dict__["_packed"] = (kernels().fk_blocks, ints, reals,
                                           units.reshape(-1, 2), UNIT_BLOCK_TOLERANCE)
    return packed


def _rows(x, size: int):
    """x as a C-contiguous float64 ``(n, size)`` array when that needs no conversion, else None."""
    if x.__class__ is np.ndarray and x.dtype is _F64 and x.ndim and x.shape[-1] == size \
            and x.flags.c_contiguous:
        return x if x.ndim == 2 else x.reshape(-1, size)
    return None


_NO_V = np.zeros((0, 0))


def forward_kinematics(dm, q, v=None, *, data=None, backend="auto", non_unit="warn"):
    """See :meth:`dualkin.bridge.DualModel.forward_kinematics`."""
    be = "numba" if backend == "auto" and _compiled._FOUND else resolve_backend(backend)
    if non_unit != "warn" and non_unit != "raise":
        raise ValueError(f"non_unit must be 'warn' or 'raise', got {non_unit!r}")
    q2 = _rows(q, dm.nq)
    v2 = None if v is None else _rows(v, dm.nv)
    if q2 is not None and be == "numba" and (v is None or (v2 is not None
                                                           and v.shape[:-1] == q.shape[:-1])):
        batch = q.shape[:-1]  # the common case: nothing to convert, the kernel checks the rest
    else:
        qc = dm.check_configuration(q, non_unit)  # (an input that needs converting)
        vc = None if v is None else dm.check_velocity(v)
        qc, vc, batch = dm.broadcast_batches(qc, vc)
        n = math.prod(batch)
        q2 = np.ascontiguousarray(qc.reshape(n, dm.nq))
        v2 = None if vc is None else np.ascontiguousarray(vc.reshape(n, dm.nv))
    n = q2.shape[0]
    with_v = v2 is not None
    if data is None:
        node_dq, node_tw = empty_node_buffers(dm.n_nodes, n, with_v)
        flags = np.zeros(-(-n // BLOCK), dtype=np.int8)
        scratches = []  # (one per thread of this call)
    else:
        data.check(dm, n, with_v)
        node_dq, node_tw, flags = data.node_placements, data.node_twists, data.flags
        scratches = data._scratches  # (one per thread, kept: a scratch is never shared)
    if be == "numpy":
        dq, tw = _reference(dm, q2, v2)
        node_dq[1:, :, :n] = dq[1:]
        if with_v:
            node_tw[1:, :, :n] = tw[1:]
    elif n:
        fk, ints, reals, units, tol = _packed(dm)
        args = (q2, v2 if with_v else _NO_V, ints, reals, units, tol, node_dq,
                node_tw if with_v else node_dq, flags)

        def scratch(k):
            while len(scratches) <= k:
                scratches.append(kernels().new_scratch(dm.n_nodes, dm.nq, dm.nv))
            return (scratches[k],)

        if n < PARALLEL_MIN and id(fk) in _FIRST and scratches:  # (small: just the kernel)
            seen = fk(0, -(-n // BLOCK), *args, scratches[0])
        else:
            seen = max(run(fk, n, *args, per_thread=scratch))
        if seen:
            _report(dm, q2, v2, batch, non_unit, flags, node_dq, node_tw)
    return KinematicsResult(dm, batch, q2, v2, node_dq, node_tw if with_v else None, be)


def _reference(dm, q2, v2):
    from . import reference

    return reference.forward_kinematics(dm, q2, v2)


def _report(dm, q2, v2, batch, non_unit, flags, node_dq, node_tw) -> None:
    """What the kernel flagged: raise or warn with the numpy checks' messages (indices in the
    caller's batch shape); recompute the blocks whose angles lie beyond the kernel's trusted
    sincos range with the reference."""
    nb = -(-q2.shape[0] // BLOCK)
    f = np.bitwise_or.reduce(flags[:nb])
    if f & 3:  # NaN/inf raise; a non-unit block warns (the kernel has normalised) or raises
        dm.check_configuration(q2.reshape(batch + (dm.nq,)), non_unit)
        if v2 is not None:
            dm.check_velocity(v2.reshape(batch + (dm.nv,)))
    if f & 4:
        rows = np.flatnonzero(np.repeat(flags[:nb] & 4, BLOCK)[: q2.shape[0]])
        qc = dm.check_configuration(q2[rows], "warn") if dm.unit_blocks else q2[rows]
        dq, tw = _reference(dm, qc, None if v2 is None else v2[rows])
        node_dq[1:, :, rows] = dq[1:]
        if v2 is not None:
            node_tw[1:, :, rows] = tw[1:]

