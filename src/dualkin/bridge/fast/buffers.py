"""The kernel's output arrays: cache-line aligned allocation and the result-array pool.

The kernel writes each result row with non-temporal stores (``stream_store8`` in
:mod:`dualkin._jit`) when every output array is *streamable*: its data pointer and its first
two strides are multiples of :data:`~dualkin._jit.STREAM_ALIGN` (64) bytes and the batch
axis is contiguous. :func:`aligned_empty` makes such arrays — the batch axis padded to a
multiple of 8 elements inside the buffer, the array itself of exactly the shape asked for
— and :func:`empty_outputs` the four arrays of one kernel call. Arrays of any other layout
still work: the kernel then uses ordinary stores.

Why stream: every joint's placement is 64 B per configuration, and the output is most of
the kernel's memory traffic. An ordinary store to a line that is not in cache first reads
the line; a streamed line is written without being read. Measured here (panda, 640 B per
configuration): ordinary stores 20 GB/s per core at N = 10⁴ falling to 7 GB/s at N = 10⁶
(both cores: 12 GB/s), streamed ≈ 20 GB/s per core at every N (both cores: 33–43 GB/s).

The pool (:class:`BufferPool`, :func:`set_pool_bytes`) keeps the buffers of results that
were dropped, so that a new call does not pay the OS for mapping and zeroing fresh pages.
"""

from __future__ import annotations

import math
import sys

import numpy as np

__all__ = [
    "STREAM_ALIGN",
    "BufferPool",
    "aligned_empty",
    "empty_outputs",
    "set_pool_bytes",
    "streamable",
]

#: byte alignment of streamed rows (one cache line; the same value as dualkin._jit's,
#: repeated here so that this module does not import numba)
STREAM_ALIGN = 64

_PAD = STREAM_ALIGN // 8  # float64 elements per aligned line


def _padded(shape: tuple) -> tuple:
    return shape[:-1] + (-(-shape[-1] // _PAD) * _PAD,)


def _address(arr: np.ndarray) -> int:
    return arr.__array_interface__["data"][0]


def _view(owner: np.ndarray, shape: tuple) -> np.ndarray:
    """The aligned float64 ``shape`` array inside the uint8 buffer ``owner``."""
    padded = _padded(shape)
    start = (-_address(owner)) % STREAM_ALIGN
    full = np.ndarray(padded, dtype=np.float64, buffer=owner, offset=start)
    return full[..., : shape[-1]] if padded != shape else full


def _owner(shape: tuple) -> np.ndarray:
    return np.empty(8 * math.prod(_padded(shape)) + STREAM_ALIGN, dtype=np.uint8)


def aligned_empty(shape) -> np.ndarray:
    """An uninitialised float64 array of ``shape`` whose rows start on 64-byte boundaries.

    The last axis is contiguous; every other stride is a multiple of 64 bytes (the last
    axis is padded to a multiple of 8 elements in the underlying buffer), so the array is
    :func:`streamable` and C-contiguous only when ``shape[-1]`` is a multiple of 8.
    """
    shape = tuple(int(x) for x in shape)
    if not shape or min(shape) < 0:
        raise ValueError(f"shape must be a non-empty tuple of sizes >= 0, got {shape!r}")
    return _view(_owner(shape), shape)


def streamable(arr) -> bool:
    """Whether the kernel may write ``arr`` (3-d, float64) with aligned streamed lines."""
    return (
        arr is not None
        and arr.ndim == 3
        and arr.dtype == np.float64
        and arr.strides[2] == 8
        and _address(arr) % STREAM_ALIGN == 0
        and arr.strides[0] % STREAM_ALIGN == 0
        and arr.strides[1] % STREAM_ALIGN == 0
    )


class BufferPool:
    """Buffers of the last results, handed out again once nothing refers to them.

    A fresh multi-megabyte array costs the OS a page fault and zeroing per 4 kB page,
    which at these speeds is as much as the kernel's own work (panda, N = 10⁴: 197 vs
    91 ns per configuration, benchmarks/README.md); glibc maps each such allocation anew.
    The pool keeps references to the buffers (uint8 owners) of the arrays it handed out,
    at most ``max_bytes`` in all, and reuses one only when its reference count shows that
    no array refers to it any more (CPython: every numpy view, however derived, keeps the
    owner of its memory alive), so a result the caller still has is never overwritten.
    ``max_bytes = 0`` disables it.
    """

    def __init__(self, max_bytes: int = 512 * 2**20):
        self.max_bytes = int(max_bytes)
        self._items: list = []  # (shape, owner), most recently used last

    def empty(self, shape) -> np.ndarray:
        """An :func:`aligned_empty` array of ``shape``, reusing an idle buffer if one fits."""
        shape = tuple(int(x) for x in shape)
        nbytes = 8 * math.prod(_padded(shape))
        if self.max_bytes <= 0 or nbytes < 2**20 or nbytes > self.max_bytes:
            return aligned_empty(shape)
        items = self._items
        for k in range(len(items)):  # (not enumerate: its reused tuple holds a reference)
            if items[k][0] == shape and self._idle(k):
                items.append(items.pop(k))
                return _view(items[-1][1], shape)
        owner = _owner(shape)
        items.append((shape, owner))
        self._trim(keep=owner)
        return _view(owner, shape)

    def _idle(self, k: int) -> bool:
        """Whether the k-th buffer is referred to by nothing but the pool."""
        # 2 = the pool's (shape, owner) tuple and getrefcount's own argument
        return sys.getrefcount(self._items[k][1]) <= 2

    def idle_bytes(self) -> int:
        """Bytes held by the pool that no array uses."""
        return sum(self._items[k][1].nbytes for k in range(len(self._items)) if self._idle(k))

    def _trim(self, keep=None) -> None:
        """Drop idle buffers, least recently used first, until the budget holds."""
        total = sum(o.nbytes for _, o in self._items)
        k = 0
        while total > self.max_bytes and k < len(self._items):
            if self._items[k][1] is not keep and self._idle(k):
                total -= self._items[k][1].nbytes
                del self._items[k]
            else:
                k += 1
        if total > self.max_bytes and keep is not None:  # all in use: stop tracking the new one
            self._items = [it for it in self._items if it[1] is not keep]

    def set_max_bytes(self, max_bytes: int) -> None:
        self.max_bytes = int(max_bytes)
        self._trim()


POOL = BufferPool()


def set_pool_bytes(max_bytes: int) -> None:
    """Memory the result-array pool may keep (default 512 MB; 0 turns it off).

    Buffers beyond the new budget that no result uses any more are released at once.
    """
    if not isinstance(max_bytes, (int, np.integer)) or max_bytes < 0:
        raise ValueError(f"max_bytes must be an int >= 0, got {max_bytes!r}")
    POOL.set_max_bytes(max_bytes)


def empty_outputs(dm, n: int, *, velocities: bool = False, frames: bool = False,
                  pool: bool = False) -> tuple:
    """The four output arrays of one kernel call on ``n`` configurations (streamable).

    ``(node_dq (n_nodes, 8, n), node_tw (n_nodes, 6, n) | None, frame_dq (nframes, 8, n) |
    None, frame_tw (nframes, 6, n) | None)`` — the ``out`` argument of
    :func:`dualkin.bridge.fast.run_kernel`. ``pool=True`` takes them from the result pool.
    """
    make = POOL.empty if pool else aligned_empty
    nn, nf = dm.n_nodes, dm.nframes
    return (
        make((nn, 8, n)),
        make((nn, 6, n)) if velocities else None,
        make((nf, 8, n)) if frames else None,
        make((nf, 6, n)) if (frames and velocities) else None,
    )
