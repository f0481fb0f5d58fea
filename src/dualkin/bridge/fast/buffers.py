"""The FK kernel's output arrays: cache-line aligned rows and the result-array pool.

The kernel writes each result row with non-temporal stores (``stream_store8`` in
:mod:`dualkin._jit`) when every output array is *streamable*: its data pointer and its first
two strides are multiples of :data:`STREAM_ALIGN` (64) bytes and the batch axis is
contiguous. :func:`aligned_empty` (:mod:`dualkin._buffers`) makes such arrays — the batch
axis padded to a multiple of 8 elements inside the buffer, the array itself of exactly the
shape asked for — and :func:`empty_outputs` the four arrays of one kernel call. Arrays of
any other layout still work: the kernel then uses ordinary stores.

Why stream: every joint's placement is 64 B per configuration, and the output is most of
the kernel's memory traffic. An ordinary store to a line that is not in cache first reads
the line; a streamed line is written without being read. Measured here (panda, 640 B per
configuration): ordinary stores 20 GB/s per core at N = 10⁴ falling to 7 GB/s at N = 10⁶
(both cores: 12 GB/s), streamed ≈ 20 GB/s per core at every N (both cores: 33–43 GB/s).

:data:`POOL` keeps the buffers of results that were dropped (:class:`dualkin._buffers.
BufferPool`), so that a new call does not pay the OS for mapping and zeroing fresh pages;
:func:`set_pool_bytes` sets its budget.
"""

from __future__ import annotations

import numpy as np

from ..._buffers import STREAM_ALIGN, BufferPool, address, aligned_empty

__all__ = [
    "POOL",
    "STREAM_ALIGN",
    "BufferPool",
    "Outputs",
    "aligned_empty",
    "empty_outputs",
    "set_pool_bytes",
    "streamable",
]

#: the pool of FK result buffers. Large ones: malloc maps each anew, and the OS faults and
#: zeroes every page. Small ones too: making an aligned array in a new buffer cost 8 µs
#: (ur5, N = 8), handing out the pooled one again 1–2 µs, and the kernel's call record for
#: those same arrays is then reused (:func:`dualkin.bridge.fast.run_kernel`)
POOL = BufferPool(max_bytes=512 * 2**20, min_bytes=0)


def streamable(arr) -> bool:
    """Whether the kernel may write ``arr`` (3-d, float64) with aligned streamed lines."""
    return (
        arr is not None
        and arr.ndim == 3
        and arr.dtype == np.float64
        and arr.strides[2] == 8
        and address(arr) % STREAM_ALIGN == 0
        and arr.strides[0] % STREAM_ALIGN == 0
        and arr.strides[1] % STREAM_ALIGN == 0
    )


def set_pool_bytes(max_bytes: int) -> None:
    """Memory the result-array pool may keep (default 512 MB; 0 turns it off).

    Buffers beyond the new budget that no result uses any more are released at once.
    """
    POOL.set_max_bytes(max_bytes)


class Outputs(tuple):
    """The tuple :func:`empty_outputs` returns: four arrays (or None), with ``flats``, a
    1-d view of each array's buffer from its first element (what the kernel indexes by the
    array's strides), or None for a tuple made otherwise.
    """

    def __new__(cls, arrays, flats=None):
        obj = super().__new__(cls, arrays)
        obj.flats = flats
        return obj

    def trimmed(self, m: int) -> Outputs:
        """The first m configurations of each array (views), for a shorter last chunk."""
        a0, a1, a2, a3 = self
        return Outputs((a0[..., :m], None if a1 is None else a1[..., :m],
                        None if a2 is None else a2[..., :m], None if a3 is None else a3[..., :m]),
                       self.flats)


def empty_outputs(dm, n: int, *, velocities: bool = False, frames: bool = False,
                  pool: bool = False) -> Outputs:
    """The four output arrays of one kernel call on ``n`` configurations (streamable).

    ``(node_dq (n_nodes, 8, n), node_tw (n_nodes, 6, n) | None, frame_dq (nframes, 8, n) |
    None, frame_tw (nframes, 6, n) | None)`` (an :class:`Outputs`) — the ``out`` argument
    of :func:`dualkin.bridge.fast.run_kernel`. ``pool=True`` takes them from :data:`POOL`.
    """
    src = POOL if pool else None
    nn, nf = dm.n_nodes, dm.nframes
    a0, f0 = aligned_empty((nn, 8, n), pool=src, flat=True)
    a1 = f1 = a2 = f2 = a3 = f3 = None
    if velocities:
        a1, f1 = aligned_empty((nn, 6, n), pool=src, flat=True)
    if frames:
        a2, f2 = aligned_empty((nf, 8, n), pool=src, flat=True)
        if velocities:
            a3, f3 = aligned_empty((nf, 6, n), pool=src, flat=True)
    return Outputs((a0, a1, a2, a3), (f0, f1, f2, f3))
