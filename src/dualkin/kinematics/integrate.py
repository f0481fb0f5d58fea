"""Initial value problems of the dual Poisson–Darboux equation in every form (Eq. 70–91).

:func:`integrate` carries a pose along a twist function ω(t) in the form of your choice —
dual tensor (Eq. 70/74), dual quaternion (Eq. 75/76), Euler dual vector (Eq. 83/85) or any
Cayley-n / caym parameterization (Eq. 90/91) — with fixed-step RK4 or the adaptive
Dormand–Prince 5(4) pair, batched over many initial poses (one common time grid). Minimal
forms switch chart before their singular set (:mod:`dualkin.kinematics.charts`); non-minimal
forms are projected onto their constraint after every step (:mod:`dualkin.kinematics.forms`).
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..algebra import DualTensor, DualVector
from ..algebra.base import DualBase
from ..quaternion import (
    DualQuaternion,
    check_orthogonal,
    check_unit,
    dual_quaternion_from_dual_tensor,
)
from .charts import SWITCHING_MODES, Chart
from .forms import DualQuaternionForm, DualTensorForm, Form, MinimalForm, StageFailure
from .frames import check_frame
from .result import IntegrationResult, SwitchEvent
from .steppers import DOPRI5, RK4, error_norm, next_step, rk_step

__all__ = [
    "integrate",
    "METHODS",
    "NON_MINIMAL_FORMS",
    "DEFAULT_SWITCH_MARGIN",
    "TwistFunctionError",
]

#: default ``switch_margin`` of :func:`integrate` (radians of rotation left before the chart's
#: singular set)
DEFAULT_SWITCH_MARGIN = 0.75 * np.pi

#: accepted ``method`` values (``"adaptive"`` is ``"dopri5"``)
METHODS = ("rk4", "dopri5", "adaptive")
#: the non-minimal forms by name (any Parameterization or its name is a minimal form)
NON_MINIMAL_FORMS = {
    "dual_tensor": DualTensorForm,
    "tensor": DualTensorForm,
    "dual_quaternion": DualQuaternionForm,
    "quaternion": DualQuaternionForm,
}


class TwistFunctionError(ValueError):
    """The twist function returned something unusable (wrong type/shape, NaN or inf)."""


# --- argument checks -----------------------------------------------------------------------------
def _positive(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a positive finite number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return value


def _time_span(t_span) -> tuple[float, float]:
    try:
        t0, t1 = t_span
    except (TypeError, ValueError):
        raise TypeError(f"t_span must be a pair (t0, t1) of finite times, got {t_span!r}") from None
    out = []
    for name, t in (("t0", t0), ("t1", t1)):
        if isinstance(t, bool) or not isinstance(t, numbers.Real) or not math.isfinite(float(t)):
            raise ValueError(f"t_span: {name} must be a finite real time, got {t!r}")
        out.append(float(t))
    if out[0] == out[1]:
        raise ValueError(f"t_span must have t1 ≠ t0, got ({out[0]!r}, {out[1]!r})")
    return out[0], out[1]


def _initial_pose(pose0) -> DualQuaternion:
    if isinstance(pose0, DualQuaternion):
        check_unit(pose0, "pose0")
        return pose0
    if isinstance(pose0, DualTensor):
        check_orthogonal(pose0, "pose0")
        return dual_quaternion_from_dual_tensor(pose0)
    if hasattr(pose0, "homogeneous") and not isinstance(pose0, DualBase):  # e.g. pin.SE3
        return DualQuaternion.from_matrix(np.asarray(pose0.homogeneous), "pose0")
    if isinstance(pose0, np.ndarray | list | tuple):
        return DualQuaternion.from_matrix(pose0, "pose0")
    raise TypeError(
        "pose0 must be a unit DualQuaternion, an orthogonal DualTensor or homogeneous matrices"
        f" (*batch, 4, 4), got {type(pose0).__name__}"
    )


def _resolve_form(form, switching: str, reject_margin: float) -> Form:
    if isinstance(form, str) and form.lower() in NON_MINIMAL_FORMS:
        return NON_MINIMAL_FORMS[form.lower()]()
    try:
        chart = Chart(form, switching)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"unknown form {form!r}: expected 'dual_tensor', 'dual_quaternion', 'euler',"
            f" a Parameterization member or its name ('cayley3', 'lambert', …) ({exc})"
        ) from None
    return MinimalForm(chart, reject_margin)


class _TwistSource:
    """Calls the user's twist function and validates what it returns, naming the time."""

    def __init__(self, fn, frame: str):
        if not callable(fn):
            raise TypeError(f"twist must be a callable t -> twist, got {type(fn).__name__}")
        self.fn = fn
        self.frame = frame
        self.batch: tuple[int, ...] | None = None
        self.count = 0

    def __call__(self, t: float) -> DualVector:
        self.count += 1
        out = self.fn(t)
        if isinstance(out, DualVector):
            w = out
        elif isinstance(out, DualBase):
            raise TwistFunctionError(
                f"twist({t!r}) returned a {type(out).__name__}; expected a DualVector ω + εv or"
                " a (*batch, 6) array [v, ω]"
            )
        else:
            if hasattr(out, "vector") and not isinstance(out, np.ndarray):  # e.g. pin.Motion
                out = out.vector
            try:
                x = np.asarray(out, dtype=np.float64)
            except (TypeError, ValueError):
                raise TwistFunctionError(
                    f"twist({t!r}) returned {type(out).__name__}; expected a DualVector ω + εv or"
                    " a (*batch, 6) array [v, ω] (Pinocchio order)"
                ) from None
            if x.ndim == 0 or x.shape[-1] != 6:
                raise TwistFunctionError(
                    f"twist({t!r}) returned an array of shape {x.shape}; expected (*batch, 6)"
                    " in Pinocchio's [v, ω] order (or a DualVector)"
                )
            w = DualVector._new(x[..., 3:], x[..., :3])
        if not (np.isfinite(w.real).all() and np.isfinite(w.dual).all()):
            raise TwistFunctionError(f"twist({t!r}) returned a non-finite value (NaN or inf)")
        if self.batch is not None and w.batch_shape != self.batch:
            try:
                w = w.broadcast_to(self.batch)
            except ValueError:
                raise TwistFunctionError(
                    f"twist({t!r}) has batch shape {w.batch_shape}, which does not broadcast to"
                    f" the pose batch {self.batch}"
                ) from None
        return w


