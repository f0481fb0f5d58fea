"""Chunked batched FK: any number of configurations in bounded memory, with a progress bar.

:func:`forward_kinematics_chunked` is a thin loop over ``dm.forward_kinematics(q, v,
data=data)`` with one :class:`~dualkin.bridge.data.DualData` for the chunk, over

* an array of configurations ``(N, nq)`` (a ``np.memmap`` is read chunk by chunk), or
* a *sampler* ``q(start, stop) -> (stop − start, nq)`` with ``n=N``, so that the
  configurations never exist all at once (workspace sampling, 10⁷-pose data sets),

and keeps only what is asked for: the placements (unit dual quaternions
``[r_w, r_x, r_y, r_z, s_w, s_x, s_y, s_z]``) and LOCAL twists (ω, v) of chosen joints or
frames, as ``(N, k, 8)`` / ``(N, k, 6)`` arrays (optionally written into arrays the caller
gives, e.g. memmaps), and/or whatever a callback ``reduce(result, start, stop)`` returns
per chunk (``result`` is a :class:`~dualkin.bridge.result.KinematicsResult` over the chunk
whose buffers are reused for the next chunk: copy what you keep).

Memory: the chunk's DualData is allocated once per run; its size is bounded by
``chunk_bytes`` (default 64 MB, :func:`default_chunk_size`). Peak memory is that, one chunk
of q (and v), plus the outputs asked for (``N·k·8·8`` bytes for k placements).

A bad entry of q or v raises the error of the batched call with the chunk's range in
front, and a non-unit block of q gets its warning (or error) the same way; the rows in
the message are global (``q[4321, 2]`` is row 4321 of the whole q, whatever the chunk).
The Dask driver (:mod:`dualkin.bridge.distributed`) shares these checks and messages:
``chunk_size`` an int ≥ 1, ``joints``/``frames`` not empty lists, global row numbers.

``progress=True`` shows a tqdm bar (``pip install tqdm``, in the ``fast`` extra) over the
configurations; ``progress`` may also be a callable ``progress(done, total)``.
"""

from __future__ import annotations

import re
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .model import DualModel, NonUnitConfigurationWarning

__all__ = ["ChunkedResult", "default_chunk_size", "forward_kinematics_chunked",
           "DEFAULT_CHUNK_BYTES"]

#: default budget of the reused per-chunk buffers
DEFAULT_CHUNK_BYTES = 64 * 2**20


def _bytes_per_configuration(dm: DualModel, with_v: bool, frames: bool) -> int:
    rows = 8 + (6 if with_v else 0)
    per = dm.n_nodes * rows + (dm.nframes * rows if frames else 0) + dm.nq + dm.nv
    return 8 * per


