"""The batched dual FK block-wise on a Dask array of configurations (scale-out, no own engine).

:func:`forward_kinematics_dask` takes a ``dask.array`` of configurations ``(N, nq)``
(chunked along the batch axis only) and returns lazy Dask arrays of placements and
twists built with ``map_blocks``: each block is one call of ``dm.forward_kinematics``
(compiled kernels or numpy reference) on a worker. The same call runs on the local threaded scheduler, a ``dask.distributed``
``LocalCluster`` (tests/test_dask.py starts one) or a real cluster: the
:class:`~dualkin.bridge.model.DualModel` is pickled to the workers with the task graph
(≈ 80 kB for panda); numba compiles the kernel once per worker process (or loads it from
its cache). Install with ``pip install 'dualkin[scale]'``.

Layout of the results (docs/design.md conventions): placements ``(N, k, 8)`` unit dual
quaternions ``[r_w, r_x, r_y, r_z, s_w, s_x, s_y, s_z]`` (== ``data.oMi`` / ``data.oMf``),
twists ``(N, k, 6)`` LOCAL (ω, v) (== ``data.v`` / ``getFrameVelocity(LOCAL)``).

Edge cases behave as in the chunked driver (:mod:`dualkin.bridge.chunked`, whose checks
this module uses): ``chunk_size`` must be an int ≥ 1, an empty ``joints``/``frames`` list
is a ``ValueError``, and a bad entry of q or v raises (on ``compute``) an error naming the
block's range and the entry's global row (``q[4321, 2]``, not its row in the block).
"""

from __future__ import annotations

import numpy as np

from .model import DualModel

__all__ = ["forward_kinematics_dask", "DaskKinematics", "DEFAULT_BLOCK"]

#: configurations per block of a numpy q wrapped without ``chunk_size``
DEFAULT_BLOCK = 65536


class DaskKinematics:
    """Lazy results of :func:`forward_kinematics_dask` (``dask.array.Array`` attributes).

    ``joint_placements`` ``(N, kj, 8)``, ``joint_twists`` ``(N, kj, 6)`` (with v),
    ``frame_placements`` ``(N, kf, 8)``, ``frame_twists`` ``(N, kf, 6)`` (with v and
    frames); ``joints`` / ``frames`` the indices kept. ``compute()`` evaluates them all in
    one pass of the graph (one FK call per block) and returns a dict of numpy arrays.
    """

    def __init__(self, packed, joints, frames, with_v):
        self._packed = packed  # (N, k_total, 14 or 8) dask array
        self.joints = joints
        self.frames = frames
        kj = joints.size
        w = 8
        self.joint_placements = packed[:, :kj, :w] if kj else None
        self.frame_placements = packed[:, kj:, :w] if frames.size else None
        self.joint_twists = packed[:, :kj, w:] if (with_v and kj) else None
        self.frame_twists = packed[:, kj:, w:] if (with_v and frames.size) else None

    def compute(self, **kwargs) -> dict:
        """All kept arrays as numpy, from one evaluation of the graph."""
        arr = self._packed.compute(**kwargs)
        kj = self.joints.size
        out = {"joint_placements": arr[:, :kj, :8]}
        if self.frames.size:
            out["frame_placements"] = arr[:, kj:, :8]
        if arr.shape[-1] > 8:
            out["joint_twists"] = arr[:, :kj, 8:]
            if self.frames.size:
                out["frame_twists"] = arr[:, kj:, 8:]
        return out


def _block(qb, *rest, dm: DualModel, jnodes, fsel, with_v, backend, non_unit,
           block_info=None):
    """One Dask block: FK of ``qb`` ``(m, nq)`` → ``(m, k, 8 or 14)``; errors and warnings
    count rows in the whole q (``block_info``: where the block lies, given by Dask)."""
    from .chunked import located_forward_kinematics

    a = 0 if not block_info else int(block_info[0]["array-location"][0][0])
    res = located_forward_kinematics(dm, qb, rest[0] if with_v else None, a, a + len(qb),
                                     "block", backend=backend, non_unit=non_unit)
    rows = [res._node_dq[jnodes]]
    if with_v:
        rows = [np.concatenate([rows[0], res._node_tw[jnodes]], axis=1)]
    if fsel.size:
        frame_dq, frame_tw = res._frame_rows(with_v)
        rows.append(np.concatenate([frame_dq[fsel], frame_tw[fsel]], axis=1) if with_v
                    else frame_dq[fsel])
    return np.moveaxis(np.concatenate(rows, axis=0), -1, 0)