# --- the driver ------------------------------------------------------------------------------------
def integrate(
    twist,
    pose0,
    t_span,
    form="dual_quaternion",
    *,
    frame: str = "spatial",
    method: str = "dopri5",
    step: float | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    switching: str = "auto",
    switch_margin: float | None = None,
    branch=0,
    project: bool = True,
    max_steps: int = 1_000_000,
) -> IntegrationResult:
    """Integrate the kinematic equation of a twist function from initial poses.

    Args:
        twist: callable ``t -> twist`` with ``t`` a float; returns a DualVector ω + εv
            (angular + ε·linear) or an array ``(*batch, 6)`` in Pinocchio's [v, ω] order (a
            ``pin.Motion`` works too), in the frame ``frame``; its batch broadcasts with the
            poses'. Spatial = Pinocchio WORLD velocity, body = LOCAL.
        pose0: initial poses: unit DualQuaternion, orthogonal DualTensor, ``pin.SE3`` or
            homogeneous matrices ``(*batch, 4, 4)``; batch ``B0``.
        t_span: ``(t0, t1)``, t1 ≠ t0 (t1 < t0 integrates backwards).
        form: ``"dual_tensor"`` (Eq. 70/74, 18 reals), ``"dual_quaternion"`` (Eq. 75/76, 8),
            ``"euler"`` (Eq. 83/85, 6) or any Parameterization member or its name
            (``"cayley3"``, ``Cayley(5)``, ``"lambert"``, ``orthographic()``…; Eq. 90/91, 6).
        frame: ``"spatial"`` or ``"body"``: the frame of the twist function.
        method: ``"rk4"`` (fixed step, needs ``step``) or ``"dopri5"`` / ``"adaptive"``
            (Dormand–Prince 5(4) with error control; ``step`` is the first trial step).
        step: step size > 0; for RK4 the span is cut into ⌈|t1 − t0|/step⌉ equal steps.
        rtol, atol: error tolerances of the adaptive method (> 0): per batch element the RMS
            of err/(atol + rtol·|y|) must be ≤ 1, and the whole batch shares one step.
        switching: chart policy of minimal forms, one of ``"auto"``, ``"branch"``,
            ``"reflect"``, ``"recenter"``, ``"none"`` (:mod:`dualkin.kinematics.charts`).
        switch_margin: switch chart when the member's ``singularity_margin`` (the rotation
            angle left before the chart degenerates, radians) drops below this; in (0, π).
            Default :data:`DEFAULT_SWITCH_MARGIN` = 3π/4: after a switch the margin is ≥ π, so
            this leaves π/4 of hysteresis and keeps the coordinates where the charts are
            nearly linear (fewer steps than π/2 for the same tolerance). No step
            is taken that could turn the pose closer than ``switch_margin / 4`` to the
            singular set, nor a stage evaluated there (the step is shortened or rejected; for
            RK4 an error asks for a smaller step).
        branch: initial branch of minimal forms (int, int array of batch shape or "auto").
        project: project non-minimal forms onto their constraint after each step.
        max_steps: bound on accepted + rejected steps.

    Returns:
        :class:`~dualkin.kinematics.result.IntegrationResult` with ``times`` ``(T,)``,
        ``poses`` (DualQuaternion, batch ``(T, *B)``), ``states``, ``coordinates``,
        ``branches``, ``references``, ``switches``, ``n_steps``, ``n_rejected``,
        ``n_evaluations``; ``B`` is ``B0`` broadcast with the twist's batch.

    Example:
        A screw motion — 1 rad/s about z while moving 0.1 m/s along z — for 20 s (over three
        turns) in Cayley-3 coordinates, which switch to the best shadow branch as needed::

            spin = lambda t: np.array([0.0, 0.0, 0.1, 0.0, 0.0, 1.0])  # [v, ω]
            r = integrate(spin, DualQuaternion.identity(), (0.0, 20.0), "cayley3")
            r.final_pose.translation()   # ≈ [0, 0, 2]
            [(e.time, e.branch_from, e.branch_to) for e in r.switches]

    Raises:
        TypeError / ValueError: bad arguments (naming them); :class:`TwistFunctionError` (a
        ``ValueError``) when the twist function returns a wrong shape, NaN or inf (naming the
        time); ``ValueError`` if RK4's step is too large to stay clear of a chart singularity or
        (``switching="none"``) a singularity is ahead; ``RuntimeError`` after ``max_steps``.
    """
    frame = check_frame(frame)
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    tableau = RK4 if method == "rk4" else DOPRI5
    t0, t1 = _time_span(t_span)
    if method == "rk4":
        if step is None:
            raise ValueError("method='rk4' needs a step size: pass step=h (> 0)")
        step = _positive(step, "step")
    elif step is not None:
        step = _positive(step, "step")
    rtol = _positive(rtol, "rtol")
    atol = _positive(atol, "atol")
    if switching not in SWITCHING_MODES:
        raise ValueError(f"switching must be one of {SWITCHING_MODES}, got {switching!r}")
    if switch_margin is None:
        switch_margin = DEFAULT_SWITCH_MARGIN
    switch_margin = _positive(switch_margin, "switch_margin")
    if switch_margin >= np.pi:
        raise ValueError(
            f"switch_margin must be in (0, π): a chart switch gains at most π of margin, got"
            f" {switch_margin!r}"
        )
    if isinstance(max_steps, bool) or not isinstance(max_steps, numbers.Integral) or max_steps < 1:
        raise ValueError(f"max_steps must be a positive integer, got {max_steps!r}")
    model = _resolve_form(form, switching, 0.25 * switch_margin)

    q0 = _initial_pose(pose0)
    source = _TwistSource(twist, frame)
    w0 = source(t0)
    try:
        batch = np.broadcast_shapes(q0.batch_shape, w0.batch_shape)
    except ValueError:
        raise ValueError(
            f"the twist batch {w0.batch_shape} does not broadcast with the pose batch"
            f" {q0.batch_shape}"
        ) from None
    source.batch = batch
    q0 = q0.broadcast_to(batch)

    run = _Run(model, source, frame, switch_margin, project)
    y = run.start(q0, branch, t0)
    if method == "rk4":
        run.fixed(y, t0, t1, step, tableau)
    else:
        run.adaptive(y, t0, t1, step, tableau, rtol, atol, max_steps)
    return run.result(method)


