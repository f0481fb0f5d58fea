"""Work sharing between the calling thread and persistent helper threads (numba ``nogil``).

Why not ``prange``: on this 2-core machine a numba parallel region cost 45–90 µs to start
(workqueue layer, even with one thread) and OpenMP's spinning workers made a 2-thread
kernel 5–10× slower than one thread whenever another process held a core (both measured
under the load of a shared machine; benchmarks/README.md). Here the calling thread starts
on the blocks at once and each helper joins when the OS schedules it, taking blocks from
the same atomic counter (``fk_blocks``): a late helper costs nothing but its share of the
work, and a call never waits for a thread to wake up unless that thread holds a block.

This is plain :mod:`threading` with a queue per helper; the compiled function must release
the GIL (``nogil=True``) and claim work from the ``sync`` counter it is given.
"""

from __future__ import annotations

import os
import queue
import threading

__all__ = ["default_threads", "run_shared", "set_threads", "threads"]

_lock = threading.Lock()
_helpers: list[tuple] = []  # (job queue, doorbell) per helper thread
_nthreads: int | None = None


def default_threads() -> int:
    """Threads used when none is set: the CPUs this process may run on (2 here)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


_DEFAULT = default_threads()


def threads() -> int:
    """Number of threads (the caller plus helpers) the kernels use."""
    return _nthreads if _nthreads is not None else _DEFAULT


def set_threads(n: int | None) -> None:
    """Use n threads (the caller included) from now on; None restores the default."""
    global _nthreads
    if n is not None and (not isinstance(n, int) or n < 1):
        raise ValueError(f"threads must be a positive int or None, got {n!r}")
    _nthreads = n


#: after a job, a helper spins this many rounds (≈ 25 ns each here: ≈ 0.5 ms) for the next
#: one before it sleeps on its queue: back-to-back calls (a loop over chunks, a benchmark,
#: an interleaved single-thread call) then find it awake, where a sleeping thread took
#: 50–100 µs to join — a whole call at N = 10³
SPIN_ROUNDS = 20000


def _worker(jobs: queue.Queue, doorbell) -> None:
    served = 0
    spin = None
    while True:
        job = jobs.get()
        served += 1
        try:
            job[0](*job[1])
        except Exception:  # noqa: BLE001 - the caller computes every block it can claim
            pass
        # drop the job's arguments now, not when the next job arrives: they hold the
        # call's output arrays, which the result pool may reuse only once nothing does
        del job
        if spin is None:
            try:
                from ._jit import spin_until_above as spin
            except ImportError:  # pragma: no cover - numba missing: no compiled jobs either
                spin = False
        if spin and SPIN_ROUNDS > 0:
            spin(doorbell, served, SPIN_ROUNDS)


def _ensure(nhelpers: int) -> list:
    """The first ``nhelpers`` helpers as (job queue, doorbell) pairs, started on demand."""
    import numpy as np

    with _lock:
        while len(_helpers) < nhelpers:
            jobs: queue.Queue = queue.Queue()
            doorbell = np.zeros(1, dtype=np.int64)  # jobs put so far (read by the spinner)
            threading.Thread(target=_worker, args=(jobs, doorbell), daemon=True,
                             name="dualkin-kernel").start()
            _helpers.append((jobs, doorbell))
        return _helpers[:nhelpers]


def _reset_after_fork() -> None:  # threads do not survive fork()
    global _helpers, _lock
    _helpers = []
    _lock = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_reset_after_fork)


def run_shared(fn, helper_args, caller_args: tuple, nthreads: int | None = None) -> None:
    """Run ``fn(*helper_args)`` on the helpers and ``fn(*caller_args)`` here.

    ``helper_args`` is one tuple for every helper, or a list of one tuple per helper (e.g.
    each with its own scratch array). The tuples differ from the caller's in the "wait
    until every block is done" flag: ``fn`` must share its work through a counter in the
    arguments and, for the caller, return only when all of it is finished.
    """
    n = threads() if nthreads is None else nthreads
    helpers = _ensure(n - 1) if n > 1 else []
    for k, (jobs, doorbell) in enumerate(helpers):
        jobs.put((fn, helper_args[k] if isinstance(helper_args, list) else helper_args))
        doorbell[0] += 1
    fn(*caller_args)
