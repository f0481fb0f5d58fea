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

Between jobs a helper spins for a while without the GIL in its *job slot* (an int64 array,
layout ``SLOT_*`` below). A compiled caller can hand it a job there directly — without
Python, the GIL or numba's argument unboxing on the helper's side, which made a helper
join 25–50 µs late: :func:`acquire_slots` gives the slots' addresses (and wakes helpers
that sleep); the compiled side (``dualkin.bridge.fast._fk.fk_call`` and ``serve``,
registered with :func:`set_native_server`) publishes, runs and withdraws the job.
"""

from __future__ import annotations

import os
import queue
import threading

__all__ = [
    "SLOT_SIZE",
    "acquire_slots",
    "default_threads",
    "release_slots",
    "run_shared",
    "set_native_server",
    "set_threads",
    "threads",
]

#: a helper's job slot (int64): sequence numbers of the last job posted, accepted (by the
#: helper, or withdrawn by the caller) and finished; 1 while the helper spins on the slot;
#: Python jobs announced so far; from SLOT_ARGS the posted job's arguments
SLOT_POSTED, SLOT_ACCEPTED, SLOT_FINISHED, SLOT_STATE, SLOT_PYJOBS = 0, 1, 2, 3, 4
SLOT_ARGS = 8
SLOT_SIZE = 64

_lock = threading.Lock()
_slots_lock = threading.Lock()  # one compiled caller at a time uses the slots
_helpers: list[tuple] = []  # (job queue, slot) per helper thread
_slot_addresses = None  # int64 addresses of the helpers' slots
_native_server = None
_nthreads: int | None = None
_acquired: dict = {}  # nhelpers -> (those helpers, their slots' addresses), for acquire_slots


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


def _spin_rounds_from_env(default: int) -> int:
    text = os.environ.get("DUALKIN_SPIN_ROUNDS", "").strip()
    if not text:
        return default
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise ValueError(f"DUALKIN_SPIN_ROUNDS must be an int >= 0, got {text!r}")
    return value


#: after a job, a helper spins this many rounds (≈ 40 ns each here: 6 ms) for the next
#: one before it sleeps on its queue, so that calls a few milliseconds apart find it awake
#: (a loop over chunks, a benchmark interleaving a Pinocchio loop of 10³ calls). A
#: sleeping thread took 50–100 µs to join — a whole call at N = 10³: after such a loop, a
#: panda call on 10³ configurations took a median 188–218 µs with 0.7 ms of spin, 86–109
#: µs with 6 ms (measured). GNU OpenMP's default is similar (GOMP_SPINCOUNT, 300 000
#: spins). The environment variable ``DUALKIN_SPIN_ROUNDS`` sets it (0: sleep at once, for
#: a machine whose cores are all busy with other work).
SPIN_ROUNDS = _spin_rounds_from_env(150_000)


def set_native_server(server) -> None:
    """Make helpers wait in ``server(slot, seen, python_jobs, max_spins) -> seen``.

    The compiled wait that also runs jobs posted in the slot
    (``dualkin.bridge.fast._fk.serve``); it must return once
    ``slot[SLOT_PYJOBS] > python_jobs`` or after ``max_spins`` idle rounds. None restores
    the plain spin.
    """
    global _native_server
    _native_server = server


def _worker(jobs: queue.Queue, slot) -> None:
    served = 0
    seen = 0
    plain_spin = None
    while True:
        server = _native_server
        if SPIN_ROUNDS > 0:
            slot[SLOT_STATE] = 1
            if server is not None:
                seen = server(slot, seen, served, SPIN_ROUNDS)
            else:
                if plain_spin is None:
                    try:
                        from ._jit import spin_until_above as plain_spin
                    except ImportError:  # pragma: no cover - numba missing: no compiled jobs
                        plain_spin = False
                if plain_spin:
                    plain_spin(slot[SLOT_PYJOBS : SLOT_PYJOBS + 1], served, SPIN_ROUNDS)
            slot[SLOT_STATE] = 0
        job = jobs.get()
        if job is None:  # woken for a job in the slot
            continue
        served += 1
        try:
            job[0](*job[1])
        except Exception:  # noqa: BLE001 - the caller computes every block it can claim
            pass
        # drop the job's arguments now, not when the next job arrives: they hold the
        # call's output arrays, which the result pool may reuse only once nothing does
        del job


def _ensure(nhelpers: int) -> list:
    """The first ``nhelpers`` helpers as (job queue, slot) pairs, started on demand."""
    import numpy as np

    global _slot_addresses
    with _lock:
        while len(_helpers) < nhelpers:
            jobs: queue.Queue = queue.Queue()
            slot = np.zeros(SLOT_SIZE, dtype=np.int64)
            threading.Thread(target=_worker, args=(jobs, slot), daemon=True,
                             name="dualkin-kernel").start()
            _helpers.append((jobs, slot))
            _slot_addresses = np.array(
                [s.__array_interface__["data"][0] for _, s in _helpers], dtype=np.int64)
        return _helpers[:nhelpers]


def acquire_slots(nhelpers: int):
    """Addresses (int64 array) of the first ``nhelpers`` helpers' slots, or None.

    None when another thread holds them (its call is running: use :func:`run_shared` or
    run alone). Helpers that sleep are woken. Call :func:`release_slots` after the call.
    """
    if not _slots_lock.acquire(blocking=False):
        return None
    try:
        kept = _acquired.get(nhelpers)
        if kept is None:
            helpers = _ensure(nhelpers)
            kept = _acquired[nhelpers] = (helpers, _slot_addresses[:nhelpers])
        for jobs, slot in kept[0]:
            if slot[SLOT_STATE] == 0 and jobs.empty():  # asleep (or busy in Python)
                jobs.put(None)
        return kept[1]
    except BaseException:
        _slots_lock.release()
        raise


def release_slots() -> None:
    """End the use of the slots that :func:`acquire_slots` gave."""
    _slots_lock.release()


def _reset_after_fork() -> None:  # threads do not survive fork()
    global _helpers, _lock, _slots_lock, _slot_addresses
    _helpers = []
    _lock = threading.Lock()
    _slots_lock = threading.Lock()
    _slot_addresses = None
    _acquired.clear()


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
    for k, (jobs, slot) in enumerate(helpers):
        jobs.put((fn, helper_args[k] if isinstance(helper_args, list) else helper_args))
        slot[SLOT_PYJOBS] += 1
    fn(*caller_args)
