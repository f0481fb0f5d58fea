"""Sharing one FK call with the helper threads: job slots, withdrawal, block split.

The kernel's results must not depend on who computed which block: every path (a helper
that takes its job from its slot, one that never starts so the caller withdraws the job,
callers from several Python threads at once that fall back to Python jobs) gives results
identical to one thread, and those agree with the numpy reference (tests/test_kernel.py
checks the reference paths in depth). Timings are never asserted.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from tolerances import KERNEL_REFERENCE

pytest.importorskip("numba")
pytest.importorskip("pinocchio")

from dualkin import _parallel  # noqa: E402
from dualkin.bridge import fast  # noqa: E402
from dualkin.bridge.fast._fk import BLOCK  # noqa: E402
from dualkin.bridge.fk import forward_kinematics as reference  # noqa: E402
from dualkin.bridge.model import DualModel  # noqa: E402
from dualkin.robots import load, random_configurations, random_velocities  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def kernel():
    return fast.warm_up()


@pytest.fixture(scope="module")
def panda():
    robot = load("panda", geometry=False)
    model = robot.model
    dm = DualModel(model, "panda")
    rng = np.random.default_rng(3)
    n = 3 * BLOCK + 77
    Q = dm.check_configuration(random_configurations(model, n, rng=rng, outside_limits=True))
    V = random_velocities(model, n, rng=rng)
    return dm, Q, V


def _rel(a, b):
    return float(np.max(np.max(np.abs(a - b), axis=1) / np.maximum(1.0, np.max(np.abs(b), axis=1))))


def _same(a, b):
    return all(np.array_equal(x, y) for x, y in zip(a[:2], b[:2]))


@pytest.mark.parametrize("nthreads", [2, 3, 5])
@pytest.mark.parametrize("n", [8, 255, 256, 600, 1000, 1500, 2048, 5000, 100_003])
def test_block_step_splits_evenly_in_whole_lines(n, nthreads):
    """One block per thread in whole lines (8 configurations); several per thread in whole
    runs of 32 (what the kernel streams from its loops), at most BLOCK − BLOCK mod 32."""
    step = fast.block_step(n, nthreads, BLOCK)
    nblocks = -(-n // step)
    one_each = n <= nthreads * BLOCK
    unit = 8 if one_each else 32
    cap = BLOCK if one_each else BLOCK - BLOCK % 32
    assert 8 <= step <= cap and step % unit == 0
    assert (nblocks - 1) * step < n <= nblocks * step  # every configuration, no empty block
    rounds = -(-n // (nthreads * cap))
    assert nblocks <= nthreads * rounds  # no thread gets a block more than it must
    if n >= unit * nthreads * rounds:  # shares differ by less than one unit per block
        assert nthreads * rounds * step - n < unit * nthreads * rounds
    assert fast.block_step(n, 1, BLOCK) == BLOCK - BLOCK % 32


def test_helpers_that_never_start_are_withdrawn(panda, monkeypatch):
    """A helper that does not wait in its slot never gets the job: the caller does it all."""
    dm, Q, V = panda
    one = fast.run_kernel(dm, Q, V, threads=1)
    monkeypatch.setattr(_parallel, "SPIN_ROUNDS", 0)  # helpers sleep at once
    for _ in range(3):
        two = fast.run_kernel(dm, Q, V, threads=2)
        assert _same(one, two)
    for _, slot in _parallel._helpers:
        assert slot[_parallel.SLOT_ACCEPTED] == slot[_parallel.SLOT_POSTED]  # none pending
        assert slot[_parallel.SLOT_FINISHED] <= slot[_parallel.SLOT_ACCEPTED]


def _block(fk, dm, out, n, step, table, with_v=True):
    """A call block for these outputs (what fast._new_call fills), its flags and sync."""
    flats, layout = fast._flatten_outputs(out, (8, 6, 8, 6),
                                          (dm.n_nodes,) * 2 + (dm.nframes,) * 2, n)
    flags = np.empty(-(-n // step), dtype=np.int8)
    sync = np.zeros(3, dtype=np.int64)
    block = np.empty(fk.CALL_SIZE, dtype=np.int64)
    fk.fill_block(block, table, fast._opts(with_v, False, 1, False, step),
                  fast._opts(with_v, False, 0, False, step), *fast.packed(dm).model_args(),
                  *flats, layout, flags, sync)
    return block, flags, sync


def test_a_job_served_from_its_slot_is_complete(panda):
    """The helper side on its own: serve() finds a published job, runs all of it, marks it."""
    dm, Q, V = panda
    fk = fast._kernel_module()
    n = Q.shape[0]
    step = fast.block_step(n, 2, BLOCK)
    out = fast.empty_outputs(dm, n, velocities=True)
    block, flags, sync = _block(fk, dm, out, n, step, np.zeros((0, 2), dtype=np.int64))
    scratch = fk.new_scratch(dm.nq, dm.nv, dm.n_nodes, dm.nframes)
    slot = np.zeros(_parallel.SLOT_SIZE, dtype=np.int64)
    fk._publish(slot, block, Q, V, scratch.ctypes.data, scratch.size)
    slot[_parallel.SLOT_POSTED] = 1
    seen = fk.serve(slot, 0, 0, 10)  # here, synchronously: it takes every block
    assert seen == 1
    assert slot[_parallel.SLOT_ACCEPTED] == 1 and slot[_parallel.SLOT_FINISHED] == 1
    assert sync[0] >= len(flags) and sync[1] == len(flags)
    assert _same(out, fast.run_kernel(dm, Q, V, threads=1))
    assert fk.serve(slot, seen, 0, 10) == 1  # nothing new: it only spins
    slot[_parallel.SLOT_PYJOBS] = 1
    assert fk.serve(slot, seen, 0, 10**9) == 1  # a Python job is announced: returns


def test_a_kept_call_block_is_reused_with_its_counters_cleared(panda):
    """fk_call clears the block's counters itself: the same block run twice (with and
    without a helper) gives the same complete results."""
    dm, Q, V = panda
    fk = fast._kernel_module()
    n = Q.shape[0]
    step = fast.block_step(n, 2, BLOCK)
    out = fast.empty_outputs(dm, n, velocities=True)
    table = fast._helper_table(fk, fast._store(dm), 1)
    block, flags, sync = _block(fk, dm, out, n, step, table)
    scratch = fk.new_scratch(dm.nq, dm.nv, dm.n_nodes, dm.nframes)
    one = fast.run_kernel(dm, Q, V, threads=1)
    for _ in range(3):
        out[0].fill(np.nan)
        out[1].fill(np.nan)
        slots = _parallel.acquire_slots(1)
        try:
            fk.fk_call(block, Q, V, scratch, slots, False)
        finally:
            _parallel.release_slots()
        assert sync[1] == len(flags) and sync[2] == 0
        assert _same(out, one)
    out[0].fill(np.nan)
    fk.fk_call(block, Q, V, scratch, np.zeros(0, dtype=np.int64), False)  # no helper at all
    assert sync[0] >= len(flags) and sync[1] == len(flags)
    assert _same(out, one)


def test_calls_from_several_threads_at_once(panda):
    """Callers that find the slots taken share through Python jobs; all results identical."""
    dm, Q, V = panda
    one = fast.run_kernel(dm, Q, V, threads=1)
    results, errors = [], []

    def work():
        try:
            for _ in range(5):
                results.append(fast.run_kernel(dm, Q, V, threads=2))
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    workers = [threading.Thread(target=work) for _ in range(4)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    assert not errors
    assert len(results) == 20 and all(_same(one, r) for r in results)


def test_flagged_entries_in_evenly_split_blocks(panda):
    """Huge angles and NaN land in blocks of the even split (not multiples of BLOCK)."""
    dm, Q, V = panda
    n = 1000  # two blocks of 504 and 496 on two threads
    Qh = Q[:n].copy()
    Qh[600, 2] = 4e13  # the second block
    ref = reference(dm, Qh, V[:n])
    node_dq, node_tw, _, _ = fast.run_kernel(dm, Qh, V[:n], threads=2)
    assert _rel(node_dq, ref._node_dq) <= KERNEL_REFERENCE
    assert _rel(node_tw, ref._node_twist) <= KERNEL_REFERENCE
    Qh[990, 4] = np.nan
    with pytest.raises(ValueError, match=r"q must be finite, but q\[990, 4\] = nan"):
        fast.forward_kinematics(dm, Qh, V[:n], backend="numba")


def test_scratch_stays_off_the_model(panda):
    """The threads' work arrays (MBs) are kept by id of the model, not on it: a model sent
    to dask workers pickles without them, and they go when the model does."""
    import gc
    import pickle

    dm, Q, V = panda
    fresh = DualModel(load("panda", geometry=False).model, "panda")
    before = len(pickle.dumps(fresh))
    fast.run_kernel(fresh, Q, V, threads=2)
    assert id(fresh) in fast._SCRATCH
    assert len(pickle.dumps(fresh)) < before + 2**17  # the packed model only (≈ 50 kB)
    key = id(fresh)
    del fresh
    gc.collect()
    assert key not in fast._SCRATCH


def test_strided_arguments_are_never_published(panda):
    """The helpers read published memory as dense arrays: a strided argument keeps the
    call on the caller (all blocks, no helper), with the same results."""
    dm, Q, V = panda
    fk = fast._kernel_module()
    wide = np.zeros((Q.shape[0], 2 * dm.nq))
    wide[:, ::2] = Q
    strided = wide[:, ::2]  # q with a column stride of 16 bytes
    assert not strided.flags.c_contiguous
    n = Q.shape[0]
    step = fast.block_step(n, 2, BLOCK)
    out = fast.empty_outputs(dm, n)
    table = fast._helper_table(fk, fast._store(dm), 1)
    block, flags, sync = _block(fk, dm, out, n, step, table, with_v=False)
    scratch = fk.new_scratch(dm.nq, dm.nv, dm.n_nodes, dm.nframes)
    slots = _parallel.acquire_slots(1)
    try:
        joined = fk.fk_call(block, strided, fast._EMPTY2, scratch, slots, False)
    finally:
        _parallel.release_slots()
    assert joined == 0 and sync[1] == len(flags)
    assert np.array_equal(out[0], fast.run_kernel(dm, Q, threads=1)[0])


def test_acquiring_the_slots_brings_a_sleeping_helper_back(monkeypatch):
    import time

    _parallel._ensure(1)
    jobs, slot = _parallel._helpers[0]
    monkeypatch.setattr(_parallel, "SPIN_ROUNDS", 0)
    assert _parallel.acquire_slots(1) is not None  # (if it was spinning: it now goes to
    _parallel.release_slots()  # sleep without spinning again)
    deadline = time.monotonic() + 10.0
    while (slot[_parallel.SLOT_STATE] != 0 or not jobs.empty()) and time.monotonic() < deadline:
        time.sleep(0.001)
    assert slot[_parallel.SLOT_STATE] == 0 and jobs.empty()  # asleep on its queue
    monkeypatch.setattr(_parallel, "SPIN_ROUNDS", 2_000_000)
    assert _parallel.acquire_slots(1) is not None  # wakes it
    _parallel.release_slots()
    while slot[_parallel.SLOT_STATE] != 1 and time.monotonic() < deadline:
        time.sleep(0.0001)
    assert slot[_parallel.SLOT_STATE] == 1  # spinning in its slot again


@pytest.mark.parametrize("value, expected", [("", "150000"), ("0", "0"), (" 4000 ", "4000"),
                                             ("-3", "ValueError"), ("many", "ValueError")])
def test_spin_rounds_from_the_environment(value, expected):
    import os
    import subprocess
    import sys

    code = ("from dualkin import _parallel\n"
            "print(_parallel.SPIN_ROUNDS)\n")
    env = dict(os.environ, DUALKIN_SPIN_ROUNDS=value)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    if expected == "ValueError":
        assert out.returncode != 0
        assert "DUALKIN_SPIN_ROUNDS must be an int >= 0" in out.stderr and repr(value) in out.stderr
    else:
        assert out.returncode == 0, out.stderr
        assert out.stdout.strip() == expected


def test_array_at_views_published_memory_without_an_owner():
    """dualkin._jit.array_at: a C-contiguous view of memory known by its address, usable
    in a function compiled without NRT (what the helpers read their jobs with)."""
    from numba import njit

    from dualkin._jit import array_at

    @njit(_nrt=False)
    def touch(a, b, c):
        x = array_at(a.ctypes.data, (a.shape[0], a.shape[1]), np.float64)
        y = array_at(b.ctypes.data, b.shape[0], np.int64)
        z = array_at(c.ctypes.data, c.shape[0], np.int8)
        total = 0.0
        for i in range(x.shape[0]):
            for j in range(x.shape[1]):
                total += x[i, j] * (i + 1) * (j + 7)
        x[1, 2] = -1.0
        y[3] = y[0] + y[1]
        z[0] = 7
        return total, x.strides[0], x.strides[1], y.strides[0], z.shape[0]

    a = np.random.default_rng(0).normal(size=(3, 5))
    b = np.arange(4, dtype=np.int64) + 10
    c = np.zeros(6, dtype=np.int8)
    expected = float((a * (np.arange(3)[:, None] + 1) * (np.arange(5) + 7)).sum())
    total, s0, s1, sy, nz = touch(a, b, c)
    assert total == pytest.approx(expected, rel=1e-15)
    assert (s0, s1, sy, nz) == (40, 8, 8, 6)
    assert a[1, 2] == -1.0 and b[3] == 21 and c[0] == 7


def test_helpers_serve_their_slots_without_a_warm_up():
    """A process that never calls warm_up: its first kernel calls register the helpers'
    compiled wait, so that they take the calls' jobs from their slots (a regression: the
    slots were posted to helpers that only spun, and every call ran on one thread)."""
    import subprocess
    import sys

    code = (
        "import numpy as np\n"
        "from dualkin import _parallel\n"
        "from dualkin.bridge import fast\n"
        "from dualkin.bridge.model import DualModel\n"
        "from dualkin.robots import load, random_configurations\n"
        "robot = load('panda', geometry=False)\n"
        "dm = DualModel(robot.model, 'panda')\n"
        "q = dm.check_configuration(random_configurations(robot.model, 20000, rng=0))\n"
        "for _ in range(20):\n"
        "    fast.run_kernel(dm, q, threads=2)\n"
        "slot = _parallel._helpers[0][1]\n"
        "print(int(slot[_parallel.SLOT_POSTED]), int(slot[_parallel.SLOT_FINISHED]))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    posted, finished = map(int, out.stdout.split())
    assert posted == 20
    assert finished >= 10  # most jobs taken (a helper the OS keeps off its core misses some)


def test_a_python_job_that_starts_after_its_call_finds_it_done(panda):
    """The Python-job path (the slots held by another call): the caller does not wait for
    its helper's job, which may start after the call is over. The job must still find the
    call's counters alive and every block done (a regression: the job held only the call
    block, so the counters it addresses were freed with the call, and the late job wrote
    into whatever array took their memory next)."""
    import gc

    dm, Q, V = panda
    one = fast.run_kernel(dm, Q, V, threads=1)
    _parallel._ensure(1)
    jobs, slot = _parallel._helpers[0]
    release = threading.Event()
    started = threading.Event()

    def hold():  # keeps the helper busy until the call below is over
        started.set()
        release.wait(30.0)

    jobs.put((hold, ()))
    slot[_parallel.SLOT_PYJOBS] += 1
    assert started.wait(30.0)
    assert _parallel.acquire_slots(1) is not None  # the slots are taken: Python jobs
    try:
        late = fast.run_kernel(dm, Q, V, threads=2)
    finally:
        _parallel.release_slots()
    assert _same(one, late)  # every block done by the caller alone
    gc.collect()
    # arrays of the counters' size, which would take their memory if it had been freed
    junk = [np.zeros(3, dtype=np.int64) for _ in range(200)]
    release.set()
    deadline = time.monotonic() + 20.0
    while (slot[_parallel.SLOT_STATE] != 1 or not jobs.empty()) and time.monotonic() < deadline:
        time.sleep(0.001)
    assert slot[_parallel.SLOT_STATE] == 1 and jobs.empty()  # done with the late job: spinning
    assert all(not j.any() for j in junk)  # the late job wrote nothing anywhere
    assert _same(one, late)
    assert _same(one, fast.run_kernel(dm, Q, V, threads=2))