def forward_kinematics_dask(
    dm: DualModel,
    q,
    v=None,
    *,
    joints="all",
    frames=None,
    chunk_size: int | None = None,
    backend: str = "auto",
    non_unit: str = "warn",
) -> DaskKinematics:
    """Lazy batched dual FK over a Dask array ``q`` ``(N, nq)`` (and ``v`` ``(N, nv)``).

    Args:
        dm: the :class:`~dualkin.bridge.model.DualModel`.
        q: ``dask.array.Array`` of configurations, chunked along axis 0 only (a numpy
            array is wrapped with ``dask.array.from_array`` in blocks of ``chunk_size``).
        v: velocities ``(N, nv)`` chunked like q, or None.
        joints, frames: what to keep, as in
            :func:`dualkin.bridge.chunked.forward_kinematics_chunked` (at least one kept).
        chunk_size: configurations per block, an int ≥ 1: a numpy q is cut into blocks of
            this many (default 65536), a Dask q is rechunked to it (default: its blocks).
        backend: ``"auto"`` | ``"numba"`` | ``"numpy"``, used on the workers.
        non_unit: policy for non-unit quaternion / (cos, sin) blocks of q.

    Returns:
        :class:`DaskKinematics` (lazy; ``.compute()`` or ``dask.compute`` on its arrays).
    """
    try:
        import dask.array as da
    except ImportError as exc:  # pragma: no cover - dask is in the scale extra
        raise ImportError(
            "forward_kinematics_dask needs dask: pip install 'dualkin[scale]'"
        ) from exc
    from .chunked import _check_chunk_size, _indices

    if chunk_size is not None:
        chunk_size = _check_chunk_size(chunk_size)
    if not isinstance(q, da.Array):
        q = np.asarray(q)
        if q.ndim != 2 or q.shape[1] != dm.nq:
            raise ValueError(f"q must be an array of shape (N, {dm.nq}) for robot"
                             f" '{dm.name}', got shape {q.shape}")
        q = da.from_array(q, chunks=(chunk_size or DEFAULT_BLOCK, -1))
    elif chunk_size is not None:
        q = q.rechunk({0: chunk_size})
    if q.ndim != 2 or q.shape[1] != dm.nq:
        raise ValueError(
            f"q must be a dask array of shape (N, {dm.nq}) for robot '{dm.name}', got {q.shape}"
        )
    if len(q.chunks[1]) != 1:
        q = q.rechunk({1: -1})
    with_v = v is not None
    args = [q]
    if with_v:
        if not isinstance(v, da.Array):
            v = da.from_array(np.asarray(v), chunks=(q.chunks[0], -1))
        if v.shape != (q.shape[0], dm.nv):
            raise ValueError(f"v must have shape ({q.shape[0]}, {dm.nv}), got {v.shape}")
        v = v.rechunk((q.chunks[0], -1))
        args.append(v)
    jsel = _indices(joints, dm.joint_id, dm.njoints, "joints")
    fsel = _indices(frames, dm.frame_id, dm.nframes, "frames")
    if jsel.size + fsel.size == 0:
        raise ValueError("nothing to compute: joints=None and frames=None keep nothing;"
                         " give joints and/or frames")
    width = 14 if with_v else 8
    k = jsel.size + fsel.size
    packed = da.map_blocks(
        _block,
        *args,
        dm=dm,
        jnodes=dm.joint_node[jsel],
        fsel=fsel,
        with_v=with_v,
        backend=backend,
        non_unit=non_unit,
        dtype=np.float64,
        chunks=(q.chunks[0], (k,), (width,)),
        new_axis=2,
        meta=np.empty((0, 0, 0)),
    )
    return DaskKinematics(packed, jsel, fsel, with_v)