class _Run:
    """Bookkeeping of one integration: records, switches, projections."""

    def __init__(self, model: Form, source: _TwistSource, frame: str, switch_margin, project):
        self.model = model
        self.source = source
        self.frame = frame
        self.switch_margin = switch_margin
        self.project = bool(project)
        self.times: list[float] = []
        self.ys: list[np.ndarray] = []
        self.refs: list[DualQuaternion] = []
        self.branches: list[np.ndarray] = []
        self.events: list[tuple] = []
        self.reference: DualQuaternion | None = None
        self._last_twist = None
        self.margin_now = math.inf
        self.n_steps = 0
        self.n_rejected = 0
        self.max_drift = 0.0

    # --- the right-hand side -------------------------------------------------------------------
    def f(self, t: float, y: np.ndarray) -> np.ndarray:
        w = self.source(t)
        self._last_twist = (t, w)
        return self.model.derivative(y, w, self.frame)

    def step_cap(self, t: float) -> float:
        """Minimal forms: the largest step that cannot reach the chart's singular set.

        The margin is a rotation angle and the pose turns at most at |ω| (Eq. 77:
        α̇ = **ω**·**u**), so over a step h it falls by at most ≈ h·max|ω|: a step is kept to
        (margin − reject margin)/max|ω|. Stages are checked too (:class:`MinimalForm`).
        """
        if not self.model.minimal:
            return math.inf
        last = self._last_twist
        w = last[1] if last is not None and last[0] == t else self.source(t)
        speed = float(np.max(np.linalg.norm(w.real, axis=-1), initial=0.0))
        room = self.margin_now - self.model.reject_margin
        return math.inf if speed == 0.0 else max(room, 0.0) / speed

    # --- start, record, after each step -----------------------------------------------------
    def start(self, q0: DualQuaternion, branch, t0: float) -> np.ndarray:
        model = self.model
        if not model.minimal:
            y = model.initial(q0)
        else:
            chart = model.chart
            if chart.mode == "recenter":
                self.reference = DualQuaternion.identity(q0.batch_shape)
            try:
                v = chart.initial(q0, branch, self.frame)
            except ValueError:
                if chart.mode != "recenter":
                    raise
                # no finite coordinates of the pose itself: start on a chart centred on it
                v = DualVector._new(np.full(q0.batch_shape + (3,), np.inf), np.zeros(q0.batch_shape + (3,)))
            y = model.pack(v)
            y = self._switch(y, t0, pose=q0)
        self._record(t0, y)
        return y

    def _record(self, t: float, y: np.ndarray) -> None:
        self.times.append(t)
        self.ys.append(y)
        if self.model.minimal:
            self.branches.append(self.model.chart.branch(self.model.unpack(y)))
            if self.reference is not None:
                self.refs.append(self.reference)

    def _switch(self, y: np.ndarray, t: float, pose: DualQuaternion | None = None) -> np.ndarray:
        chart = self.model.chart
        v = self.model.unpack(y)
        margin = np.nan_to_num(chart.margin(v), nan=0.0) if pose is not None else chart.margin(v)
        mask = ~(margin >= self.switch_margin)
        if not mask.any():
            self.margin_now = float(np.min(margin, initial=math.inf))
            return y
        if chart.mode == "none":
            raise ValueError(
                f"integrate: at t = {t!r} the {chart.name} coordinates are {float(margin.min()):.3g}"
                f" rad from the chart's singular set (< switch_margin = {self.switch_margin:.3g})"
                " and switching='none'; use switching='auto' to switch chart"
            )
        b_from = chart.branch(_finite(v))
        v_new, self.reference = chart.switch(v, mask, self.reference, self.frame, pose)
        m_new = chart.margin(v_new)
        if np.any(mask & (m_new < self.switch_margin)):  # pragma: no cover - a chart bug
            raise RuntimeError(
                f"integrate: the {chart.mode} switch of {chart.name} at t = {t!r} did not move"
                f" away from the singular set (margin {float(m_new[mask].min()):.3g})"
            )
        b_to = chart.branch(v_new)
        self.margin_now = float(np.min(np.where(mask, m_new, margin), initial=math.inf))
        idx = np.argwhere(mask) if mask.ndim else np.zeros((1, 0), dtype=np.int64)
        self.events.append(
            (t, idx, b_from[mask], b_to[mask], margin[mask], m_new[mask], chart.mode)
        )
        return self.model.pack(v_new)

    def after_step(self, y: np.ndarray, t: float) -> tuple[np.ndarray, bool]:
        """Projection or chart switch after an accepted step; returns (y, changed)."""
        model = self.model
        if not np.isfinite(y).all():
            raise FloatingPointError(f"integrate: the state became non-finite at t = {t!r}")
        if not model.minimal:
            if not self.project:
                return y, False
            self.max_drift = max(self.max_drift, float(np.max(model.defect(y), initial=0.0)))
            return model.project(y), True
        y_new = self._switch(y, t)
        return y_new, y_new is not y

    # --- fixed step ----------------------------------------------------------------------------
    def fixed(self, y, t0, t1, step, tableau):
        n = max(1, math.ceil(abs(t1 - t0) / step - 1e-9))
        h = (t1 - t0) / n
        for k in range(n):
            t = t0 + k * h
            cap = self.step_cap(t)
            if abs(h) > cap:
                raise ValueError(
                    f"integrate: the RK4 step h = {h!r} from t = {t!r} is too large to stay clear"
                    f" of the singular set of the {self.model.name} chart: the pose may turn by"
                    f" |ω|·h, more than the {self.margin_now:.3g} rad margin left; use a step below"
                    f" {cap:.3g} or method='dopri5'"
                )
            try:
                y_new, _, _ = rk_step(self.f, t, y, h, tableau)
            except StageFailure as exc:
                raise ValueError(
                    f"integrate: the RK4 step h = {h!r} from t = {t!r} reaches too close to the"
                    f" singular set of the {self.model.name} chart ({exc}); use a smaller step or"
                    " method='dopri5'"
                ) from None
            t_new = t1 if k == n - 1 else t0 + (k + 1) * h
            y, _ = self.after_step(y_new, t_new)
            self.n_steps += 1
            self._record(t_new, y)

    # --- adaptive ------------------------------------------------------------------------------
    def adaptive(self, y, t0, t1, step, tableau, rtol, atol, max_steps):
        direction = 1.0 if t1 > t0 else -1.0
        span = abs(t1 - t0)
        t = t0
        k1 = None
        h = step if step is not None else self._initial_step(t0, y, rtol, atol, span)
        h = min(h, span)
        rejected = False  # no step growth right after a rejection (Hairer's dopri5)
        while direction * (t1 - t) > 0:
            if self.n_steps + self.n_rejected >= max_steps:
                raise RuntimeError(
                    f"integrate: max_steps = {max_steps} reached at t = {t!r} (of {t1!r});"
                    " loosen rtol/atol or raise max_steps"
                )
            remaining = abs(t1 - t)
            h = min(h, 0.5 * self.step_cap(t))
            self._check_underflow(h, t)
            last = h >= remaining * (1.0 - 1e-12)
            hs = direction * (remaining if last else h)
            try:
                y_new, err, k_last = rk_step(self.f, t, y, hs, tableau, k1)
                norm = float(np.max(error_norm(err, y, y_new, rtol, atol), initial=0.0))
                if not math.isfinite(norm):
                    raise StageFailure("non-finite error estimate")
            except StageFailure:
                self.n_rejected += 1
                rejected = True
                h = 0.25 * abs(hs)
                self._check_underflow(h, t)
                continue
            if norm <= 1.0:
                t = t1 if last else t + hs
                y, changed = self.after_step(y_new, t)
                k1 = None if changed else k_last
                self.n_steps += 1
                self._record(t, y)
                h = next_step(abs(hs), norm, tableau.order, not rejected)
                rejected = False
            else:
                self.n_rejected += 1
                rejected = True
                h = next_step(abs(hs), norm, tableau.order, False)
                self._check_underflow(h, t)

    def _check_underflow(self, h: float, t: float) -> None:
        if h <= 1e-14 * max(1.0, abs(t)):
            raise ValueError(
                f"integrate: the step size underflowed at t = {t!r} (h = {h!r}): the equation"
                " cannot be integrated past this time (a chart singularity with"
                " switching='none', or an unbounded twist)"
            )

    def _initial_step(self, t0, y0, rtol, atol, span) -> float:
        """Hairer–Nørsett–Wanner's starting step (Solving ODEs I, §II.4)."""
        try:
            f0 = self.f(t0, y0)
        except StageFailure:
            return 1e-3 * span
        scale = atol + rtol * np.abs(y0)
        d0 = float(np.max(np.sqrt(np.mean((y0 / scale) ** 2, -1)), initial=0.0))
        d1 = float(np.max(np.sqrt(np.mean((f0 / scale) ** 2, -1)), initial=0.0))
        h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
        h0 = min(h0, span)
        try:
            f1 = self.f(t0 + h0, y0 + h0 * f0)
        except StageFailure:
            return h0
        d2 = float(np.max(np.sqrt(np.mean(((f1 - f0) / scale) ** 2, -1)), initial=0.0)) / h0
        dm = max(d1, d2)
        h1 = max(1e-6, h0 * 1e-3) if dm <= 1e-15 else (0.01 / dm) ** (1.0 / 5.0)
        return min(100 * h0, h1, span)

    # --- result ------------------------------------------------------------------------------
    def result(self, method: str) -> IntegrationResult:
        model = self.model
        ys = np.stack(self.ys)
        times = np.asarray(self.times)
        if model.minimal:
            v = model.unpack(ys)
            refs = DualQuaternion.stack(self.refs) if self.refs else None
            poses = model.chart.pose(v, refs, self.frame)
            coords = v
            branches = np.stack(self.branches)
            constraint = None
            drift = None
        else:
            poses = model.poses(ys)
            coords = branches = refs = None
            constraint = model.defect(ys)
            drift = self.max_drift
        poses = _continuous_sign(poses)
        return IntegrationResult(
            form=model.name,
            frame=self.frame,
            method="dopri5" if method == "adaptive" else method,
            times=times,
            poses=poses,
            states=model.state(ys),
            coordinates=coords,
            branches=branches,
            references=refs,
            switches=_events(self.events),
            n_steps=self.n_steps,
            n_rejected=self.n_rejected,
            n_evaluations=self.source.count,
            max_drift=drift,
            constraint=constraint,
        )


def _finite(v: DualVector) -> DualVector:
    """``v`` with non-finite entries replaced by 0 (for labels of unusable start coordinates)."""
    return DualVector._new(np.nan_to_num(v.real, posinf=0.0, neginf=0.0), v.dual)


def _continuous_sign(q: DualQuaternion) -> DualQuaternion:
    """±q̂ per time step so that consecutive real parts have a non-negative inner product."""
    real = q.real.copy()
    dual = q.dual.copy()
    for k in range(1, real.shape[0]):
        s = np.where(np.einsum("...i,...i->...", real[k], real[k - 1]) < 0, -1.0, 1.0)[..., None]
        real[k] *= s
        dual[k] *= s
    return DualQuaternion._new(real, dual)


def _events(records) -> list[SwitchEvent]:
    """SwitchEvent objects from the per-step switch records (one per switched element)."""
    out = []
    for t, idx, b_from, b_to, m_from, m_to, kind in records:
        for j in range(idx.shape[0]):
            out.append(
                SwitchEvent(
                    float(t),
                    tuple(int(i) for i in idx[j]),
                    kind,
                    int(b_from[j]),
                    int(b_to[j]),
                    float(m_from[j]),
                    float(m_to[j]),
                )
            )
    return out
