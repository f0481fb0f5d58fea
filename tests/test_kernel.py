"""The compiled FK kernel (dualkin.bridge.fast) against the numpy reference and Pinocchio.

The reference (dualkin.bridge.fk) is itself cross-checked against Pinocchio in
tests/test_fk.py; here the kernel must agree with it to KERNEL_REFERENCE (1e-14,
scale-relative) on every model of ``dualkin validate --all``, and with Pinocchio directly
(an independent truth) on a few robots. Timings are never asserted (benchmarks/).
"""

from __future__ import annotations

import subprocess
import sys
import weakref

import numpy as np
import pytest
from tolerances import KERNEL_REFERENCE, KERNEL_REFERENCE_DERIVED, PINOCCHIO

pytest.importorskip("numba")
pin = pytest.importorskip("pinocchio")

from dualkin.bridge import fast  # noqa: E402
from dualkin.bridge.fast._fk import BLOCK  # noqa: E402  (configurations per kernel block)
from dualkin.bridge.fk import forward_kinematics as reference  # noqa: E402
from dualkin.bridge.model import DualModel, JointKind  # noqa: E402
from dualkin.robots import load, random_configurations, random_velocities  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def kernel():
    """Compile (or load from numba's cache) once for the whole module."""
    return fast.warm_up()


def _model(name, mimic=False):
    robot = load(name, mimic=mimic, geometry=False)
    return robot.model, DualModel(robot.model, robot.name + ("+mimic" if mimic else ""))


def _inputs(model, n, seed=0):
    rng = np.random.default_rng(seed)
    half = n // 2
    Q = np.concatenate([
        random_configurations(model, n - half, rng=rng),
        random_configurations(model, half, rng=rng, outside_limits=True),
    ])
    return Q, random_velocities(model, n, rng=rng)


def _rel(a, b):
    """max over objects of max|a − b| / max(1, max|b|), objects along axis 1 of (k, c, n)."""
    return float(np.max(np.max(np.abs(a - b), axis=1) / np.maximum(1.0, np.max(np.abs(b), axis=1))))


def _targets():
    from dualkin.bridge.validate import validation_targets

    return validation_targets()


@pytest.mark.parametrize("name,mimic", _targets(), ids=lambda x: str(x))
def test_kernel_matches_reference_on_every_validate_model(name, mimic):
    try:
        model, dm = _model(name, mimic)
    except (RuntimeError, ValueError) as exc:
        pytest.skip(f"not loadable here: {exc}")
    Q, V = _inputs(model, 2 * BLOCK + 88)  # two full blocks and a partial one
    ref = reference(dm, Q, V)
    node_dq, node_tw, frame_dq, frame_tw = fast.run_kernel(
        dm, dm.check_configuration(Q), V, frames=True
    )
    assert _rel(node_dq, ref._node_dq) <= KERNEL_REFERENCE
    assert _rel(node_tw, ref._node_twist) <= KERNEL_REFERENCE
    assert _rel(frame_dq, ref._frame_rows()) <= KERNEL_REFERENCE
    assert _rel(frame_tw, ref._frame_twist_ref_rows("local")) <= KERNEL_REFERENCE
    # placements only: revolute nodes take the one-pass path (sincos fused in the product)
    placements_only = fast.run_kernel(dm, dm.check_configuration(Q))[0]
    assert _rel(placements_only, ref._node_dq) <= KERNEL_REFERENCE


def test_every_joint_kind_is_in_the_kernel_test_set():
    """all_joints (in the validate targets) covers every node kind the kernel knows."""
    _, dm = _model("all_joints")
    assert set(dm.nodes_kind.tolist()) == {int(k) for k in JointKind}
    modes = set(fast.packed(dm).ints[:, 2].tolist())
    assert {0, 1, 2} <= modes  # plain, unbounded, mimic one-dof nodes


