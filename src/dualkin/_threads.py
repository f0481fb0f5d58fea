"""Ordinary parallelism for the compiled kernels: a thread pool over GIL-free block kernels.

A batched kernel is a numba function ``kernel(b0, b1, *args)`` compiled with ``nogil=True``
that processes blocks ``b0 … b1 − 1`` of its batch. :func:`run_blocks` cuts the blocks into
one contiguous range per thread, hands all ranges but the first to a
:class:`concurrent.futures.ThreadPoolExecutor` and runs the first on the calling thread,
then waits for the others. Nothing here spins: idle pool threads block on the executor's
queue, and :func:`set_threads` shuts the pool down (``set_threads(None)`` returns to the
default and leaves no thread behind until the next parallel call).

Why not numba's ``prange``: its default threading layers either abort when two Python
threads call a parallel kernel at once (workqueue) or keep their workers spinning after a
call (OpenMP); a pool of ordinary threads has neither problem, is safe to call from several
Python threads, and is reset in a forked child (:func:`os.register_at_fork`), whose copy of
the pool has no threads. ``docs/performance.md`` records what the threads buy.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

__all__ = ["default_threads", "run_blocks", "set_threads", "threads"]

_lock = threading.Lock()
_pool: ThreadPoolExecutor | None = None
_pool_size = 0
_nthreads: int | None = None


def default_threads() -> int:
    """The CPUs this process may run on (``os.sched_getaffinity``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def threads() -> int:
    """Threads a large batched call uses: :func:`set_threads`'s value or the default."""
    return _nthreads if _nthreads is not None else default_threads()


def set_threads(n: int | None) -> None:
    """Use ``n`` threads (an int ≥ 1) for large batched calls, or the default (``None``).

    The pool of helper threads is shut down; the next parallel call starts the number it
    needs.
    """
    global _nthreads
    if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
        raise ValueError(f"set_threads(n): n must be an int >= 1 or None, got {n!r}")
    with _lock:
        _nthreads = n
        _shutdown()


def _shutdown() -> None:
    global _pool, _pool_size
    if _pool is not None:
        _pool.shutdown(wait=True)
    _pool, _pool_size = None, 0


def _executor(helpers: int) -> ThreadPoolExecutor:
    global _pool, _pool_size
    with _lock:
        if _pool is None or _pool_size < helpers:
            _shutdown()
            _pool = ThreadPoolExecutor(helpers, thread_name_prefix="dualkin")
            _pool_size = helpers
        return _pool


def _forget_pool_in_child() -> None:
    # the child of a fork has the pool object but none of its threads
    global _pool, _pool_size, _lock
    _pool, _pool_size = None, 0
    _lock = threading.Lock()


os.register_at_fork(after_in_child=_forget_pool_in_child)


def run_blocks(kernel, nblocks: int, *args, nthreads: int | None = None,
               min_blocks: int = 1, per_thread=None) -> list:
    """Run ``kernel(b0, b1, *args)`` over blocks ``0 … nblocks − 1`` on up to ``nthreads``.

    The blocks are cut into contiguous pieces of at least ``min_blocks`` blocks, a few per
    thread, that the calling thread and the pool's threads take in turn: the caller starts
    at once and a helper that the OS wakes late only takes what is left (pieces no helper
    has started when the caller runs out are cancelled, so the call never waits for a
    thread to wake up). With one piece the call runs on the calling thread alone. Returns
    the kernel's return values, one per piece; exceptions raised by a piece are re-raised.

    ``per_thread(k)``, if given, returns a tuple of arguments appended to ``args`` for the
    k-th thread of the call (k = 0 the caller), e.g. a scratch array of its own.
    """
    nt = threads() if nthreads is None else int(nthreads)
    pieces = max(1, min(_PIECES_PER_THREAD * nt, nblocks // max(1, min_blocks)))
    if nt == 1 or pieces == 1:
        return [kernel(0, nblocks, *args, *(per_thread(0) if per_thread else ()))]
    bounds = [nblocks * k // pieces for k in range(pieces + 1)]
    claim = iter(range(pieces)).__next__  # (taken under the GIL: one piece per call)
    results = [None] * pieces

    def work(w):
        mine = args + (per_thread(w) if per_thread else ())
        for k in iter(next_piece, None):
            results[k] = kernel(bounds[k], bounds[k + 1], *mine)

    def next_piece():
        try:
            return claim()
        except StopIteration:
            return None

    pool = _executor(nt - 1)
    helpers = [pool.submit(work, w) for w in range(1, min(nt, pieces))]
    try:
        work(0)
    finally:
        for f in helpers:
            if not f.cancel():
                f.result()
    return results


#: pieces per thread in :func:`run_blocks` (a late thread then costs at most a piece)
_PIECES_PER_THREAD = 4
