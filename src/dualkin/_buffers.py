"""Result buffers of the compiled kernels: 64-byte aligned, and a pool that reuses them.

numpy only (no numba, no pinocchio), shared by :mod:`dualkin.bridge.fast` (FK results) and
:mod:`dualkin.kinematics.fast` (tangent operators).

* :func:`aligned_empty` — an uninitialised float64 array whose first element sits on a
  :data:`STREAM_ALIGN`-byte boundary; with ``pad_last=True`` the last axis is padded to a
  multiple of 8 elements inside the buffer, so that every row starts on a boundary too.
  The kernels write such rows with non-temporal stores (``dualkin._jit.stream_store8``),
  one whole cache line at a time.
* :class:`BufferPool` — a fresh multi-megabyte array costs the OS a page fault and zeroing
  per 4 kB page (glibc maps each large allocation anew and unmaps it when freed), which at
  the kernels' speeds is as much as their own work: panda FK at N = 10⁴, 197 vs 91 ns per
  configuration; dcay of 10⁴ poses, 134 vs 38 ns per pose (measured). The pool keeps the
  buffers (uint8 owners) of the arrays it handed out, at most ``max_bytes`` in all, and
  reuses one only when its reference count shows that nothing refers to it any more
  (CPython: every numpy view, however derived, keeps the owner of its memory alive), so a
  result still in use is never overwritten. It also keeps the last array it made in each
  buffer and hands that same array out again for the same shape (building one cost
  ≈ 2 µs a call), once neither it nor its buffer is referred to from outside.
"""

from __future__ import annotations

import math
import sys
import threading

import numpy as np

__all__ = ["STREAM_ALIGN", "BufferPool", "address", "aligned_empty"]

#: byte alignment of the buffers (one cache line, one 512-bit vector)
STREAM_ALIGN = 64

_PAD = STREAM_ALIGN // 8  # float64 elements per line


def address(arr: np.ndarray) -> int:
    """The data pointer of ``arr`` (cheaper than ``arr.ctypes.data``)."""
    return arr.__array_interface__["data"][0]