@pytest.mark.parametrize("name", ["panda", "ur5", "all_joints"])
def test_kernel_against_pinocchio(name):
    model, dm = _model(name)
    Q, V = _inputs(model, 70, seed=3)
    res = fast.forward_kinematics(dm, Q, V, frames=True, backend="numba")
    assert isinstance(res, fast.FastKinematicsResult)
    data = model.createData()
    oMi = res.placements.homogeneous()
    vloc = res.twists.vector6()
    oMf = res.frame_placements.homogeneous()
    vf = res.frame_twists("local").vector6()
    for s in range(Q.shape[0]):
        q = dm.check_configuration(Q[s])
        pin.forwardKinematics(model, data, q, V[s])
        pin.updateFramePlacements(model, data)
        for i in range(dm.njoints):
            ref = data.oMi[i].homogeneous
            assert np.max(np.abs(oMi[s, i] - ref)) <= PINOCCHIO * max(1.0, np.abs(ref).max())
            vr = data.v[i].vector
            assert np.max(np.abs(vloc[s, i] - vr)) <= PINOCCHIO * max(1.0, np.abs(vr).max())
        for f in range(dm.nframes):
            ref = data.oMf[f].homogeneous
            assert np.max(np.abs(oMf[s, f] - ref)) <= PINOCCHIO * max(1.0, np.abs(ref).max())
            vr = pin.getFrameVelocity(model, data, f, pin.LOCAL).vector
            assert np.max(np.abs(vf[s, f] - vr)) <= PINOCCHIO * max(1.0, np.abs(vr).max())


@pytest.mark.parametrize("batch", [(), (1,), (3, 1, 2), (70,)], ids=str)
def test_dispatch_batch_shapes_and_result_api(batch):
    model, dm = _model("panda")
    n = int(np.prod(batch, dtype=int))
    Q, V = _inputs(model, max(n, 1), seed=5)
    Q = Q[:n].reshape(batch + (dm.nq,))
    V = V[:n].reshape(batch + (dm.nv,))
    ref = dm.forward_kinematics(Q, V)  # numpy reference (DualModel's default)
    res = dm.forward_kinematics(Q, V, backend="numba")
    assert res.placements.batch_shape == batch + (dm.njoints,)
    for a, b in [
        (res.placements, ref.placements),
        (res.parent_placements, ref.parent_placements),
        (res.frame_placements, ref.frame_placements),
        (res.twists, ref.twists),
        (res.joint_twists("world"), ref.joint_twists("world")),
        (res.frame_twists("local_world_aligned"), ref.frame_twists("local_world_aligned")),
    ]:
        assert np.max(np.abs(a.real - b.real), initial=0.0) <= KERNEL_REFERENCE_DERIVED
        assert np.max(np.abs(a.dual - b.dual), initial=0.0) <= KERNEL_REFERENCE_DERIVED
    J = res.frame_jacobian(dm.nframes - 1, "world")
    assert np.allclose(J, ref.frame_jacobian(dm.nframes - 1, "world"), atol=1e-12, rtol=0)


@pytest.mark.parametrize("q_batch, v_batch", [((4, 3), (3,)), ((), (5,)), ((6, 1), (1, 2)),
                                              ((70,), (70,))], ids=str)
def test_kernel_broadcasts_q_and_v_like_the_reference(q_batch, v_batch):
    model, dm = _model("panda")
    Q, V = _inputs(model, 80, seed=6)
    Q = Q[: int(np.prod(q_batch, dtype=int))].reshape(q_batch + (dm.nq,))
    V = V[: int(np.prod(v_batch, dtype=int))].reshape(v_batch + (dm.nv,))
    ref = dm.forward_kinematics(Q, V)
    res = dm.forward_kinematics(Q, V, backend="numba")
    batch = np.broadcast_shapes(q_batch, v_batch)
    assert res.batch_shape == ref.batch_shape == batch
    for a, b in [(res.placements, ref.placements), (res.twists, ref.twists)]:
        assert np.max(np.abs(a.real - b.real), initial=0.0) <= KERNEL_REFERENCE_DERIVED
        assert np.max(np.abs(a.dual - b.dual), initial=0.0) <= KERNEL_REFERENCE_DERIVED