def default_chunk_size(dm: DualModel, with_v: bool = True, frames: bool = False,
                       chunk_bytes: int = DEFAULT_CHUNK_BYTES) -> int:
    """Configurations per chunk so that the reused buffers stay within ``chunk_bytes``.

    A multiple of 4096 between 4096 and 262144 (a chunk of a few thousand keeps the
    per-call overhead below 1 %).
    """
    c = chunk_bytes // max(1, _bytes_per_configuration(dm, with_v, frames))
    return int(min(262144, max(4096, (c // 4096) * 4096)))


@dataclass
class ChunkedResult:
    """What :func:`forward_kinematics_chunked` kept.

    Attributes:
        n: number of configurations.
        joints, frames: indices of the kept joints / frames.
        joint_placements: ``(n, len(joints), 8)`` [r; s] (w, x, y, z), == ``data.oMi``.
        joint_twists: ``(n, len(joints), 6)`` LOCAL (ω, v) (with v), == ``data.v``.
        frame_placements: ``(n, len(frames), 8)`` == ``data.oMf``.
        frame_twists: ``(n, len(frames), 6)`` LOCAL, == ``getFrameVelocity(LOCAL)``.
        reduced: the list of ``reduce`` return values, one per chunk.
        chunk_size, chunks, backend, seconds (wall time of the whole run),
        seconds_fk (time inside the FK calls only).
    """

    n: int
    joints: np.ndarray
    frames: np.ndarray
    joint_placements: np.ndarray | None = None
    joint_twists: np.ndarray | None = None
    frame_placements: np.ndarray | None = None
    frame_twists: np.ndarray | None = None
    reduced: list = field(default_factory=list)
    chunk_size: int = 0
    chunks: int = 0
    backend: str = ""
    seconds: float = 0.0
    seconds_fk: float = 0.0


def _indices(sel, lookup, count: int, what: str) -> np.ndarray:
    """Indices of ``joints=`` / ``frames=``: ``"all"``, a name/index, a non-empty list of
    them, or None (nothing). An empty list is an error, not a silent nothing."""
    if sel is None:
        return np.zeros(0, dtype=np.int64)
    if isinstance(sel, str) and sel == "all":
        return np.arange(count, dtype=np.int64)
    if isinstance(sel, (str, int, np.integer)):
        sel = [sel]
    if len(sel) == 0:
        raise ValueError(f"{what} must be 'all', a name/index, a non-empty list of them or None,"
                         f" got an empty {type(sel).__name__}")
    out = np.array([lookup(s) for s in sel], dtype=np.int64)
    if out.ndim != 1:
        raise ValueError(f"{what} must be 'all', a name/index or a list of them, got {sel!r}")
    return out


def _check_chunk_size(chunk_size) -> int:
    """``chunk_size`` as an int ≥ 1, or a ``ValueError`` (both drivers)."""
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) \
            or chunk_size < 1:
        raise ValueError(f"chunk_size must be an int >= 1, got {chunk_size!r}")
    return int(chunk_size)


#: what ``out=`` may hold
OUT_KEYS = ("joint_placements", "joint_twists", "frame_placements", "frame_twists")


def _check_out(out) -> dict:
    """``out=`` as a dict, or a ``TypeError``/``ValueError`` naming what came."""
    if out is None:
        return {}
    if not isinstance(out, Mapping):
        what = f"a {type(out).__name__}" + (f" of {len(out)} items" if hasattr(out, "__len__")
                                             else "")
        raise TypeError(f"out must be a dict {{key: array}} with keys among {OUT_KEYS},"
                        f" got {what}")
    unknown = [k for k in out if k not in OUT_KEYS]
    if unknown:
        raise ValueError(f"out has unknown keys {unknown}; expected keys among {OUT_KEYS}")
    return dict(out)


def _source(x, n, name: str, width: int, dm: DualModel):
    """(n, fetch(start, stop)) for an array or a sampler."""
    if x is None:
        return n, None
    if callable(x):
        if n is None:
            raise ValueError(f"{name} is a sampler {name}(start, stop): give n=, the number of"
                             " configurations")
        return int(n), x
    arr = x
    if not hasattr(arr, "shape") or arr.ndim != 2 or arr.shape[1] != width:
        shape = getattr(arr, "shape", None)
        raise ValueError(
            f"{name} must be an array of shape (N, {width}) for robot '{dm.name}' or a sampler"
            f" {name}(start, stop), got shape {shape}"
        )
    if n is not None and int(n) != arr.shape[0]:
        raise ValueError(f"n={n} but {name} has {arr.shape[0]} rows")
    return arr.shape[0], (lambda a, b: arr[a:b])


def _progress_bar(progress, total: int):
    if progress is None or progress is False:
        return None, None
    if callable(progress):
        return None, progress
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover - tqdm is in the fast extra
        import warnings

        warnings.warn("progress=True needs tqdm (pip install tqdm); running without a bar",
                      stacklevel=3)
        return None, None
    bar = tqdm(total=total, unit="cfg", unit_scale=True, desc="dual FK", leave=False)
    return bar, None


def _put_kept(dst: np.ndarray, rows: np.ndarray) -> None:
    """``dst[t, k, c] = rows[k, c, t]``: kept objects of a chunk, (k, comps, m) → (m, k, comps)."""
    dst[...] = np.moveaxis(rows, -1, 0)


def _bad_chunk(name: str, a: int, b: int, x) -> None:
    raise ValueError(f"{name}({a}, {b}) must give an array of {b - a} rows (m, n{name}),"
                     f" got shape {x.shape}")


def forward_kinematics_chunked(
    dm: DualModel,
    q,
    v=None,
    *,
    n: int | None = None,
    joints="all",
    frames=None,
    reduce=None,
    out: dict | None = None,
    chunk_size: int | None = None,
    chunk_bytes: int = DEFAULT_CHUNK_BYTES,
    progress=None,
    backend: str = "auto",
    non_unit: str = "warn",
) -> ChunkedResult:
    """Batched dual FK (and LOCAL twists with ``v``) over N configurations, chunk by chunk.

    Args:
        dm: the :class:`~dualkin.bridge.model.DualModel`.
        q: configurations ``(N, nq)`` (array or memmap) or a sampler ``q(start, stop)``
            returning ``(stop − start, nq)`` (then ``n`` is required).
        v: velocities, the same way (``(N, nv)`` or ``v(start, stop)``), or None.
        n: number of configurations (needed with samplers).
        joints: joints whose placements (and twists) are kept: ``"all"`` (default), a
            name/index, a non-empty list, or None (an empty list raises ``ValueError``).
        frames: frames to keep likewise (default None). With neither joints nor frames
            kept, ``reduce`` is required (else ``ValueError``: nothing to compute).
        reduce: optional ``reduce(result, start, stop)`` called per chunk with the chunk's
            :class:`~dualkin.bridge.result.KinematicsResult` (its buffers are reused: copy
            what you keep); return values are collected in ``ChunkedResult.reduced``.
        out: optional dict of preallocated outputs (``"joint_placements"``,
            ``"joint_twists"``, ``"frame_placements"``, ``"frame_twists"``) of the shapes
            above, e.g. ``np.memmap`` files for results larger than memory. Another type
            raises ``TypeError``; an unknown key, a wrong shape or an output that is not
            computed (twists without ``v``) raises ``ValueError``.
        chunk_size: configurations per chunk, ≥ 1 (default :func:`default_chunk_size`).
        chunk_bytes: memory budget of the reused buffers when ``chunk_size`` is None.
        progress: True for a tqdm bar, or a callable ``progress(done, total)``.
        backend: ``"auto"`` | ``"numba"`` | ``"numpy"``.
        non_unit: policy for non-unit quaternion / (cos, sin) blocks of q.

    Returns:
        :class:`ChunkedResult`.
    """
    from .engine import resolve_backend

    t_start = time.perf_counter()
    N, fetch_q = _source(q, n, "q", dm.nq, dm)
    Nv, fetch_v = _source(v, N, "v", dm.nv, dm)
    if fetch_v is not None and Nv != N:
        raise ValueError(f"q has {N} configurations but v has {Nv}")
    with_v = fetch_v is not None
    jsel = _indices(joints, dm.joint_id, dm.njoints, "joints")
    fsel = _indices(frames, dm.frame_id, dm.nframes, "frames")
    if jsel.size + fsel.size == 0 and reduce is None:
        raise ValueError("nothing to compute: joints=None and frames=None keep nothing;"
                         " give joints, frames and/or reduce")
    if chunk_size is None:
        chunk_size = default_chunk_size(dm, with_v, fsel.size > 0, chunk_bytes)
    chunk_size = _check_chunk_size(chunk_size)
    out = _check_out(out)
    resolved = resolve_backend(backend)
    res = ChunkedResult(n=N, joints=jsel, frames=fsel, chunk_size=chunk_size, backend=resolved)

    def alloc(key, k, width, wanted):
        if not wanted or k == 0:
            if key in out:
                why = "v is None (no twists are computed)" if k else \
                    f"{key.split('_')[0]}s=None keeps none"
                raise ValueError(f"out[{key!r}] was given but {why}: nothing would be written")
            return None
        arr = out.get(key)
        if arr is None:
            arr = np.empty((N, k, width))
        elif not isinstance(arr, np.ndarray):
            raise TypeError(f"out[{key!r}] must be a float64 numpy array of shape"
                            f" {(N, k, width)}, got a {type(arr).__name__}")
        elif tuple(arr.shape) != (N, k, width):
            raise ValueError(f"out[{key!r}] must have shape {(N, k, width)}, got {arr.shape}")
        elif arr.dtype != np.float64:  # a cast on writing would lose digits silently
            raise ValueError(f"out[{key!r}] must have dtype float64, got {arr.dtype}")
        return arr

    res.joint_placements = alloc("joint_placements", jsel.size, 8, True)
    res.joint_twists = alloc("joint_twists", jsel.size, 6, with_v)
    res.frame_placements = alloc("frame_placements", fsel.size, 8, True)
    res.frame_twists = alloc("frame_twists", fsel.size, 6, with_v)
    jnodes = dm.joint_node[jsel]
    data = dm.create_data(max(1, min(chunk_size, N)), velocities=with_v)
    bar, callback = _progress_bar(progress, N)
    try:
        for a in range(0, N, chunk_size):
            b = min(a + chunk_size, N)
            qc = np.asarray(fetch_q(a, b))
            vc = None if fetch_v is None else np.asarray(fetch_v(a, b))
            if qc.ndim != 2 or qc.shape[0] != b - a:
                _bad_chunk("q", a, b, qc)
            if vc is not None and (vc.ndim != 2 or vc.shape[0] != b - a):
                _bad_chunk("v", a, b, vc)
            t0 = time.perf_counter()
            result = located_forward_kinematics(dm, qc, vc, a, b, "chunk", data=data,
                                                backend=resolved, non_unit=non_unit)
            res.seconds_fk += time.perf_counter() - t0
            m = b - a
            if res.joint_placements is not None:
                _put_kept(res.joint_placements[a:b], result._node_dq[jnodes, :, :m])
            if res.joint_twists is not None:
                _put_kept(res.joint_twists[a:b], result._node_tw[jnodes, :, :m])
            if fsel.size:
                frame_dq, frame_tw = result._frame_rows(with_v)
                _put_kept(res.frame_placements[a:b], frame_dq[fsel])
                if res.frame_twists is not None:
                    _put_kept(res.frame_twists[a:b], frame_tw[fsel])
            if reduce is not None:
                res.reduced.append(reduce(result, a, b))
            res.chunks += 1
            if bar is not None:
                bar.update(b - a)
            if callback is not None:
                callback(b, N)
    finally:
        if bar is not None:
            bar.close()
    res.seconds = time.perf_counter() - t_start
    return res


_ROW = re.compile(r"\b([qv])\[(\d+), ")
_BATCH_INDEX = re.compile(r"batch index \((\d+),\)")


def _global_rows(message: str, a: int) -> str:
    """An engine message about rows of a 2-D piece of q/v starting at global row ``a``,
    with global rows: ``q[321, 2]`` → ``q[4321, 2]``, ``batch index (194,)`` → ``(450,)``."""
    message = _ROW.sub(lambda m: f"{m[1]}[{int(m[2]) + a}, ", message)
    return _BATCH_INDEX.sub(lambda m: f"batch index ({int(m[1]) + a},)", message)


def located_forward_kinematics(dm, qc, vc, a: int, b: int, what: str, **kwargs):
    """``dm.forward_kinematics(qc, vc, **kwargs)`` on rows ``a … b − 1`` of q (a chunk or a
    Dask block): its errors and non-unit warnings name that range and count rows globally."""
    where = f"in the {what} of configurations {a}…{b - 1}"
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", NonUnitConfigurationWarning)
            result = dm.forward_kinematics(qc, vc, **kwargs)
    except (ValueError, TypeError) as exc:
        raise type(exc)(f"{where}: {_global_rows(str(exc), a)}") from exc
    for w in caught:
        if issubclass(w.category, NonUnitConfigurationWarning):
            warnings.warn(f"{where}: {_global_rows(str(w.message), a)}", w.category,
                          stacklevel=3)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return result
