"""Cross-check engine: dual kinematics against Pinocchio on random configurations.

Used by ``dualkin validate``. For one model, :func:`validate_model` draws ``samples``
random configurations (half inside the joint limits, half in ranges widened by 50 % on
each side, see ``dualkin.robots.random_configurations``) and standard-normal velocities,
runs the batched dual FK once and Pinocchio in a loop, and records the largest error of

* ``placement``: ``data.oMi`` (joints), ``data.liMi`` and ``data.oMf`` (frames) as
  homogeneous matrices;
* ``twist``: ``data.v`` (LOCAL), ``pin.getVelocity`` in WORLD and LOCAL_WORLD_ALIGNED, and
  ``pin.getFrameVelocity`` of every frame in the three reference frames;
* ``jacobian``: ``pin.computeJointJacobians`` (``nvExtended`` columns), and
  ``pin.getJointJacobian`` / ``pin.getFrameJacobian`` of every joint and frame in the three
  reference frames.

Errors are *scale-relative*: for each object (one matrix, one twist, one Jacobian) the
max-norm of the difference divided by max(1, max-norm of Pinocchio's value), the worst
over all objects and samples. A model passes when placements are ≤ ``placement_tol``
(1e-12) and twists and Jacobians ≤ ``velocity_tol`` (1e-11).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from .model import DualModel

__all__ = [
    "PLACEMENT_TOL",
    "VELOCITY_TOL",
    "ValidationReport",
    "validate_model",
    "validate_robot",
    "validation_targets",
    "validate_many",
    "format_table",
    "write_json",
]

#: default tolerance of placements (scale-relative)
PLACEMENT_TOL = 1e-12
#: default tolerance of twists and Jacobians (scale-relative)
VELOCITY_TOL = 1e-11

_GROUP = {
    "placement": ("oMi", "liMi", "oMf"),
    "twist": ("v_local", "v_world", "v_lwa", "vf_local", "vf_world", "vf_lwa"),
    "jacobian": ("J_all", "J_local", "J_world", "J_lwa", "Jf_local", "Jf_world", "Jf_lwa"),
}


@dataclass
class ValidationReport:
    """Outcome of validating one model; ``status`` is ``ok``, ``FAIL``, ``skipped`` or ``error``."""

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

    @property
    def passed(self) -> bool:
        """True for ``ok`` and ``skipped`` (a skip is reported, not a failure)."""
        return self.status in ("ok", "skipped")

    def group_error(self, group: str) -> float:
        """Worst error of ``placement``, ``twist`` or ``jacobian``."""
        vals = [self.errors[k] for k in _GROUP[group] if k in self.errors]
        return max(vals) if vals else float("nan")

    def as_dict(self) -> dict:
        out = asdict(self)
        out["passed"] = self.passed
        out["max_errors"] = {g: self.group_error(g) for g in _GROUP}
        return out


def _rel(diff: np.ndarray, ref: np.ndarray, axes) -> np.ndarray:
    """Scale-relative error per object: max|diff| / max(1, max|ref|) over ``axes``."""
    return np.max(np.abs(diff), axis=axes) / np.maximum(1.0, np.max(np.abs(ref), axis=axes))


def _random_inputs(model, samples: int, seed: int, outside_limits: bool):
    from ..robots import random_configurations, random_velocities

    k_in = samples - samples // 2 if outside_limits else samples
    rng = np.random.default_rng(seed)
    parts = [random_configurations(model, k_in, rng=rng)]
    if outside_limits and samples - k_in:
        parts.append(random_configurations(model, samples - k_in, rng=rng, outside_limits=True))
    Q = np.concatenate(parts, axis=0)
    V = random_velocities(model, samples, rng=rng)
    return Q, V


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
) -> ValidationReport:
    """Cross-check placements, twists and Jacobians of ``model`` against Pinocchio.

    Args:
        model: a ``pin.Model``.
        name: label of the report (default ``model.name``).
        samples: number of random configurations (≥ 1).
        seed: seed of the random generator.
        outside_limits: draw half of the configurations outside the joint limits.
        placement_tol, velocity_tol: pass thresholds (scale-relative).
        jacobians: also check the Jacobians (the slowest part).

    Returns:
        a :class:`ValidationReport` (``status`` ``ok`` or ``FAIL``; exceptions propagate).
    """
    import pinocchio as pin

    if samples < 1:
        raise ValueError(f"samples must be ≥ 1, got {samples}")
    t_start = time.perf_counter()
    dm = DualModel(model, name)
    rep = ValidationReport(
        name=name or dm.name,
        nq=dm.nq,
        nv=dm.nv,
        njoints=dm.njoints,
        nframes=dm.nframes,
        samples=samples,
        placement_tol=placement_tol,
        velocity_tol=velocity_tol,
    )
    Q, V = _random_inputs(model, samples, seed, outside_limits)
    refs = (pin.LOCAL, pin.WORLD, pin.LOCAL_WORLD_ALIGNED)
    ref_names = ("local", "world", "lwa")

    # --- dual side (batched) ---
    t0 = time.perf_counter()
    res = dm.forward_kinematics(Q, V)
    ours = {
        "oMi": res.placements.homogeneous(),
        "liMi": res.parent_placements.homogeneous(),
        "oMf": res.frame_placements.homogeneous(),
    }
    for r, rn in zip(refs, ref_names):
        ours[f"v_{rn}"] = res.joint_twists(r).vector6()
        ours[f"vf_{rn}"] = res.frame_twists(r).vector6()
    rep.seconds_dual = time.perf_counter() - t0
    if jacobians:
        t1 = time.perf_counter()
        ours["J_all"] = res.joint_jacobians(extended=True)
        for r, rn in zip(refs, ref_names):
            ours[f"J_{rn}"] = np.stack(
                [res.joint_jacobian(j, r) for j in range(1, dm.njoints)], axis=1
            )
            ours[f"Jf_{rn}"] = np.stack(
                [res.frame_jacobian(f, r) for f in range(dm.nframes)], axis=1
            )
        rep.seconds_dual += time.perf_counter() - t1

    # --- Pinocchio side (looped) ---
    data = model.createData()
    theirs = {k: np.empty_like(v) for k, v in ours.items()}
    t0 = time.perf_counter()
    for s in range(samples):
        pin.forwardKinematics(model, data, Q[s], V[s])
        pin.updateFramePlacements(model, data)
        for i in range(dm.njoints):
            theirs["oMi"][s, i] = data.oMi[i].homogeneous
            theirs["liMi"][s, i] = data.liMi[i].homogeneous
            for r, rn in zip(refs, ref_names):
                theirs[f"v_{rn}"][s, i] = pin.getVelocity(model, data, i, r).vector
        for f in range(dm.nframes):
            theirs["oMf"][s, f] = data.oMf[f].homogeneous
            for r, rn in zip(refs, ref_names):
                theirs[f"vf_{rn}"][s, f] = pin.getFrameVelocity(model, data, f, r).vector
    rep.seconds_pinocchio = time.perf_counter() - t0
    if jacobians:
        t1 = time.perf_counter()
        for s in range(samples):
            theirs["J_all"][s] = pin.computeJointJacobians(model, data, Q[s])
            pin.updateFramePlacements(model, data)
            for r, rn in zip(refs, ref_names):
                for j in range(1, dm.njoints):
                    theirs[f"J_{rn}"][s, j - 1] = pin.getJointJacobian(model, data, j, r)
                for f in range(dm.nframes):
                    theirs[f"Jf_{rn}"][s, f] = pin.getFrameJacobian(model, data, f, r)
        rep.seconds_pinocchio += time.perf_counter() - t1

    # --- errors ---
    for key, mine in ours.items():
        ref = theirs[key]
        if mine.size == 0:
            rep.errors[key] = 0.0
            continue
        axes = (-2, -1) if key.startswith(("o", "l", "J")) else (-1,)
        rep.errors[key] = float(np.max(_rel(mine - ref, ref, axes)))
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


def validate_many(targets, *, progress=None, **kwargs) -> list[ValidationReport]:
    """Validate each (name, mimic) of ``targets``; ``progress(report)`` after each."""
    reports = []
    for label, mimic in targets:
        rep = validate_robot(label, mimic=mimic, **kwargs)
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
        f" {rep.nframes:5d} {rep.samples:5d} {e('placement')} {e('twist')} {e('jacobian')}"
        f" {rep.seconds_dual:7.3f} {rep.seconds_pinocchio:7.3f} {t:7.2f}"
    )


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