def _padded(shape: tuple, pad_last: bool) -> tuple:
    if not pad_last:
        return shape
    return shape[:-1] + (-(-shape[-1] // _PAD) * _PAD,)


def _owner_bytes(shape: tuple, pad_last: bool) -> int:
    return 8 * math.prod(_padded(shape, pad_last)) + STREAM_ALIGN


def _view(owner: np.ndarray, shape: tuple, pad_last: bool, owner_address=None) -> tuple:
    """``(array, flat)``: the aligned float64 ``shape`` array inside the uint8 buffer
    ``owner``, and a 1-d view of all its elements and padding (C order, from its first).

    ``owner_address``: the owner's data pointer if known (reading it costs ≈ 3 µs).
    """
    padded = _padded(shape, pad_last)
    start = (-(address(owner) if owner_address is None else owner_address)) % STREAM_ALIGN
    full = np.ndarray(padded, dtype=np.float64, buffer=owner, offset=start)
    return (full[..., : shape[-1]] if padded != shape else full), full.reshape(-1)


def _check_shape(shape) -> tuple:
    shape = tuple(map(int, shape))
    if not shape or min(shape) < 0:
        raise ValueError(f"shape must be a non-empty tuple of sizes >= 0, got {shape!r}")
    return shape


_SIZED: dict = {}


def _sized(shape, pad_last: bool) -> tuple:
    """(checked shape, buffer bytes) for ``shape``, remembered for the shapes seen last."""
    try:
        return _SIZED[shape, pad_last]
    except (KeyError, TypeError):  # (TypeError: a list, say)
        pass
    checked = _check_shape(shape)
    out = (checked, _owner_bytes(checked, pad_last))
    if type(shape) is tuple:
        if len(_SIZED) > 256:
            _SIZED.clear()
        _SIZED[shape, pad_last] = out
    return out


#: references to an idle buffer while :meth:`BufferPool._idle` looks at it: the pool's
#: ``_items`` and ``_by_size``, the caller's local name, ``_idle``'s parameter and
#: ``sys.getrefcount``'s argument
_IDLE_REFS = 5


class BufferPool:
    """Buffers of dropped results, handed out again once nothing refers to them.

    ``min_bytes``: smaller arrays are not pooled. ``max_bytes``: the most the pool keeps
    (0 disables it). ``per_size``: the most buffers of one size it keeps track of, so that
    finding an idle one looks at a few (a caller that holds many results of one size gets
    untracked arrays beyond those). Thread-safe.
    """

    def __init__(self, max_bytes: int = 512 * 2**20, min_bytes: int = 0, per_size: int = 8):
        self.max_bytes = int(max_bytes)
        self.min_bytes = int(min_bytes)
        self.per_size = int(per_size)
        self._items: dict = {}  # id(owner) -> uint8 owner, least recently used first
        self._by_size: dict = {}  # nbytes -> [owners of that size], most recently used last
        self._addresses: dict = {}  # id(owner) -> its data pointer, for the owners in _items
        self._arrays: dict = {}  # id(owner) -> (shape, pad_last, the array last made in it)
        self._lock = threading.Lock()

    def _idle(self, owner) -> bool:
        """Whether the buffer ``owner`` is referred to by nothing but the pool (and its
        kept array). Called with ``owner`` a local name of the caller (one reference)."""
        made = self._arrays.get(id(owner))
        if made is None:
            return sys.getrefcount(owner) <= _IDLE_REFS
        # + the bases of the kept array and its flat view; each of those: the tuple and
        # the argument
        return (sys.getrefcount(owner) <= _IDLE_REFS + 2 and sys.getrefcount(made[2]) <= 2
                and sys.getrefcount(made[3]) <= 2)

    def _forget(self, owner) -> None:
        key = id(owner)
        self._items.pop(key, None)
        same = self._by_size.get(owner.nbytes)
        if same is not None:
            for k in range(len(same)):
                if same[k] is owner:
                    del same[k]
                    break
            if not same:
                del self._by_size[owner.nbytes]
        self._addresses.pop(key, None)
        self._arrays.pop(key, None)

    def _pooled(self, nbytes: int) -> bool:
        return 0 < self.max_bytes and self.min_bytes <= nbytes <= self.max_bytes

    def _take(self, nbytes: int) -> np.ndarray:
        """An idle tracked buffer of ``nbytes`` or a new one (tracked if it fits); locked."""
        same = self._by_size.get(nbytes)
        if same is None:
            same = self._by_size[nbytes] = []
        for k in range(len(same) - 1, -1, -1):  # most recently used first
            owner = same[k]
            if self._idle(owner):
                if k != len(same) - 1:
                    same.append(same.pop(k))
                key = id(owner)
                self._items[key] = self._items.pop(key)  # (now the most recently used)
                return owner
        new = np.empty(nbytes, dtype=np.uint8)
        if len(same) >= self.per_size:  # (all in use: not tracked)
            return new
        same.append(new)
        self._items[id(new)] = new
        self._addresses[id(new)] = address(new)
        self._trim(keep=new)
        return new

    def owner(self, nbytes: int) -> np.ndarray:
        """An idle uint8 buffer of ``nbytes`` bytes, or a new one (tracked if it fits)."""
        if not self._pooled(nbytes):
            return np.empty(nbytes, dtype=np.uint8)
        with self._lock:
            return self._take(nbytes)

    def empty(self, shape, pad_last: bool = True, *, flat: bool = False):
        """:func:`aligned_empty` from this pool (with ``flat``: ``(array, flat view)``).

        A pooled buffer's array is made once per shape and handed out again (the same
        object) each time the buffer is reused for that shape.
        """
        shape, nbytes = _sized(shape, pad_last)
        if not self._pooled(nbytes):
            made = _view(np.empty(nbytes, dtype=np.uint8), shape, pad_last)
            return made if flat else made[0]
        with self._lock:
            owner = self._take(nbytes)
            key = id(owner)
            made = self._arrays.get(key)
            if (made is None or made[0] != shape or made[1] != pad_last
                    or not made[2].flags.writeable):  # (a user may have locked it)
                address_ = self._addresses.get(key)
                made = (shape, pad_last) + _view(owner, shape, pad_last, address_)
                if address_ is not None:  # (still tracked: not beyond the budget or cap)
                    self._arrays[key] = made
            return (made[2], made[3]) if flat else made[2]

    def idle_bytes(self) -> int:
        """Bytes held by the pool that no array uses."""
        with self._lock:
            return sum(o.nbytes for o in self._items.values() if self._idle(o))

    def tracked(self) -> list:
        """The buffers the pool keeps track of, least recently used first (for tests)."""
        with self._lock:
            return list(self._items.values())

    def _trim(self, keep=None) -> None:
        """Drop idle buffers, least recently used first, until the budget holds."""
        total = sum(o.nbytes for o in self._items.values())
        if total <= self.max_bytes:
            return
        for key in list(self._items):
            if total <= self.max_bytes:
                break
            owner = self._items[key]
            if owner is not keep and self._idle(owner):
                total -= owner.nbytes
                self._forget(owner)
        if total > self.max_bytes and keep is not None:  # all in use: stop tracking the new one
            self._forget(keep)

    def set_max_bytes(self, max_bytes) -> None:
        """Change the budget; idle buffers beyond it are released at once."""
        if isinstance(max_bytes, bool) or not isinstance(max_bytes, (int, np.integer)) or max_bytes < 0:
            raise ValueError(f"max_bytes must be an int >= 0, got {max_bytes!r}")
        with self._lock:
            self.max_bytes = int(max_bytes)
            self._trim()


def aligned_empty(shape, *, pad_last: bool = True, pool: BufferPool | None = None,
                  flat: bool = False):
    """An uninitialised float64 array of ``shape`` starting on a 64-byte boundary.

    The last axis is contiguous. With ``pad_last`` every other stride is a multiple of 64
    bytes too (the last axis is padded to a multiple of 8 elements in the buffer), so the
    array is C-contiguous only when ``shape[-1]`` is a multiple of 8; without, the array is
    C-contiguous. ``pool``: take the buffer from it. ``flat``: return ``(array, flat)``,
    flat a 1-d view of the array's elements and padding in C order from its first element
    (what the kernels index by the array's strides).
    """
    if pool is not None:
        return pool.empty(shape, pad_last, flat=flat)  # (checks the shape)
    shape = _check_shape(shape)
    made = _view(np.empty(_owner_bytes(shape, pad_last), dtype=np.uint8), shape, pad_last)
    return made if flat else made[0]
