"""Cross-check engine: dual kinematics against Pinocchio on random configurations.

Used by ``dualkin validate``. For one model, :func:`validate_model` draws ``samples``
random configurations (half inside the joint limits, half in ranges widened by 50 % on
each side, see ``dualkin.robots.random_configurations``) and standard-normal velocities,
and compares, chunk by chunk (bounded memory for any ``samples``, 10⁶ and more):

* ``placement``: ``data.oMi`` (joints), ``data.liMi`` and ``data.oMf`` (frames) as
  homogeneous matrices;
* ``twist``: ``data.v`` (LOCAL), ``pin.getVelocity`` in WORLD and LOCAL_WORLD_ALIGNED, and
  ``pin.getFrameVelocity`` of every frame in the three reference frames;
* ``jacobian``: ``pin.computeJointJacobians`` (``nvExtended`` columns), and
  ``pin.getJointJacobian`` / ``pin.getFrameJacobian`` of every joint and frame in the three
  reference frames, on at most ``jacobian_samples`` (default :data:`JACOBIAN_SAMPLES`)
  of the samples: the first ⌈J/2⌉ inside the limits and the first ⌊J/2⌋ outside, so the
  subset is mixed like the whole (all of them when ``samples ≤ jacobian_samples``).

The dual side runs through :func:`dualkin.bridge.chunked.forward_kinematics_chunked`
(the compiled kernel by default, joint *and* frame placements and LOCAL twists computed in
it; ``backend="numpy"`` checks the numpy reference instead); the configurations are drawn
chunk by chunk (:class:`_Samples`: blocks of :data:`SAMPLE_BLOCK`, seeded per block, so any
chunk size sees the same samples), and Pinocchio's values come from a Python loop over the
configurations of each chunk (that loop is the truth, and the cost: about 0.25 ms per panda
configuration). Memory is bounded by :data:`CHUNK_BYTES` per chunk, whatever ``samples``.

Errors are *scale-relative*: for each object (one matrix, one twist, one Jacobian) the
max-norm of the difference divided by max(1, max-norm of Pinocchio's value), the worst
over all objects and samples (a NaN anywhere stays NaN, and fails). A model passes when
placements are ≤ ``placement_tol`` (1e-12) and twists and Jacobians ≤ ``velocity_tol``
(1e-11).
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from .model import DualModel

__all__ = [
    "CHUNK_BYTES",
    "JACOBIAN_SAMPLES",
    "PLACEMENT_TOL",
    "SAMPLE_BLOCK",
    "VELOCITY_TOL",
    "ValidationReport",
    "resolve_backend",
    "validate_model",
    "validate_robot",
    "validation_targets",
    "validate_many",
    "format_table",
    "method_note",
    "write_json",
]

#: default tolerance of placements (scale-relative)
PLACEMENT_TOL = 1e-12
#: default tolerance of twists and Jacobians (scale-relative)
VELOCITY_TOL = 1e-11
#: Jacobians are checked on at most this many samples by default (they cost ~10× more)
JACOBIAN_SAMPLES = 1000
#: memory budget of one chunk (kernel buffers, both sides' values, the differences)
CHUNK_BYTES = 128 * 2**20
#: configurations are drawn in blocks of this many, block g from ``default_rng([seed, g])``
#: (block 0 from ``default_rng(seed)``: up to this many samples, the draw is the historical one)
SAMPLE_BLOCK = 4096

_GROUP = {
    "placement": ("oMi", "liMi", "oMf"),
    "twist": ("v_local", "v_world", "v_lwa", "vf_local", "vf_world", "vf_lwa"),
    "jacobian": ("J_all", "J_local", "J_world", "J_lwa", "Jf_local", "Jf_world", "Jf_lwa"),
}
_REF_NAMES = ("local", "world", "lwa")


@dataclass
class ValidationReport:
    """Outcome of validating one model; ``status`` is ``ok``, ``FAIL``, ``skipped`` or ``error``.

    ``backend`` is the dual side that was checked (``numba`` kernel or ``numpy``
    reference), ``chunk_size`` / ``chunks`` how the samples were split, and
    ``jacobian_samples`` on how many of them the Jacobians were checked (0: not checked).
    """

    name: str
    status: str = "ok"
    reason: str = ""
    nq: int = 0
    nv: int = 0
    njoints: int = 0
    nframes: int = 0
    samples: int = 0
    errors: dict = field(default_factory=dict)
    placement_tol: float = PLACEMENT_TOL
    velocity_tol: float = VELOCITY_TOL
    seconds_load: float = 0.0
    seconds_dual: float = 0.0
    seconds_pinocchio: float = 0.0
    seconds_total: float = 0.0
    backend: str = ""
    chunk_size: int = 0
    chunks: int = 0
    jacobian_samples: int = 0

    @property
    def passed(self) -> bool:
        """True for ``ok`` and ``skipped`` (a skip is reported, not a failure)."""
        return self.status in ("ok", "skipped")

    def group_error(self, group: str) -> float:
        """Worst error of ``placement``, ``twist`` or ``jacobian``."""
        vals = [self.errors[k] for k in _GROUP[group] if k in self.errors]
        return float(np.max(vals)) if vals else float("nan")

    def as_dict(self) -> dict:
        out = asdict(self)
        out["passed"] = self.passed
        out["max_errors"] = {g: self.group_error(g) for g in _GROUP}
        return out


def _rel(diff: np.ndarray, ref: np.ndarray, axes) -> np.ndarray:
    """Scale-relative error per object: max|diff| / max(1, max|ref|) over ``axes``."""
    return np.max(np.abs(diff), axis=axes) / np.maximum(1.0, np.max(np.abs(ref), axis=axes))


def _accumulate(errors: dict, key: str, mine: np.ndarray, ref: np.ndarray) -> None:
    """errors[key] = worst so far of the scale-relative error of this chunk (NaN sticks)."""
    if mine.size == 0:
        e = 0.0
    else:
        axes = (-2, -1) if key.startswith(("o", "l", "J")) else (-1,)
        e = float(np.max(_rel(mine - ref, ref, axes)))
    prev = errors.get(key)
    errors[key] = e if prev is None else float(np.max([prev, e]))


def resolve_backend(backend: str | None) -> str:
    """``numba`` or ``numpy`` for ``backend`` (``auto``/None: the kernel when numba imports).

    Unlike the FK entry points, ``auto`` here does not depend on the batch size: validation
    checks the kernel whenever there is one. Raises ValueError for an unknown name and
    ImportError (with the install hint) for ``numba`` without numba.
    """
    from .engine import resolve_backend as engine_backend

    return engine_backend("auto" if backend is None else backend)


class _Samples:
    """The ``n`` validation inputs ``(Q, V)``, drawn on demand by rows, the same for any chunking.

    Rows ``[0, k_in)`` are inside the joint limits, ``[k_in, n)`` (``n // 2`` of them when
    ``outside_limits``) in the widened ranges. They are drawn in blocks of
    :data:`SAMPLE_BLOCK` rows; block g comes from its own generator (``default_rng(seed)``
    for g = 0, ``default_rng([seed, g])`` after), which draws its inside rows, then its
    outside rows, then its velocities. The blocks of the last request are kept, so the
    q and v of one chunk (and a chunk that starts inside the previous one's last block)
    draw nothing twice.
    """

    def __init__(self, model, n: int, seed: int, outside_limits: bool, block: int = SAMPLE_BLOCK):
        self.model = model
        self.n = int(n)
        self.seed = seed
        self.k_in = self.n - self.n // 2 if outside_limits else self.n
        self.block = int(block)
        self._blocks: dict = {}
        self._last = None

    def _draw(self, g: int):
        from ..robots import random_configurations, random_velocities

        a, b = g * self.block, min((g + 1) * self.block, self.n)
        n_in = max(0, min(b, self.k_in) - a)
        rng = np.random.default_rng(self.seed if g == 0 else [self.seed, g])
        parts = [random_configurations(self.model, n_in, rng=rng)]
        if b - a - n_in:
            parts.append(
                random_configurations(self.model, b - a - n_in, rng=rng, outside_limits=True)
            )
        Q = np.concatenate(parts, axis=0)
        V = random_velocities(self.model, b - a, rng=rng)
        return Q, V

    def rows(self, a: int, b: int):
        """``(Q[a:b], V[a:b])``."""
        if self._last is not None and self._last[0] == (a, b):
            return self._last[1]
        if not 0 <= a <= b <= self.n:
            raise ValueError(f"rows [{a}, {b}) outside [0, {self.n})")
        if a == b:
            return np.empty((0, self.model.nq)), np.empty((0, self.model.nv))
        g0, g1 = a // self.block, (b - 1) // self.block
        blocks = {g: self._blocks.get(g) or self._draw(g) for g in range(g0, g1 + 1)}
        self._blocks = blocks
        lo = a - g0 * self.block
        Q = np.concatenate([blocks[g][0] for g in blocks], axis=0)[lo : lo + b - a]
        V = np.concatenate([blocks[g][1] for g in blocks], axis=0)[lo : lo + b - a]
        self._last = ((a, b), (Q, V))
        return Q, V

    def q(self, a: int, b: int) -> np.ndarray:
        return self.rows(a, b)[0]

    def v(self, a: int, b: int) -> np.ndarray:
        return self.rows(a, b)[1]


def _jacobian_rows(n: int, k_in: int, count: int):
    """(n_first, offset): Jacobian sample i is row i for i < n_first, else offset + i − n_first.

    The first ⌈count/2⌉ rows inside the limits and the first ⌊count/2⌋ outside (all rows
    when ``count == n``; only inside rows when every row is inside).
    """
    if k_in >= n:
        return count, 0
    return count - count // 2, k_in


class _SubsetSamples:
    """Rows of :class:`_Samples` through :func:`_jacobian_rows` (the Jacobian subset)."""

    def __init__(self, samples: _Samples, count: int):
        self.samples = samples
        self.n = count
        self.first, self.offset = _jacobian_rows(samples.n, samples.k_in, count)

    def q(self, a: int, b: int) -> np.ndarray:
        f, o = self.first, self.offset
        parts = []
        if a < f:
            parts.append(self.samples.q(a, min(b, f)))
        if b > f:
            s = max(a, f)
            parts.append(self.samples.q(o + s - f, o + b - f))
        return parts[0] if len(parts) == 1 else np.concatenate(parts, axis=0)


def _chunk_bytes_per_configuration(dm: DualModel) -> int:
    """Bytes one configuration of a placement/twist chunk needs, both sides, estimated."""
    nj, nf = dm.njoints, dm.nframes
    kernel = 8 * 14 * (dm.n_nodes + nf) + 16 * (dm.nq + dm.nv)
    values = 16 * (2 * nj + nf) + 18 * (nj + nf)  # doubles per side
    return kernel + 4 * 8 * values  # ours, theirs, temporaries of the conversions and errors


def _jacobian_bytes_per_configuration(dm: DualModel, nv_ext: int) -> int:
    per = 6 * nv_ext + 18 * (dm.njoints - 1 + dm.nframes) * dm.nv  # doubles per side
    return 4 * 8 * per


def _chunk_size(per_configuration: int, budget: int, n: int, smallest: int) -> int:
    c = budget // max(1, per_configuration)
    if c >= 512:
        c = (c // 256) * 256  # whole kernel blocks
    return int(max(1, min(n, max(smallest, min(c, 65536)))))


def _bar(progress, total: int, desc: str):
    """``update(done)`` for ``progress`` (None/False, True: a tqdm bar, or ``f(done, total)``)."""
    if progress is None or progress is False:
        return None, None
    if callable(progress):
        return (lambda done: progress(done, total)), None
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover - tqdm is in the fast extra
        import warnings

        warnings.warn("progress=True needs tqdm (pip install tqdm); running without a bar",
                      stacklevel=3)
        return None, None
    bar = tqdm(total=total, desc=desc, unit="cfg", unit_scale=True, leave=False,
               file=sys.stderr)
    return (lambda done: bar.update(done - bar.n)), bar


def _pinocchio_kinematics(pin, model, data, Q, V, nj: int, nf: int):
    """Pinocchio's placements ``(m, 2nj + nf, 4, 4)`` [oMi | liMi | oMf] and twists
    ``(m, 3nj + 3nf, 6)`` [getVelocity LOCAL, WORLD, LWA | getFrameVelocity …] of each row.

    The loop over configurations is the reference (Pinocchio has no batched FK). One list
    per configuration written into the chunk's arrays is ~1.7× faster than item writes;
    keeping the ``Motion.vector`` views longer is slower (each holds its Motion alive).
    """
    fk, ufp = pin.forwardKinematics, pin.updateFramePlacements
    gv, gfv = pin.getVelocity, pin.getFrameVelocity
    refs = (pin.LOCAL, pin.WORLD, pin.LOCAL_WORLD_ALIGNED)
    J, F = range(nj), range(nf)
    m = len(Q)
    H = np.empty((m, 2 * nj + nf, 4, 4))
    T = np.empty((m, 3 * (nj + nf), 6))
    for s in range(m):
        fk(model, data, Q[s], V[s])
        ufp(model, data)
        H[s] = [M.homogeneous for M in data.oMi.tolist() + data.liMi.tolist() + data.oMf.tolist()]
        T[s] = ([gv(model, data, i, r).vector for r in refs for i in J]
                + [gfv(model, data, f, r).vector for r in refs for f in F])
    return H, T


def _dual_kinematics(result) -> dict:
    """Our side of one chunk, keyed as :data:`_GROUP`, from a ``KinematicsResult``."""
    ours = {
        "oMi": result.placements.homogeneous(),
        "liMi": result.parent_placements.homogeneous(),
        "oMf": result.frame_placements.homogeneous(),
    }
    for rn in _REF_NAMES:
        ref = "local_world_aligned" if rn == "lwa" else rn
        ours[f"v_{rn}"] = result.joint_twists(ref).vector6()
        ours[f"vf_{rn}"] = result.frame_twists(ref).vector6()
    return ours


def _sink(n: int, k: int, width: int) -> np.ndarray:
    """A writeable ``(n, k, width)`` view of one ``(k, width)`` row (stride 0 on axis 0).

    The chunked driver keeps every frame placement it computes in an ``(N, k, 8)`` output;
    validation only needs them per chunk (through ``reduce``), so they are "kept" here, in
    constant memory.
    """
    base = np.empty((1, k, width))
    return np.lib.stride_tricks.as_strided(base, shape=(n, k, width),
                                           strides=(0,) + base.strides[1:], writeable=True)


def validate_model(
    model,
    name: str | None = None,
    *,
    samples: int = 100,
    seed: int = 0,
    outside_limits: bool = True,
    placement_tol: float = PLACEMENT_TOL,
    velocity_tol: float = VELOCITY_TOL,
    jacobians: bool = True,
    jacobian_samples: int | None = JACOBIAN_SAMPLES,
    backend: str = "auto",
    chunk_size: int | None = None,
    chunk_bytes: int = CHUNK_BYTES,
    progress=None,
) -> ValidationReport:
    """Cross-check placements, twists and Jacobians of ``model`` against Pinocchio.

    Args:
        model: a ``pin.Model``.
        name: label of the report (default ``model.name``).
        samples: number of random configurations (≥ 1); any number, in bounded memory.
        seed: seed of the random generator (see :class:`_Samples`).
        outside_limits: draw half of the configurations outside the joint limits.
        placement_tol, velocity_tol: pass thresholds (scale-relative).
        jacobians: also check the Jacobians (the slowest part).
        jacobian_samples: check the Jacobians on at most this many samples (half inside,
            half outside the limits, see :func:`_jacobian_rows`); None: on all.
        backend: dual side to check: ``"numba"`` (the kernel), ``"numpy"`` (the
            reference) or ``"auto"`` (the kernel when numba imports).
        chunk_size: configurations per chunk (default: from ``chunk_bytes`` and the model's
            size, 256 … 65536); errors do not depend on it.
        chunk_bytes: memory budget of one chunk when ``chunk_size`` is None.
        progress: True for a tqdm bar on stderr, or a callable ``progress(done, total)``
            (``total`` = samples + Jacobian samples).

    Returns:
        a :class:`ValidationReport` (``status`` ``ok`` or ``FAIL``; exceptions propagate).
    """
    import pinocchio as pin

    from .chunked import forward_kinematics_chunked

    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise ValueError(f"samples must be an int ≥ 1, got {samples!r}")
    if jacobian_samples is not None and (
        isinstance(jacobian_samples, bool) or not isinstance(jacobian_samples, (int, np.integer))
        or jacobian_samples < 1
    ):
        raise ValueError(f"jacobian_samples must be an int ≥ 1 or None, got {jacobian_samples!r}")
    if chunk_size is not None and (
        isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer))
        or chunk_size < 1
    ):
        raise ValueError(f"chunk_size must be an int ≥ 1 or None, got {chunk_size!r}")
    resolved = resolve_backend(backend)
    samples = int(samples)
    t_start = time.perf_counter()
    dm = DualModel(model, name)
    nj, nf = dm.njoints, dm.nframes
    n_jac = 0
    if jacobians:
        n_jac = samples if jacobian_samples is None else min(samples, int(jacobian_samples))
    rep = ValidationReport(
        name=name or dm.name,
        nq=dm.nq,
        nv=dm.nv,
        njoints=nj,
        nframes=nf,
        samples=samples,
        placement_tol=placement_tol,
        velocity_tol=velocity_tol,
        backend=resolved,
        jacobian_samples=n_jac,
    )
    if chunk_size is None:
        chunk_size = _chunk_size(_chunk_bytes_per_configuration(dm), chunk_bytes, samples, 64)
    rep.chunk_size = int(chunk_size)
    inputs = _Samples(model, samples, seed, outside_limits)
    data = model.createData()
    update, bar = _bar(progress, samples + n_jac, rep.name)
    errors: dict = {}
    clock = {"dual": 0.0, "pin": 0.0}

    def check_chunk(result, a, b):
        t0 = time.perf_counter()
        ours = _dual_kinematics(result)
        t1 = time.perf_counter()
        Q, V = inputs.rows(a, b)
        H, T = _pinocchio_kinematics(pin, model, data, Q, V, nj, nf)
        t2 = time.perf_counter()
        clock["dual"] += t1 - t0
        clock["pin"] += t2 - t1
        theirs = {"oMi": H[:, :nj], "liMi": H[:, nj : 2 * nj], "oMf": H[:, 2 * nj :]}
        for k, rn in enumerate(_REF_NAMES):
            theirs[f"v_{rn}"] = T[:, k * nj : (k + 1) * nj]
            theirs[f"vf_{rn}"] = T[:, 3 * nj + k * nf : 3 * nj + (k + 1) * nf]
        for key, mine in ours.items():
            _accumulate(errors, key, mine, theirs[key])

    try:
        run = forward_kinematics_chunked(
            dm,
            inputs.q,
            inputs.v,
            n=samples,
            joints=None,
            frames="all",
            reduce=check_chunk,
            out={"frame_placements": _sink(samples, nf, 8),
                 "frame_twists": _sink(samples, nf, 6)},
            chunk_size=rep.chunk_size,
            progress=None if update is None else (lambda done, total: update(done)),
            backend=resolved,
        )
        rep.chunks = run.chunks
        seconds_dual = run.seconds_fk + clock["dual"]
        seconds_pin = clock["pin"]
        if n_jac:
            if bar is not None:
                bar.set_description(f"{rep.name} Jacobians")
            sec_dual, sec_pin = _check_jacobians(
                pin, model, dm, _SubsetSamples(inputs, n_jac), errors, resolved, chunk_bytes,
                None if update is None else (lambda done, total: update(samples + done)),
            )
            seconds_dual += sec_dual
            seconds_pin += sec_pin
    finally:
        if bar is not None:
            bar.close()
    rep.errors = errors
    rep.seconds_dual = seconds_dual
    rep.seconds_pinocchio = seconds_pin
    bad = [
        k
        for k, e in rep.errors.items()
        if not (e <= (placement_tol if k in _GROUP["placement"] else velocity_tol))
    ]
    if bad:
        rep.status = "FAIL"
        rep.reason = "exceeds tolerance: " + ", ".join(f"{k} {rep.errors[k]:.2e}" for k in bad)
    rep.seconds_total = time.perf_counter() - t_start
    return rep


def _stack(items: list, shape: tuple) -> np.ndarray:
    """``np.stack(items, axis=1)`` of ``shape`` (also for no items)."""
    return np.stack(items, axis=1) if items else np.empty(shape)


def _check_jacobians(pin, model, dm, subset, errors, backend, chunk_bytes, progress):
    """Jacobians of ``subset`` through the chunked driver, against Pinocchio's; seconds."""
    from .chunked import forward_kinematics_chunked

    nj, nf, nv = dm.njoints, dm.nframes, dm.nv
    nv_ext = int(getattr(model, "nvExtended", nv))
    refs = (pin.LOCAL, pin.WORLD, pin.LOCAL_WORLD_ALIGNED)
    data = model.createData()
    per = _jacobian_bytes_per_configuration(dm, nv_ext)
    chunk = _chunk_size(per, chunk_bytes, subset.n, 1)
    clock = {"dual": 0.0, "pin": 0.0}

    def check_chunk(result, a, b):
        t0 = time.perf_counter()
        ours = {"J_all": result.joint_jacobians(extended=True)}
        for r, rn in zip(refs, _REF_NAMES):
            ours[f"J_{rn}"] = _stack([result.joint_jacobian(j, r) for j in range(1, nj)],
                                     (b - a, nj - 1, 6, nv))
            ours[f"Jf_{rn}"] = _stack([result.frame_jacobian(f, r) for f in range(nf)],
                                      (b - a, nf, 6, nv))
        t1 = time.perf_counter()
        theirs = {k: np.empty_like(x) for k, x in ours.items()}
        for s, q in enumerate(subset.q(a, b)):
            theirs["J_all"][s] = pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            for r, rn in zip(refs, _REF_NAMES):
                for j in range(1, nj):
                    theirs[f"J_{rn}"][s, j - 1] = pin.getJointJacobian(model, data, j, r)
                for f in range(nf):
                    theirs[f"Jf_{rn}"][s, f] = pin.getFrameJacobian(model, data, f, r)
        t2 = time.perf_counter()
        clock["dual"] += t1 - t0
        clock["pin"] += t2 - t1
        for key, mine in ours.items():
            _accumulate(errors, key, mine, theirs[key])

    run = forward_kinematics_chunked(
        dm, subset.q, n=subset.n, joints=None, frames=None, reduce=check_chunk,
        chunk_size=chunk, progress=progress, backend=backend,
    )
    return run.seconds_fk + clock["dual"], clock["pin"]


def validate_robot(label: str, *, mimic: bool = False, **kwargs) -> ValidationReport:
    """Load ``label`` with ``dualkin.robots.load(label, mimic=mimic, geometry=False)`` and validate.

    A robot that this Pinocchio cannot load (cassie without SDFormat; a mimic variant
    Pinocchio cannot build) is reported as ``skipped`` with the reason; an exception in
    the check itself is reported as ``error``.
    """
    from ..robots import load

    name = f"{label}+mimic" if mimic else label
    t0 = time.perf_counter()
    try:
        robot = load(label, mimic=mimic, geometry=False)
    except (RuntimeError, ValueError) as exc:
        if isinstance(exc, ValueError) and "unknown robot name" in str(exc):
            raise
        return ValidationReport(name=name, status="skipped", reason=f"{type(exc).__name__}: {exc}")
    t_load = time.perf_counter() - t0
    try:
        rep = validate_model(robot.model, name, **kwargs)
    except Exception as exc:  # noqa: BLE001 - reported per robot
        return ValidationReport(
            name=name, status="error", reason=f"{type(exc).__name__}: {exc}", seconds_load=t_load
        )
    rep.seconds_load = t_load
    return rep


def validation_targets() -> list[tuple[str, bool]]:
    """(name, mimic) of every model ``validate --all`` checks.

    Every ``example_robot_data`` robot (cassie included: it is reported as skipped where
    Pinocchio has no SDFormat), the mimic variant of each whose URDF has ``<mimic>`` tags,
    every project robot of ``robots/`` (and the mimic variant of ``mimic``) and the
    programmatic ``all_joints`` model.
    """
    from ..robots import PROJECT_FILES, all_example_names, project_file, urdf_mimic_tags
    from ..robots.example import load_example

    out: list[tuple[str, bool]] = []
    for name in all_example_names():
        out.append((name, False))
    for name in all_example_names():
        try:
            source = load_example(name, geometry=False).source
        except Exception:  # noqa: BLE001 - unloadable robots have no mimic variant
            continue
        if source.endswith(".urdf") and urdf_mimic_tags(source):
            out.append((name, True))
    for stem in PROJECT_FILES:
        out.append((stem, False))
        path = project_file(stem)
        if str(path).endswith(".urdf") and urdf_mimic_tags(path):
            out.append((stem, True))
    out.append(("all_joints", False))
    return out


def validate_many(targets, *, progress=None, bar=None, **kwargs) -> list[ValidationReport]:
    """Validate each (name, mimic) of ``targets``; ``progress(report)`` after each.

    ``bar`` is :func:`validate_model`'s ``progress`` (True: a tqdm bar per robot, or a
    callable ``bar(done, total)``); the other keywords go to :func:`validate_model` too.
    """
    reports = []
    for label, mimic in targets:
        rep = validate_robot(label, mimic=mimic, progress=bar, **kwargs)
        reports.append(rep)
        if progress is not None:
            progress(rep)
    return reports


def format_row(rep: ValidationReport, width: int = 30) -> str:
    """One table row: name, status, sizes, max errors per group, seconds."""

    def e(g):
        v = rep.group_error(g)
        return f"{v:9.1e}" if np.isfinite(v) else f"{'-':>9}"

    if rep.status in ("skipped", "error"):
        return f"{rep.name:<{width}} {rep.status:<7} {rep.reason}"
    t = rep.seconds_load + rep.seconds_total
    return (
        f"{rep.name:<{width}} {rep.status:<7} {rep.nq:4d} {rep.nv:4d} {rep.njoints:4d}"
        f" {rep.nframes:5d} {_count(rep.samples):>5} {e('placement')} {e('twist')} {e('jacobian')}"
        f" {rep.seconds_dual:7.3f} {rep.seconds_pinocchio:7.3f} {t:7.2f}"
    )


def _count(k: int) -> str:
    """``k`` in at most 5 characters: exact below 10⁵, then ``200k``, ``1M``, ``1.25M``."""
    if k < 100_000:
        return str(k)
    if k < 1_000_000:
        return f"{k / 1e3:.0f}k"
    return f"{k / 1e6:.3g}M" if k < 1_000_000_000 else f"{k:.0e}"


def format_header(width: int = 30) -> str:
    return (
        f"{'robot':<{width}} {'status':<7} {'nq':>4} {'nv':>4} {'nj':>4} {'nfr':>5} {'K':>5}"
        f" {'placement':>9} {'twist':>9} {'jacobian':>9} {'dual s':>7} {'pin s':>7} {'total s':>7}"
    )


def format_table(reports, width: int = 30) -> str:
    """The whole table (header, rows, a summary line)."""
    lines = [format_header(width)] + [format_row(r, width) for r in reports]
    lines.append(summary(reports))
    return "\n".join(lines)


def method_note(reports) -> str:
    """One line on how the checked rows were computed: backend, chunks, Jacobian samples."""
    ran = [r for r in reports if r.status in ("ok", "FAIL")]
    if not ran:
        return ""
    backends = sorted({r.backend for r in ran})
    dual = " / ".join({"numba": "numba kernel", "numpy": "numpy reference"}.get(b, b)
                      for b in backends)
    chunk = max(r.chunk_size for r in ran)
    jac = sorted({(r.jacobian_samples, r.samples) for r in ran})
    if all(j == 0 for j, _ in jac):
        jtext = "Jacobians not checked"
    elif all(j == k for j, k in jac):
        jtext = "Jacobians on every sample"
    else:
        most = max(j for j, _ in jac)
        jtext = f"Jacobians on the first min(K, {most}) samples (half inside, half outside)"
    return f"dual side: {dual}, in chunks of ≤ {chunk} configurations; {jtext}"


def summary(reports) -> str:
    counts = {s: sum(r.status == s for r in reports) for s in ("ok", "FAIL", "skipped", "error")}
    return (
        f"{len(reports)} models: {counts['ok']} ok, {counts['FAIL']} FAIL, "
        f"{counts['skipped']} skipped, {counts['error']} error"
    )


def write_json(reports, path) -> None:
    """Write the reports as JSON (a list of :meth:`ValidationReport.as_dict`)."""
    with open(path, "w", encoding="utf-8") as fh:
        json.dump([r.as_dict() for r in reports], fh, indent=2, default=float)
        fh.write("\n")


# --- single-configuration references for ``dualkin fk`` (keeps Pinocchio inside the bridge) ---
def default_configuration(model) -> tuple[np.ndarray, str]:
    """(q, label): the model's first reference configuration, else Pinocchio's neutral."""
    import pinocchio as pin

    refs = list(model.referenceConfigurations)
    for entry in refs:
        q = np.array(entry.data(), dtype=np.float64)
        if q.shape == (model.nq,):
            return q, f"reference configuration '{entry.key()}'"
    return np.array(pin.neutral(model)), "neutral"


def neutral_configuration(model) -> np.ndarray:
    """Pinocchio's neutral configuration ``(nq,)``."""
    import pinocchio as pin

    return np.array(pin.neutral(model))


def pinocchio_frame_reference(model, q, frame: int, v=None) -> dict:
    """Pinocchio's view of one frame at one configuration, for side-by-side printing.

    Returns ``{"homogeneous": (4, 4) data.oMf[frame], "action": (6, 6) oMf.action,
    "velocity": {"local"|"world"|"local_world_aligned": (6,) [v, ω]} or None}``.
    """
    import pinocchio as pin

    data = model.createData()
    if v is None:
        pin.forwardKinematics(model, data, q)
    else:
        pin.forwardKinematics(model, data, q, v)
    pin.updateFramePlacements(model, data)
    M = data.oMf[frame]
    out = {"homogeneous": np.array(M.homogeneous), "action": np.array(M.action), "velocity": None}
    if v is not None:
        out["velocity"] = {
            name: np.array(pin.getFrameVelocity(model, data, frame, ref).vector)
            for name, ref in (
                ("local", pin.LOCAL),
                ("world", pin.WORLD),
                ("local_world_aligned", pin.LOCAL_WORLD_ALIGNED),
            )
        }
    return out


def pinocchio_exp6(alpha) -> np.ndarray:
    """``pin.exp6`` of the dual Euler vector α + εα⁰ (``DualVector``), as a (4, 4) matrix."""
    import pinocchio as pin

    vec = np.concatenate([np.asarray(alpha.dual, dtype=np.float64), np.asarray(alpha.real)])
    return np.array(pin.exp6(pin.Motion(vec)).homogeneous)