def test_kernel_rejects_q_and_v_batches_that_do_not_broadcast():
    model, dm = _model("panda")
    Q, V = _inputs(model, 4, seed=7)
    for backend in ("numpy", "numba"):
        with pytest.raises(ValueError, match=r"q and v .* broadcast.* \(batch \(4,\)\).*"
                                             r"\(batch \(3,\)\)"):
            dm.forward_kinematics(Q, V[:3], backend=backend)


def test_auto_backend_and_bad_backend():
    model, dm = _model("ur5")
    Q, _ = _inputs(model, 200)
    assert isinstance(fast.forward_kinematics(dm, Q, backend="auto"), fast.FastKinematicsResult)
    small = fast.forward_kinematics(dm, Q[:3], backend="auto")
    assert not isinstance(small, fast.FastKinematicsResult)  # below AUTO_MIN_BATCH: numpy
    with pytest.raises(ValueError, match="backend"):
        fast.forward_kinematics(dm, Q, backend="cuda")
    with pytest.raises(ValueError, match="nq"):
        fast.forward_kinematics(dm, Q[:, :3], backend="numba")


def test_threads_share_blocks_with_identical_results():
    model, dm = _model("talos_full")
    Q, V = _inputs(model, 3000, seed=9)
    Qc = dm.check_configuration(Q)
    one = fast.run_kernel(dm, Qc, V, threads=1)
    two = fast.run_kernel(dm, Qc, V, threads=2)
    four = fast.run_kernel(dm, Qc, V, threads=4)
    for a, b, c in zip(one[:2], two[:2], four[:2]):
        assert np.array_equal(a, b) and np.array_equal(a, c)


def test_huge_angles_fall_back_to_the_reference():
    """Angles beyond the kernel's trusted sincos range are recomputed with the reference."""
    model, dm = _model("panda")
    Q, V = _inputs(model, BLOCK + 100, seed=2)
    Q[70, 0] = 3e13  # in the first block
    Q[71, 3] = -1e15
    ref = reference(dm, Q, V)
    node_dq, node_tw, _, _ = fast.run_kernel(dm, dm.check_configuration(Q), V)
    assert _rel(node_dq, ref._node_dq) <= KERNEL_REFERENCE
    assert _rel(node_tw, ref._node_twist) <= KERNEL_REFERENCE


