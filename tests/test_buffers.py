"""dualkin._buffers: the aligned arrays and the pool that hands their buffers out again."""

from __future__ import annotations

import gc

import numpy as np
import pytest

from dualkin._buffers import STREAM_ALIGN, BufferPool, address, aligned_empty

SHAPE = (11, 8, 1003)  # last axis not a multiple of 8: padded inside the buffer


def _pool():
    return BufferPool(max_bytes=64 * 2**20, min_bytes=2**10)


@pytest.mark.parametrize("pad_last", [True, False])
def test_aligned_arrays(pad_last):
    a = aligned_empty(SHAPE, pad_last=pad_last)
    assert a.shape == SHAPE and a.dtype == np.float64
    assert address(a) % STREAM_ALIGN == 0 and a.strides[-1] == 8
    if pad_last:
        assert a.strides[0] % STREAM_ALIGN == 0 and a.strides[1] % STREAM_ALIGN == 0
    else:
        assert a.flags.c_contiguous


def test_a_dropped_array_is_handed_out_again():
    pool = _pool()
    a = pool.empty(SHAPE)
    first = id(a)
    del a
    b = pool.empty(SHAPE)
    assert id(b) == first  # the same array object: nothing else referred to it


def test_held_arrays_and_views_are_never_handed_out():
    pool = _pool()
    a = pool.empty(SHAPE)
    a[...] = 1.0
    b = pool.empty(SHAPE)  # a is alive
    assert not np.shares_memory(a, b)
    view = a[3, :, 10:20]  # a view keeps the buffer, not the array itself
    a_id = id(a)
    del a
    gc.collect()
    c = pool.empty(SHAPE)
    assert id(c) != a_id and not np.shares_memory(c, view)
    c[...] = 2.0
    assert np.all(view == 1.0)
    del view, b, c
    gc.collect()
    d = pool.empty(SHAPE)
    assert len(pool.tracked()) == 3  # a's, b's and c's buffers, one of them reused
    del d


def test_the_kept_array_held_elsewhere_is_not_reused():
    pool = _pool()
    a = pool.empty(SHAPE)
    keep = [a]
    del a
    b = pool.empty(SHAPE)
    assert b is not keep[0] and not np.shares_memory(b, keep[0])


def test_other_shapes_and_locked_arrays_get_new_arrays():
    pool = _pool()
    a = pool.empty(SHAPE)
    nbytes = pool.tracked()[0].nbytes
    a.flags.writeable = False
    a_id = id(a)
    del a
    b = pool.empty(SHAPE)  # same buffer, but the kept array was locked by its user
    assert len(pool.tracked()) == 1 and b.flags.writeable and id(b) != a_id
    del b
    other = (SHAPE[0], SHAPE[1], SHAPE[2] - 2)  # same padded size (1008), other shape
    c = pool.empty(other)
    assert c.shape == other and len(pool.tracked()) == 1 and pool.tracked()[0].nbytes == nbytes


def test_budget_drops_idle_buffers_and_their_arrays():
    pool = _pool()
    arrays = [pool.empty(SHAPE) for _ in range(3)]
    del arrays
    pool.set_max_bytes(0)
    assert pool.tracked() == [] and pool._arrays == {} and pool._addresses == {}
    assert pool._by_size == {}
    assert pool.empty(SHAPE).shape == SHAPE  # unpooled from now on


@pytest.mark.parametrize("pooled", [False, True])
def test_flat_views_index_the_array_by_its_strides(pooled):
    pool = _pool()
    a, flat = aligned_empty(SHAPE, pool=pool if pooled else None, flat=True)
    s0, s1 = a.strides[0] // 8, a.strides[1] // 8
    a[...] = np.arange(a.size).reshape(SHAPE)
    k, r, t = np.meshgrid(*(np.arange(s) for s in SHAPE), indexing="ij")
    assert np.array_equal(flat[k * s0 + r * s1 + t], a)
    assert flat.ndim == 1 and np.shares_memory(flat, a)
    if pooled:
        first = (id(a), id(flat))
        del a, flat
        b, g = pool.empty(SHAPE, flat=True)  # handed out again, with its flat view
        assert (id(b), id(g)) == first
        held = g
        del b, g
        c = pool.empty(SHAPE)  # the flat view is still held: its buffer is not idle
        assert not np.shares_memory(c, held)


def test_buffers_of_one_size_are_tracked_up_to_the_cap():
    """A caller holding many results of one size gets untracked arrays beyond per_size
    (so that finding an idle buffer looks at a few); dropped, the tracked ones come back."""
    pool = BufferPool(max_bytes=64 * 2**20, per_size=3)
    held = [pool.empty((4, 8, 5)) for _ in range(5)]
    assert len(pool.tracked()) == 3
    assert len({id(a) for a in held}) == 5
    assert not any(np.shares_memory(a, b) for k, a in enumerate(held) for b in held[k + 1:])
    tracked = {address(h) for h in held[:3]}
    del held
    again = [pool.empty((4, 8, 5)) for _ in range(3)]
    assert {address(a) for a in again} == tracked
    small = pool.empty((1, 8, 1))  # small sizes are pooled too (min_bytes = 0)
    small_id = id(small)
    del small
    assert id(pool.empty((1, 8, 1))) == small_id


def test_the_least_recently_used_idle_buffers_go_first():
    pool = BufferPool(max_bytes=64 * 2**20)
    a, b, c = (pool.empty((100, 8, 8 * k)) for k in (1, 2, 3))
    ids = [id(x) for x in pool.tracked()]
    del a, b
    d = pool.empty((100, 8, 8))  # a's buffer again: now the most recently used
    assert [id(x) for x in pool.tracked()] == [ids[1], ids[2], ids[0]]
    pool.set_max_bytes(pool.tracked()[2].nbytes + pool.tracked()[1].nbytes)
    assert [id(x) for x in pool.tracked()] == [ids[2], ids[0]]  # b's (idle, oldest) went
    del c, d
