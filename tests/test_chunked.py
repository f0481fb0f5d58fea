"""Chunked batched FK (dualkin.bridge.chunked): same numbers as one batch, bounded buffers."""

from __future__ import annotations

import numpy as np
import pytest
from tolerances import KERNEL_REFERENCE

pytest.importorskip("pinocchio")

from dualkin.bridge.chunked import default_chunk_size, forward_kinematics_chunked  # noqa: E402
from dualkin.bridge.model import DualModel  # noqa: E402
from dualkin.robots import load, random_configurations, random_velocities  # noqa: E402

BACKENDS = ["numpy"] + (["numba"] if __import__("importlib").util.find_spec("numba") else [])


@pytest.fixture(scope="module")
def panda():
    model = load("panda", geometry=False).model
    dm = DualModel(model, "panda")
    return model, dm


def reference(dm, Q, V=None):
    """The numpy reference backend on the whole batch at once."""
    return dm.forward_kinematics(Q, V, backend="numpy")


def _ref_arrays(dm, Q, V):
    """(joint placements, joint twists, frame placements, frame twists) ``(N, k, 8 or 6)``
    of the reference, in the chunked driver's layout."""
    r = reference(dm, Q, V)
    n = len(Q)
    frame_dq, frame_tw = r._frame_rows(True)
    return (
        np.moveaxis(r._node_dq[dm.joint_node][..., :n], -1, 0),
        np.moveaxis(r._node_tw[dm.joint_node][..., :n], -1, 0),
        np.moveaxis(frame_dq[..., :n], -1, 0),
        np.moveaxis(frame_tw[..., :n], -1, 0),
    )


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("chunk", [1, 77, 1000, 5000])
def test_chunks_reproduce_one_batch(panda, backend, chunk):
    model, dm = panda
    Q = random_configurations(model, 1000, rng=1)
    V = random_velocities(model, 1000, rng=2)
    J, T, F, FT = _ref_arrays(dm, Q, V)
    res = forward_kinematics_chunked(dm, Q, V, frames="all", chunk_size=chunk, backend=backend)
    assert res.chunks == -(-1000 // chunk)
    for got, ref in ((res.joint_placements, J), (res.joint_twists, T),
                     (res.frame_placements, F), (res.frame_twists, FT)):
        assert got.shape == ref.shape
        assert np.max(np.abs(got - ref)) <= KERNEL_REFERENCE * max(1.0, np.abs(ref).max())


@pytest.mark.parametrize("joints,frames", [([4, 1, 6], [7, 2]), ([2, 3, 4], [5, 6]),
                                           ([5], [0]), ([3, 3], [1, 1])])
def test_kept_joints_and_frames_in_any_order(panda, joints, frames):
    """Kept joints and frames come out in the order asked for: consecutive ones are copied
    from a view, others (unordered, repeated) by index; both give the batch result."""
    model, dm = panda
    Q = random_configurations(model, 300, rng=4)
    V = random_velocities(model, 300, rng=5)
    J, T, F, FT = _ref_arrays(dm, Q, V)
    strided = np.full((300, len(joints), 16), np.nan)[:, :, ::2]  # an out array of any layout
    res = forward_kinematics_chunked(dm, Q, V, joints=joints, frames=frames, chunk_size=128,
                                     out={"joint_placements": strided})
    assert res.joint_placements is strided
    for got, ref in ((res.joint_placements, J[:, joints]), (res.joint_twists, T[:, joints]),
                     (res.frame_placements, F[:, frames]), (res.frame_twists, FT[:, frames])):
        assert got.shape == ref.shape
        assert np.max(np.abs(got - ref)) <= KERNEL_REFERENCE * max(1.0, np.abs(ref).max())


def test_sampler_memmap_output_reduce_and_progress(panda, tmp_path):
    model, dm = panda
    n = 3000

    def sampler(a, b):
        return random_configurations(model, b - a, rng=np.random.default_rng((5, a)))

    ee = dm.njoints - 1
    mm = np.lib.format.open_memmap(tmp_path / "ee.npy", mode="w+", shape=(n, 1, 8))
    seen = []
    boxes = []
    res = forward_kinematics_chunked(
        dm, sampler, n=n, joints=ee, chunk_size=700, out={"joint_placements": mm},
        progress=lambda done, total: seen.append((done, total)),
        reduce=lambda r, a, b: boxes.append(r.placements.translation()[:, ee].max(0)) or (a, b),
    )
    assert res.joint_placements is mm and res.joint_twists is None
    assert seen[-1] == (n, n) and len(seen) == res.chunks == 5
    assert res.reduced[0] == (0, 700) and res.reduced[-1] == (2800, 3000)
    # the same configurations in one batch (sampled with the same per-chunk seeds)
    Q = np.concatenate([sampler(a, min(a + 700, n)) for a in range(0, n, 700)])
    ref = reference(dm, Q).placements[:, ee]
    got = np.load(tmp_path / "ee.npy")[:, 0]
    assert np.max(np.abs(got[:, :4] - ref.real)) <= KERNEL_REFERENCE
    assert np.max(np.abs(got[:, 4:] - ref.dual)) <= KERNEL_REFERENCE
    assert np.allclose(np.max(boxes, axis=0), ref.translation().max(0), atol=1e-15, rtol=0)


def test_progress_bar_with_tqdm(panda, capsys):
    pytest.importorskip("tqdm")
    model, dm = panda
    Q = random_configurations(model, 500, rng=0)
    res = forward_kinematics_chunked(dm, Q, chunk_size=100, progress=True)
    assert res.chunks == 5
    capsys.readouterr()  # the bar goes to stderr and is cleared (leave=False)


def test_default_chunk_size_bounds_buffers(panda):
    model, dm = panda
    c = default_chunk_size(dm, with_v=True, frames=True)
    per = 8 * (dm.n_nodes * 14 + dm.nframes * 14 + dm.nq + dm.nv)
    assert c % 4096 == 0 and 4096 <= c and c * per <= 64 * 2**20
    big = DualModel(load("tiago_dual", geometry=False).model, "tiago")
    cb = default_chunk_size(big, with_v=True, frames=True)
    assert cb == 4096  # the floor: 102 nodes, 260 frames


def test_bad_inputs(panda):
    model, dm = panda
    Q = random_configurations(model, 10, rng=0)
    with pytest.raises(ValueError, match="n="):
        forward_kinematics_chunked(dm, lambda a, b: Q[a:b])
    with pytest.raises(ValueError, match=r"\(N, 9\)"):
        forward_kinematics_chunked(dm, Q[:, :4])
    for bad in (0, -3, 2.5, True, "7"):
        with pytest.raises(ValueError, match=rf"chunk_size must be an int >= 1, got {bad!r}"):
            forward_kinematics_chunked(dm, Q, chunk_size=bad)
    with pytest.raises(ValueError, match="out"):
        forward_kinematics_chunked(dm, Q, out={"joint_placements": np.empty((3, 1, 8))})
    with pytest.raises(KeyError):
        forward_kinematics_chunked(dm, Q, joints="no_such_joint")
    V = random_velocities(model, 10, rng=1)
    with pytest.raises(ValueError, match=r"q\(4, 8\) must give an array of 4 rows.*\(3, 9\)"):
        forward_kinematics_chunked(dm, lambda a, b: Q[a:b - (a > 0)], n=10, chunk_size=4)
    with pytest.raises(ValueError, match=r"v\(0, 4\) must give an array of 4 rows.*\(9,\)"):
        forward_kinematics_chunked(dm, Q, lambda a, b: V[a], chunk_size=4)


def test_empty_selections_are_errors_naming_them(panda):
    """joints=[] / frames=[] raise (as in the Dask driver) instead of running for nothing;
    keeping nothing at all needs a reduce callback."""
    model, dm = panda
    Q = random_configurations(model, 10, rng=0)
    for kwargs, name in (({"joints": []}, "joints"), ({"frames": [], "joints": None}, "frames"),
                         ({"joints": np.array([], dtype=int)}, "joints")):
        with pytest.raises(ValueError, match=rf"^{name} must be 'all', a name/index, a"
                                             r" non-empty list of them or None, got an empty"):
            forward_kinematics_chunked(dm, Q, **kwargs)
    with pytest.raises(ValueError, match="nothing to compute: joints=None and frames=None"):
        forward_kinematics_chunked(dm, Q, joints=None)
    seen = forward_kinematics_chunked(dm, Q, joints=None, reduce=lambda r, a, b: (a, b))
    assert seen.reduced == [(0, 10)] and seen.joint_placements is None


def test_out_must_be_a_dict_of_float64_arrays_that_are_computed(panda):
    """A wrong ``out=`` is a clear error naming out, what it expects and what came (a list
    of two arrays used to fail in dict() with an unpacking message)."""
    model, dm = panda
    Q = random_configurations(model, 10, rng=0)
    V = random_velocities(model, 10, rng=1)
    k = dm.njoints
    two = [np.empty((10, k, 8)), np.empty((10, k, 6))]
    with pytest.raises(TypeError, match=r"^out must be a dict \{key: array\} with keys among"
                                        r" \('joint_placements', .*got a list of 2 items$"):
        forward_kinematics_chunked(dm, Q, V, out=two)
    with pytest.raises(TypeError, match=r"got a tuple of 2 items$"):
        forward_kinematics_chunked(dm, Q, V, out=tuple(two))
    with pytest.raises(ValueError, match=r"^out has unknown keys \['placements'\]; expected"):
        forward_kinematics_chunked(dm, Q, out={"placements": two[0]})
    with pytest.raises(ValueError, match=r"out\['joint_twists'\] was given but v is None"):
        forward_kinematics_chunked(dm, Q, out={"joint_twists": two[1]})
    with pytest.raises(ValueError, match=r"out\['frame_placements'\] was given but frames=None"):
        forward_kinematics_chunked(dm, Q, out={"frame_placements": two[0]})
    with pytest.raises(TypeError, match=r"out\['joint_placements'\] must be a float64 numpy"
                                        r" array of shape \(10, 10, 8\), got a list"):
        forward_kinematics_chunked(dm, Q, out={"joint_placements": two[0].tolist()})
    with pytest.raises(ValueError, match=r"out\['joint_placements'\] must have dtype float64,"
                                         r" got float32"):
        forward_kinematics_chunked(dm, Q, out={"joint_placements": two[0].astype(np.float32)})
    res = forward_kinematics_chunked(dm, Q, V, out=dict(zip(("joint_placements",
                                                             "joint_twists"), two)))
    assert res.joint_placements is two[0] and res.joint_twists is two[1]


@pytest.mark.parametrize("backend", BACKENDS)
def test_chunks_report_bad_entries_and_normalise_unit_blocks(backend):
    """A NaN in a later chunk is named; a non-unit quaternion is warned about and
    normalised, as in one batch (a free-flyer robot)."""
    from dualkin.bridge.model import NonUnitConfigurationError, NonUnitConfigurationWarning

    model = load("solo12", geometry=False).model
    dm = DualModel(model, "solo12")
    Q = random_configurations(model, 600, rng=3)
    start = 3  # the free-flyer's quaternion (qx, qy, qz, qw)
    bad = Q.copy()
    bad[450, start : start + 4] *= 1.5
    # the warning names the chunk (rows 256…511) and the row in the whole q (450)
    with pytest.warns(NonUnitConfigurationWarning,
                      match=r"^in the chunk of configurations 256…511: q\[3:7\], the quaternion"
                            r" .* \(first at batch index \(450,\)\); it has been normalised"
                      ) as record:
        res = forward_kinematics_chunked(dm, bad, chunk_size=256, backend=backend)
    assert len(record) == 1
    good = Q.copy()
    good[450, start : start + 4] = bad[450, start : start + 4] / 1.5
    J = np.moveaxis(reference(dm, good)._node_dq[dm.joint_node][..., : len(good)], -1, 0)
    assert np.max(np.abs(res.joint_placements - J)) <= KERNEL_REFERENCE * max(1.0, np.abs(J).max())
    with pytest.raises(NonUnitConfigurationError, match=r"configurations 256…511: .*"
                                                        r"batch index \(450,\).*non_unit='raise'"):
        forward_kinematics_chunked(dm, bad, chunk_size=256, backend=backend, non_unit="raise")
    bad[520, 7] = np.nan
    with pytest.raises(ValueError, match=r"^in the chunk of configurations 512…599: q must be"
                                         r" finite, but q\[520, 7\] = nan"):
        with pytest.warns(NonUnitConfigurationWarning):  # (row 450, in the chunk before)
            forward_kinematics_chunked(dm, bad, chunk_size=256, backend=backend)
    V = random_velocities(model, 600, rng=4)
    V[300, 1] = np.inf
    with pytest.raises(ValueError, match=r"^in the chunk of configurations 256…511: v must be"
                                         r" finite, but v\[300, 1\] = inf"):
        forward_kinematics_chunked(dm, Q, lambda a, b: V[a:b], chunk_size=256, backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_runs_inside_a_reduce_callback_and_after_each_other_are_independent(panda, backend):
    """A run started inside another run's ``reduce`` callback, and consecutive runs of
    one shape, each give their own configurations' results: no run overwrites another's
    buffers while that one is still being read."""
    model, dm = panda
    Q = random_configurations(model, 900, rng=7)
    J = _ref_arrays(dm, Q, random_velocities(model, 900, rng=8))[0]
    scale = max(1.0, np.abs(J).max())

    def right(res, rows):
        assert np.max(np.abs(res.joint_placements - J[rows])) <= KERNEL_REFERENCE * scale

    right(forward_kinematics_chunked(dm, Q[:300], backend=backend), slice(0, 300))
    right(forward_kinematics_chunked(dm, Q[300:600], backend=backend), slice(300, 600))

    inner = []

    def reduce(result, a, b):
        before = np.moveaxis(result._node_dq[dm.joint_node][..., : b - a], -1, 0).copy()
        inner.append(forward_kinematics_chunked(dm, Q[600:900], backend=backend))
        after = np.moveaxis(result._node_dq[dm.joint_node][..., : b - a], -1, 0).copy()
        assert np.array_equal(after, before)  # the inner run left this chunk's buffers alone
        return after

    outer = forward_kinematics_chunked(dm, Q[:300], reduce=reduce, backend=backend)
    right(inner[0], slice(600, 900))
    assert np.max(np.abs(outer.reduced[0] - J[:300])) <= KERNEL_REFERENCE * scale
    right(outer, slice(0, 300))