def test_nan_and_inf_inputs_are_reported_by_the_kernel_path():
    """The fast path leaves the NaN/inf scan to the kernel; the error still names the entry."""
    model, dm = _model("talos")
    n = 2 * BLOCK + 100
    Q, V = _inputs(model, n, seed=5)
    Qb = Q.reshape(2, n // 2, -1).copy()
    Qb[1, 17, 9] = np.nan  # batch element n/2 + 17: the second block
    with pytest.raises(ValueError, match=r"q must be finite, but q\[1, 17, 9\] = nan"):
        fast.forward_kinematics(dm, Qb, backend="numba")
    Vb = V.copy()
    Vb[n - 50, 2] = -np.inf  # the last, partial block
    with pytest.raises(ValueError, match=rf"v must be finite, but v\[{n - 50}, 2\] = -inf"):
        fast.forward_kinematics(dm, Q, Vb, backend="numba")
    Q[5, 0] = np.inf  # the first block: angles beyond the limit go to the reference, inf not
    with pytest.raises(ValueError, match="q must be finite"):
        fast.forward_kinematics(dm, Q, V, backend="numba")


def test_unit_blocks_are_normalised_in_the_kernel_like_the_reference():
    """Quaternion and (cos, sin) blocks: normalised inside the kernel; defects beyond the
    tolerance warn (or raise) exactly as DualModel.check_configuration does."""
    import warnings

    from dualkin.bridge.fast._fk import UNIT_TOLERANCE
    from dualkin.bridge.model import (
        UNIT_BLOCK_TOLERANCE,
        NonUnitConfigurationError,
        NonUnitConfigurationWarning,
    )

    assert UNIT_TOLERANCE == UNIT_BLOCK_TOLERANCE
    model, dm = _model("all_joints")  # free-flyer, spherical, unbounded and planar blocks
    assert dm.unit_blocks
    Q, V = _inputs(model, BLOCK + 40, seed=31)
    rng = np.random.default_rng(31)
    Q_small = Q.copy()
    for start, length, _, _ in dm.unit_blocks:  # within the tolerance: silent
        Q_small[:, start : start + length] *= 1.0 + rng.uniform(-3e-11, 3e-11, (len(Q), 1))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = fast.forward_kinematics(dm, Q_small, V, backend="numba")
        ref = reference(dm, Q_small, V)
    assert _rel(res._node_dq, ref._node_dq) <= KERNEL_REFERENCE
    assert _rel(res._node_twist, ref._node_twist) <= KERNEL_REFERENCE
    assert np.allclose(res.q, ref.q, rtol=0, atol=1e-15)  # the result's q is normalised
    assert _rel(res.frame_jacobian(dm.frame_names[-1], "WORLD").transpose(1, 2, 0),
                ref.frame_jacobian(dm.frame_names[-1], "WORLD").transpose(1, 2, 0)) <= KERNEL_REFERENCE_DERIVED
    Q_big = Q.copy()
    start, length, _, _ = dm.unit_blocks[0]
    Q_big[BLOCK + 7, start : start + length] *= 1.001  # the second block only
    with pytest.warns(NonUnitConfigurationWarning, match=f"first at batch index \\({BLOCK + 7},\\)"):
        res = fast.forward_kinematics(dm, Q_big, V, backend="numba")
    with pytest.warns(NonUnitConfigurationWarning):
        ref = reference(dm, Q_big, V)
    assert _rel(res._node_dq, ref._node_dq) <= KERNEL_REFERENCE
    with pytest.raises(NonUnitConfigurationError, match="non_unit='raise'"):
        fast.forward_kinematics(dm, Q_big, V, non_unit="raise", backend="numba")
    Q_big[3, start : start + length] = 0.0
    with pytest.raises(ValueError, match="is zero and cannot be normalised"):
        fast.forward_kinematics(dm, Q_big, V, backend="numba")


def test_reused_output_arrays_are_overwritten():
    model, dm = _model("panda")
    Q, V = _inputs(model, 200, seed=4)
    Qc = dm.check_configuration(Q)
    nn = dm.n_nodes
    out = (np.full((nn, 8, 200), np.nan), np.full((nn, 6, 200), np.nan), None, None)
    fast.run_kernel(dm, Qc, V, out=out)
    ref = reference(dm, Q, V)
    assert _rel(out[0], ref._node_dq) <= KERNEL_REFERENCE
    assert _rel(out[1], ref._node_twist) <= KERNEL_REFERENCE


@pytest.mark.parametrize("name,mimic", [("all_joints", False), ("talos", False),
                                        ("tiago", False), ("panda", True)], ids=str)
@pytest.mark.parametrize("threads", [1, 2])
def test_streamed_stores_give_the_same_results(monkeypatch, name, mimic, threads):
    """Non-temporal row stores (aligned outputs) write exactly what ordinary stores write.

    One-dof nodes stream from their vector loops in runs of 32 configurations and store
    the rest of a block normally; other nodes and frames are copied out with streamed
    lines and a normal tail. Blocks of 512 and a partial one of 123 (one thread), of 288
    and a last one of 283 (two), so that every path has a tail; every joint kind
    (all_joints), revolute axes ±x, ±y, ±z (talos), unbounded revolute and prismatic
    joints (tiago), mimic joints (panda+mimic); frames and twists included.
    """
    model, dm = _model(name, mimic)
    n = 2 * BLOCK + 91
    Q, V = _inputs(model, n, seed=21)
    Qc = dm.check_configuration(Q)
    monkeypatch.setattr(fast, "STREAM_MIN_BYTES", 0)
    streamed = fast.empty_outputs(dm, n, velocities=True, frames=True)
    assert all(fast.streamable(a) for a in streamed)
    for a in streamed:
        a.fill(np.nan)
    fast.run_kernel(dm, Qc, V, frames=True, out=streamed, threads=threads)
    monkeypatch.setattr(fast, "STREAM_MIN_BYTES", 2**62)
    plain = fast.run_kernel(dm, Qc, V, frames=True, threads=threads)
    for a, b in zip(streamed, plain):
        assert np.array_equal(a, b)
    ref = reference(dm, Q, V)
    assert _rel(streamed[0], ref._node_dq) <= KERNEL_REFERENCE
    assert _rel(streamed[3], ref._frame_twist_ref_rows("local")) <= KERNEL_REFERENCE


def test_output_arrays_of_any_stride_and_bad_ones(monkeypatch):
    """Unaligned or strided outputs use ordinary stores; a wrong ``out`` is named."""
    model, dm = _model("ur5")
    Q, V = _inputs(model, 300, seed=22)
    Qc = dm.check_configuration(Q)
    nn = dm.n_nodes
    monkeypatch.setattr(fast, "STREAM_MIN_BYTES", 0)
    odd = (np.full((nn, 8, 301), np.nan)[:, :, 1:], np.full((6, nn, 300), np.nan).swapaxes(0, 1),
           None, None)
    assert not any(fast.streamable(a) for a in odd[:2])
    fast.run_kernel(dm, Qc, V, out=odd)
    ref = reference(dm, Q, V)
    assert _rel(odd[0], ref._node_dq) <= KERNEL_REFERENCE
    assert _rel(odd[1], ref._node_twist) <= KERNEL_REFERENCE
    with pytest.raises(ValueError, match=r"out\[0\] \(node placements\).*shape \(7, 8, 300\)"):
        fast.run_kernel(dm, Qc, out=(np.empty((nn, 8, 299)), None, None, None))
    with pytest.raises(ValueError, match=r"out\[1\] \(node twists\).*contiguous last axis"):
        fast.run_kernel(dm, Qc, V, out=(np.empty((nn, 8, 300)),
                                        np.empty((nn, 6, 600))[:, :, ::2], None, None))
    with pytest.raises(ValueError, match="float64"):
        fast.run_kernel(dm, Qc, out=(np.empty((nn, 8, 300), dtype=np.float32), None, None,
                                     None))


def _calls_on(dm, arr):
    """The kept call records (fast._Call) of the model for the output array ``arr``."""
    return {k[1:]: c for k, c in fast._store(dm)["calls"].items() if k[0] == id(arr)}


def test_reused_outputs_are_checked_once_per_call_kind_and_stay_right():
    """A call keeps what it derived from its output arrays (layout, plan, call block) for
    the next call of the same kind on the same arrays; another n, v, frames or thread
    count gets its own; a shorter view (the chunked driver's last chunk), an array locked
    or reshaped in place, and another array at a recycled id are handled."""
    model, dm = _model("panda")
    n = BLOCK + 40
    Q, V = _inputs(model, n, seed=23)
    Qc = dm.check_configuration(Q)
    ref = reference(dm, Q, V)
    out = fast.empty_outputs(dm, n, velocities=True, frames=True)
    for _ in range(2):
        out[0].fill(np.nan)
        fast.run_kernel(dm, Qc, V, out=out, threads=2)
        assert _rel(out[0], ref._node_dq) <= KERNEL_REFERENCE
        assert _rel(out[1], ref._node_twist) <= KERNEL_REFERENCE
    assert list(_calls_on(dm, out[0])) == [(n, True, False, 2)]
    kept = _calls_on(dm, out[0])[n, True, False, 2]
    fast.run_kernel(dm, Qc, V, out=out, threads=2)
    assert _calls_on(dm, out[0])[n, True, False, 2] is kept  # made once
    fast.run_kernel(dm, Qc, out=out, frames=True, threads=2)  # another kind: its own entry
    assert _rel(out[2], ref._frame_rows()) <= KERNEL_REFERENCE
    fast.run_kernel(dm, Qc, V, out=out, threads=1)
    assert len(_calls_on(dm, out[0])) == 3
    short = out.trimmed(100)
    assert short[0].shape == (dm.n_nodes, 8, 100) and np.shares_memory(short[0], out[0])
    fast.run_kernel(dm, Qc[:100], V[:100], out=short)
    assert _rel(short[1], ref._node_twist[:, :, :100]) <= KERNEL_REFERENCE
    with pytest.raises(ValueError, match=r"out\[0\].*shape \(10, 8, 99\)"):
        fast.run_kernel(dm, Qc[:99], out=short)  # the n of the call is checked
    out[1].flags.writeable = False
    with pytest.raises(ValueError, match=r"out\[1\] \(node twists\) must be a writeable"):
        fast.run_kernel(dm, Qc, V, out=out, threads=2)
    out[1].flags.writeable = True
    # an array reshaped in place keeps its id but no longer fits its kept call
    plain = np.empty((dm.n_nodes, 8, n))
    fast.run_kernel(dm, Qc, out=(plain, None, None, None), threads=2)
    assert _rel(plain, ref._node_dq) <= KERNEL_REFERENCE
    plain.shape = (dm.n_nodes * 8, n)
    with pytest.raises(ValueError, match=r"out\[0\].*shape"):
        fast.run_kernel(dm, Qc, out=(plain, None, None, None), threads=2)
    # a kept call refers to its arrays weakly: a dropped array is freed, and a new one
    # at the same id is not taken for it
    plain = np.empty((dm.n_nodes, 8, n))
    fast.run_kernel(dm, Qc, out=(plain, None, None, None), threads=2)
    ref_plain = weakref.ref(plain)
    del plain
    assert ref_plain() is None
    for _ in range(20):  # (CPython often recycles the id at once)
        again = np.empty((dm.n_nodes, 8, n))
        again.fill(np.nan)
        fast.run_kernel(dm, Qc, out=(again, None, None, None), threads=2)
        assert _rel(again, ref._node_dq) <= KERNEL_REFERENCE
        del again


def test_a_kept_call_does_not_hold_a_dropped_result_from_the_pool():
    """Fresh results in a loop: the pool hands out the same buffers once the previous
    result is dropped, and the call kept for them is reused; results that are kept get
    buffers of their own and stay right."""
    model, dm = _model("panda")
    n = 3000
    Q, V = _inputs(model, n, seed=29)
    Qc = dm.check_configuration(Q)
    ref = reference(dm, Q, V)
    first = fast.run_kernel(dm, Qc, V, threads=2)
    address = first[0].__array_interface__["data"][0]
    del first
    again = fast.run_kernel(dm, Qc, V, threads=2)
    assert again[0].__array_interface__["data"][0] == address  # the same buffer
    held = [again] + [fast.run_kernel(dm, Qc[::-1].copy(), V[::-1].copy(), threads=2)
                      for _ in range(2)]
    assert len({h[0].__array_interface__["data"][0] for h in held}) == 3
    assert _rel(held[0][0], ref._node_dq) <= KERNEL_REFERENCE
    for h in held[1:]:
        assert _rel(h[0][:, :, ::-1], ref._node_dq) <= KERNEL_REFERENCE
        assert _rel(h[1][:, :, ::-1], ref._node_twist) <= KERNEL_REFERENCE


@pytest.mark.parametrize("bad", [0, -2, 1.5, True, "2"])
def test_run_kernel_rejects_bad_thread_counts(bad):
    model, dm = _model("ur5")
    Qc = dm.check_configuration(_inputs(model, 300, seed=24)[0])
    with pytest.raises(ValueError, match=r"threads must be an int >= 1 or None, got"):
        fast.run_kernel(dm, Qc, threads=bad)


def test_aligned_buffers():
    a = fast.aligned_empty((3, 5, 13))
    assert a.shape == (3, 5, 13) and a.dtype == np.float64 and fast.streamable(a)
    assert a.ctypes.data % 64 == 0 and a.strides == (5 * 16 * 8, 16 * 8, 8)
    assert fast.aligned_empty((2, 8, 16)).flags.c_contiguous
    with pytest.raises(ValueError, match="shape"):
        fast.aligned_empty((3, -1))
    with pytest.raises(ValueError, match="max_bytes"):
        fast.set_pool_bytes(-1)


def test_import_dualkin_bridge_does_not_import_numba():
    code = (
        "import sys, dualkin, dualkin.bridge, dualkin.bridge.fast, dualkin.bridge.chunked,"
        " dualkin.bridge.distributed, dualkin.cayley.fast\n"
        "print('numba' in sys.modules, 'dask' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False False"


def test_result_pool_never_overwrites_live_results():
    """Fresh results may reuse pooled arrays, but never one a result or a view still holds."""
    model, dm = _model("panda")
    Q1, _ = _inputs(model, 20_000, seed=11)  # 1.6 MB of placements: pooled
    Q2, _ = _inputs(model, 20_000, seed=12)
    r1 = fast.forward_kinematics(dm, Q1, backend="numba")
    kept = r1.placements  # a view of r1's buffer
    expected = kept.real.copy()
    del r1
    r2 = fast.forward_kinematics(dm, Q2, backend="numba")
    assert np.array_equal(kept.real, expected)
    r3 = fast.forward_kinematics(dm, Q2, backend="numba")
    assert r3._node_dq is not r2._node_dq
    assert np.array_equal(r3.placements.real, r2.placements.real)
    del kept
    r4 = fast.forward_kinematics(dm, Q1, backend="numba")  # may reuse r1's buffer now
    assert np.array_equal(r4.placements.real, expected)


def test_result_pool_budget_and_switch_off():
    model, dm = _model("ur5")
    Q, _ = _inputs(model, 20_000, seed=13)
    fast.set_pool_bytes(20 * 2**20)  # two of these 9 MB result buffers
    try:
        held = [fast.forward_kinematics(dm, Q, backend="numba") for _ in range(3)]
        assert len({id(r._node_dq) for r in held}) == 3  # all alive: three arrays
        del held[1:]
        assert fast.buffers.POOL.idle_bytes() >= held[0]._node_dq.nbytes  # a dropped one
        fast.set_pool_bytes(10 * 2**20)
        assert fast.buffers.POOL.idle_bytes() <= 10 * 2**20
        fast.set_pool_bytes(0)
        assert fast.buffers.POOL.idle_bytes() == 0
        r = fast.forward_kinematics(dm, Q, backend="numba")
        assert np.array_equal(r.placements.real, held[0].placements.real)
    finally:
        fast.set_pool_bytes(512 * 2**20)


def test_bench_command_runs_and_rejects_bad_input(capsys):
    from dualkin.cli import main

    assert main(["bench", "ur5", "--sizes", "10", "300", "--rounds", "1"]) == 0
    out = capsys.readouterr().out
    assert "ratio" in out and "ur5" in out and "warm-up" in out
    assert main(["bench", "no_such_robot", "--sizes", "10"]) == 2
    assert main(["bench", "ur5", "--sizes", "0"]) == 2
    capsys.readouterr()


def test_bench_tangent_table(capsys):
    """`dualkin bench --tangent`: every operator timed against numpy (and Pinocchio)."""
    from dualkin.cli import main

    assert main(["bench", "--no-fk", "--tangent", "--tangent-poses", "3000", "--rounds", "1"]) == 0
    out = capsys.readouterr().out
    for op in ("dcay", "dcay_inv", "dexp", "dexp_inv_body", "dcay_inv_apply"):
        assert f"\n{op} " in out
    assert "pin.Jexp6" in out and "pin.Jlog6" in out
    assert main(["bench", "--no-fk", "--tangent", "--tangent-poses", "0"]) == 2
    capsys.readouterr()
