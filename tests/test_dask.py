"""The batched FK block-wise on Dask arrays, on a dask.distributed LocalCluster."""

from __future__ import annotations

import numpy as np
import pytest
from tolerances import KERNEL_REFERENCE

pytest.importorskip("pinocchio")
da = pytest.importorskip("dask.array")
distributed = pytest.importorskip("dask.distributed")

from dualkin.bridge.distributed import forward_kinematics_dask  # noqa: E402
from dualkin.bridge.model import DualModel  # noqa: E402
from dualkin.robots import load, random_configurations, random_velocities  # noqa: E402


def reference(dm, Q, V=None):
    """The numpy reference backend on the whole batch at once."""
    return dm.forward_kinematics(Q, V, backend="numpy")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as c, distributed.Client(c) as client:
        yield client


def test_map_blocks_on_local_cluster_matches_reference(cluster):
    model = load("ur5", geometry=False).model
    dm = DualModel(model, "ur5")
    Q = random_configurations(model, 2500, rng=0)
    V = random_velocities(model, 2500, rng=1)
    dq = da.from_array(Q, chunks=(600, -1))
    dv = da.from_array(V, chunks=(600, -1))
    lazy = forward_kinematics_dask(dm, dq, dv, frames=[dm.nframes - 1])
    assert lazy.joint_placements.shape == (2500, dm.njoints, 8)
    assert lazy.joint_placements.numblocks[0] == 5
    out = lazy.compute()  # on the cluster (the Client is the default scheduler)
    r = reference(dm, Q, V)
    n = len(Q)
    frame_dq, frame_tw = r._frame_rows(True)
    refs = {
        "joint_placements": np.moveaxis(r._node_dq[dm.joint_node][..., :n], -1, 0),
        "joint_twists": np.moveaxis(r._node_tw[dm.joint_node][..., :n], -1, 0),
        "frame_placements": np.moveaxis(frame_dq[[dm.nframes - 1]][..., :n], -1, 0),
        "frame_twists": np.moveaxis(frame_tw[[dm.nframes - 1]][..., :n], -1, 0),
    }
    for key, ref in refs.items():
        assert out[key].shape == ref.shape
        assert np.max(np.abs(out[key] - ref)) <= KERNEL_REFERENCE * max(1.0, np.abs(ref).max())
    # one dask array alone, through the cluster's futures
    fut = cluster.compute(lazy.joint_placements[:, -1])
    assert np.array_equal(fut.result(), out["joint_placements"][:, -1])


def test_numpy_input_and_errors(cluster):
    model = load("panda", geometry=False).model
    dm = DualModel(model, "panda")
    Q = random_configurations(model, 300, rng=3)
    lazy = forward_kinematics_dask(dm, Q, joints=[dm.njoints - 1], backend="numpy")
    got = lazy.joint_placements.compute()[:, 0]
    ref = reference(dm, Q).placements[:, -1]
    assert np.max(np.abs(got[:, :4] - ref.real)) <= KERNEL_REFERENCE
    assert np.max(np.abs(got[:, 4:] - ref.dual)) <= KERNEL_REFERENCE
    with pytest.raises(ValueError, match="shape"):
        forward_kinematics_dask(dm, da.zeros((10, 3)))
    with pytest.raises(ValueError, match="nothing to compute: joints=None and frames=None"):
        forward_kinematics_dask(dm, Q, joints=None)


def test_edge_cases_as_in_the_chunked_driver():
    """chunk_size, empty joints/frames: the same errors, word for word, as the chunked
    driver (nothing is computed, so no scheduler is needed)."""
    from dualkin.bridge.chunked import forward_kinematics_chunked

    model = load("panda", geometry=False).model
    dm = DualModel(model, "panda")
    Q = random_configurations(model, 50, rng=0)
    cases = [{"chunk_size": 0}, {"chunk_size": -1}, {"chunk_size": 2.0},
             {"chunk_size": True}, {"joints": []}, {"joints": None, "frames": []}]
    for kwargs in cases:
        messages = []
        for driver in (forward_kinematics_chunked, forward_kinematics_dask):
            with pytest.raises(ValueError) as info:
                driver(dm, Q, **kwargs)
            messages.append(str(info.value))
        assert messages[0] == messages[1], kwargs
        name = next(iter(kwargs)) if "frames" not in kwargs else "frames"
        assert messages[0].startswith(name), (kwargs, messages[0])
    # a Dask q with chunk_size is rechunked; a numpy q is cut into blocks of chunk_size
    lazy = forward_kinematics_dask(dm, Q, joints=[1], chunk_size=20)
    assert lazy.joint_placements.chunks[0] == (20, 20, 10)
    lazy = forward_kinematics_dask(dm, da.from_array(Q, chunks=(7, -1)), joints=[1],
                                   chunk_size=25)
    assert lazy.joint_placements.chunks[0] == (25, 25)


@pytest.mark.parametrize("scheduler", ["sync", "cluster"])
def test_bad_entry_names_its_global_row(cluster, scheduler):
    """A NaN in row 4321 (block 4000…4999) is reported as q[4321, 2], the row of the whole
    q (not the block's row 321), on the local scheduler and on the cluster; a non-unit
    quaternion under non_unit='raise' likewise (as the chunked driver does)."""
    from dualkin.bridge.model import NonUnitConfigurationError

    model = load("panda", geometry=False).model
    dm = DualModel(model, "panda")
    Q = random_configurations(model, 5000, rng=0)
    Q[4321, 2] = np.nan
    lazy = forward_kinematics_dask(dm, da.from_array(Q, chunks=(1000, -1)), joints=[1],
                                   backend="numpy")
    kwargs = {"scheduler": "sync"} if scheduler == "sync" else {}
    with pytest.raises(ValueError, match=r"^in the block of configurations 4000…4999: q must"
                                         r" be finite, but q\[4321, 2\] = nan"):
        lazy.compute(**kwargs)
    solo = load("solo12", geometry=False).model
    dms = DualModel(solo, "solo12")
    S = random_configurations(solo, 300, rng=1)
    S[250, 3:7] *= 2.0
    lazy = forward_kinematics_dask(dms, S, chunk_size=100, backend="numpy", non_unit="raise")
    with pytest.raises(NonUnitConfigurationError,
                       match=r"^in the block of configurations 200…299: q\[3:7\], the"
                             r" quaternion .*batch index \(250,\)"):
        lazy.compute(**kwargs)
