"""``solve``: batched inverse kinematics in Cayley-n coordinates (docs/ik.md).

The loop runs over iterations, never over targets: every iteration is one batched forward
kinematics (with the frame's LOCAL Jacobian) of the targets still running, one batched
Cayley-n conversion, and one batched m × m solve (:mod:`dualkin.ik.step`). A target leaves
the active set when it converges or has used its attempts. An attempt that stalls with
steps left moves on, alternately by a bounce off the joint limits it sits at
(:meth:`ConfigurationSpace.bounce`) and by a flip that stays within the limits (wrist,
elbow, shoulder: a discrete move that keeps the frame's rotation, :mod:`dualkin.ik.flips`).
One that cannot, finds no descent step or runs out of iterations ends, and the target
restarts at once from a new random seed, in the same batch as the others (docs/ik.md §4).
"""

from __future__ import annotations

import numpy as np

from ..bridge.engine import resolve_backend
from ..cayley.polynomials import check_order
from ..quaternion import real as rq
from . import residual as res_
from .configuration import ConfigurationSpace
from .flips import flipped, orientation_moves
from .result import IKResult
from .step import bounded_step
from .targets import as_frame_targets, as_targets

__all__ = ["solve"]

#: damping λ = μ · ‖r‖², clipped below at LAMBDA_MIN (Levenberg–Marquardt with a damping
#: proportional to the squared residual converges quadratically, also near singularities)
MU_INIT = 1e-2
MU_MIN = 1e-8
MU_MAX = 1e8
MU_UP = 8.0
MU_DOWN = 4.0
LAMBDA_MIN = 1e-12
#: an attempt stalls when its cost has not fallen below STALL_RATIO × its value
#: STALL_WINDOW iterations ago (a local minimum), while its error is above STALL_ERROR
STALL_WINDOW = 12
STALL_RATIO = 0.5
STALL_ERROR = 1e-5
#: an attempt that stalls with at least BOUNCE_ROOM steps left goes on from a bounce (the
#: coordinates at their limits move BOUNCE_FRACTION of their range away) or a flip
BOUNCE_FRACTION = 0.75
BOUNCE_ROOM = 12


def _int(value, name: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} must be an integer ≥ {low}, got {value!r}")
    return int(value)


def _frames(dm, frame) -> tuple[list[int], bool]:
    """(frame indices, single): one frame (name or index), or a non-empty list of them."""
    if isinstance(frame, (list, tuple, np.ndarray)):
        frames = [dm.frame_id(f) for f in frame]
        if not frames:
            raise ValueError("frame must be a frame (name or index) or a non-empty list of "
                             "frames, got an empty list")
        if len(set(frames)) != len(frames):
            raise ValueError(f"frame lists the same frame twice: {list(frame)!r}")
        return frames, False
    return [dm.frame_id(frame)], True


#: the default weights of the residual rows [e⁰; e]: translation rows 3 per metre, rotation
#: rows 1 (a 1 cm position error weighs as a 0.03 rad rotation error); measured on panda,
#: ur5 and talos_arm (benchmarks/ik.py), where they lower the failures of 1 … 5 restarts by
#: 10–30 % against equal weights
DEFAULT_WEIGHTS = (3.0, 3.0, 3.0, 1.0, 1.0, 1.0)


def _weights(weights, K: int) -> np.ndarray:
    """``(K, 6)`` weights of the residual rows [e⁰; e] of each frame."""
    if weights is None:
        return np.tile(np.array(DEFAULT_WEIGHTS), (K, 1))
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim == 0:
        w = np.full(6, float(w))
    if w.shape == (6,):
        w = np.tile(w, (K, 1))
    if w.shape != (K, 6) or not np.isfinite(w).all() or np.any(w <= 0):
        raise ValueError("weights must be None, a positive scalar, 6 positive finite numbers "
                         "(rows [e⁰; e]: 3 translation-like, then 3 rotation) or one such row "
                         f"per frame ({K}, 6), got {np.asarray(weights).tolist()!r}")
    return w


def _seed_configurations(dm, cs, q0, N: int, rng) -> np.ndarray:
    if q0 is None:
        return cs.random(N, rng)
    q = np.asarray(q0)
    if q.ndim not in (1, 2) or (q.ndim == 2 and q.shape[0] not in (1, N)):
        raise ValueError(f"q0 must be None, one configuration (nq,) = ({dm.nq},) or one per "
                         f"target (N, nq) = ({N}, {dm.nq}), got shape {q.shape}")
    q = dm.check_configuration(q)
    q = np.array(np.broadcast_to(q.reshape(-1, dm.nq), (N, dm.nq)))
    return cs.project(q)


class _Problem:
    """The targets, the frames and the model evaluation shared by every attempt."""

    def __init__(self, dm, frames, tr, ts, n: int, mode: str, w: np.ndarray, backend: str,
                 fixed_v: np.ndarray):
        # tr, ts (N, K, 4): the targets of the K frames; w (K, 6)
        self.dm, self.frames, self.n, self.mode, self.backend = dm, frames, n, mode, backend
        self.tr, self.ts = tr, ts
        self.joints = [int(dm.frames_parent_joint[f]) for f in frames]
        self.placements = [(dm.frames_placement[f][:4], dm.frames_placement[f][4:])
                           for f in frames]
        self.rows = res_.rows(mode)
        self.w = w[:, self.rows]
        self.m = len(frames) * (self.rows.stop - self.rows.start)
        self.data = dm.create_data(tr.shape[0], velocities=False)
        self.fixed_v = fixed_v  # tangent columns held fixed (a fixed free-flyer base)
        self.compiled = resolve_backend(backend) == "numba"  # the step kernel too

    def evaluate(self, q, idx, jacobian: bool = True, other_axis: bool = False):
        """At q ``(k, nq)`` for targets ``idx``: (D r, D s ``(k, K, 4)``, residual
        ``(k, K, 6)``, error ``(k,)`` (the largest over the frames), weighted residual
        ``(k, m)``, weighted Jacobian ``(k, m, nv)`` or None), the frames' rows stacked.
        ``other_axis``: the residuals of frames at a half-turn exactly are read with the
        opposite axis (:func:`dualkin.ik.residual.other_half_turn`)."""
        out = self.dm.forward_kinematics(q, data=self.data, backend=self.backend)
        drs, dss, es, errs, rs, As = [], [], [], [], [], []
        for k, (f, joint, (pr, ps)) in enumerate(zip(self.frames, self.joints, self.placements)):
            X = out.joint_placement(joint)
            xr = rq.hamilton(X.real, pr)
            xs = rq.hamilton(X.real, ps) + rq.hamilton(X.dual, pr)
            dr, ds = res_.relative_pose(self.tr[idx, k], self.ts[idx, k], xr, xs)
            e = res_.residual(dr, ds, self.n)
            if other_axis:
                e = np.where((dr[:, 0] == 0.0)[:, None], res_.other_half_turn(e), e)
            drs.append(dr)
            dss.append(ds)
            es.append(e)
            errs.append(res_.mode_error(dr, ds, self.mode))
            rs.append(res_.mode_residual(e, dr, ds, self.n, self.mode) * self.w[k])
            if jacobian:
                J = out.frame_jacobian(f, "local")
                As.append(res_.residual_jacobian(e, J, self.n, self.mode, dr)
                          * self.w[k][:, None])
        one = len(self.frames) == 1
        err = errs[0] if one else np.max(np.stack(errs, axis=1), axis=1)
        r = rs[0] if one else np.concatenate(rs, axis=1)
        A = None if not jacobian else (As[0] if one else np.concatenate(As, axis=1))
        if A is not None and self.fixed_v.size:
            A[:, :, self.fixed_v] = 0.0  # the step leaves them at 0
        return (np.stack(drs, axis=1), np.stack(dss, axis=1), np.stack(es, axis=1), err, r, A)


class _State:
    """Per-target state of the running attempts (arrays over all N targets)."""

    def __init__(self, prob: _Problem, q: np.ndarray, nv: int):
        N = q.shape[0]
        m = prob.m
        self.q = q
        self.r = np.zeros((N, m))
        self.A = np.zeros((N, m, nv))
        self.cost = np.zeros(N)
        self.err = np.full(N, np.inf)
        self.half_turn = np.zeros(N, dtype=bool)  # the relative rotation is π exactly
        self.mu = np.full(N, MU_INIT)
        self.window = np.zeros(N)
        self.step = np.zeros(N, dtype=np.int64)  # steps in the current attempt
        self.iterations = np.zeros(N, dtype=np.int64)
        self.attempts = np.zeros(N, dtype=np.int64)
        self.bounces = np.zeros(N, dtype=np.int64)
        self.flips = np.zeros(N, dtype=np.int64)
        self.best_q = q.copy()
        self.best_err = np.full(N, np.inf)

    def start(self, prob: _Problem, idx: np.ndarray, q: np.ndarray) -> None:
        """Begin a new attempt for targets ``idx`` from the seeds q ``(k, nq)``."""
        dr, _, _, err, r, A = prob.evaluate(q, idx)
        self.q[idx], self.r[idx], self.A[idx], self.err[idx] = q, r, A, err
        self.half_turn[idx] = (dr[:, :, 0] == 0.0).any(axis=1) & (prob.mode != "position")
        self.cost[idx] = np.einsum("ki,ki->k", r, r)
        self.window[idx] = self.cost[idx]
        self.mu[idx] = MU_INIT
        self.step[idx] = 0
        self.attempts[idx] += 1
        self.keep_best(idx)

    def resume(self, prob: _Problem, idx: np.ndarray, q: np.ndarray, counter: np.ndarray) -> None:
        """Continue the attempts of targets ``idx`` from q (after a bounce or a flip, counted
        in ``counter``: ``self.bounces`` or ``self.flips``), keeping their step count."""
        steps = self.step[idx].copy()
        self.start(prob, idx, q)
        self.attempts[idx] -= 1
        self.step[idx] = steps
        counter[idx] += 1

    def keep_best(self, idx: np.ndarray) -> None:
        better = idx[self.err[idx] < self.best_err[idx]]
        self.best_err[better] = self.err[better]
        self.best_q[better] = self.q[better]


def _run(prob: _Problem, cs: ConfigurationSpace, st: _State, tol: float, max_iterations: int,
         restarts: int, rng, flips=(), trace=None) -> None:
    """Iterate until every target converged or used its attempts. One loop for all attempts:
    a target whose attempt ends without success restarts at once from a new seed, in the
    same batch as the targets still iterating. ``trace``: a list that receives a copy of
    every target's current q ``(N, nq)`` after each iteration."""
    act = np.flatnonzero(st.err > tol)
    while act.size:
        lam = np.maximum(st.mu[act] * st.cost[act], LAMBDA_MIN)
        qa = st.q[act]
        qv = qa[:, cs.euclid_q]
        low = np.full((act.size, cs.nv), -np.inf)
        high = np.full((act.size, cs.nv), np.inf)
        low[:, cs.euclid_v] = cs.lower_v[cs.euclid_v] - qv
        high[:, cs.euclid_v] = cs.upper_v[cs.euclid_v] - qv
        dq = bounded_step(st.A[act], st.r[act], lam, low, high, compiled=prob.compiled)
        qc = cs.project(cs.integrate(qa, dq))
        dr_c, _, _, err_c, r_c, A_c = prob.evaluate(qc, act)
        cost_c = np.einsum("ki,ki->k", r_c, r_c)
        half = np.flatnonzero(st.half_turn[act])
        if half.size:  # at a half-turn exactly, also step along the other axis; keep the better
            ht = act[half]
            _, _, _, _, r_o, A_o = prob.evaluate(qa[half], ht, other_axis=True)
            dq_o = bounded_step(A_o, r_o, lam[half], low[half], high[half],
                                compiled=prob.compiled)
            q_o = cs.project(cs.integrate(qa[half], dq_o))
            dr_o, _, _, err_o, r_oc, A_oc = prob.evaluate(q_o, ht)
            cost_o = np.einsum("ki,ki->k", r_oc, r_oc)
            take = cost_o < cost_c[half]
            sel = half[take]
            qc[sel], err_c[sel], r_c[sel], A_c[sel] = q_o[take], err_o[take], r_oc[take], A_oc[take]
            cost_c[sel], dr_c[sel] = cost_o[take], dr_o[take]
            st.half_turn[ht] = False
        st.iterations[act] += 1
        st.step[act] += 1
        ok = cost_c < st.cost[act]
        good = act[ok]
        st.q[good], st.r[good], st.A[good] = qc[ok], r_c[ok], A_c[ok]
        st.cost[good], st.err[good] = cost_c[ok], err_c[ok]
        st.half_turn[good] = (dr_c[ok, :, 0] == 0.0).any(axis=1) & (prob.mode != "position")
        st.mu[act] = np.where(ok, np.maximum(st.mu[act] / MU_DOWN, MU_MIN),
                              np.minimum(st.mu[act] * MU_UP, MU_MAX))
        st.keep_best(good)
        done = st.err[act] <= tol
        # an attempt ends without success: out of steps, no descent step left (a stationary
        # point), or stalled (the cost has not halved over the last STALL_WINDOW steps)
        ended = ~done & ((st.step[act] >= max_iterations) | (st.mu[act] >= MU_MAX))
        check = (st.step[act] % STALL_WINDOW) == 0
        stalled = check & (st.cost[act] > STALL_RATIO * st.window[act]) & (
            st.err[act] > STALL_ERROR)
        ended |= ~done & stalled
        st.window[act[check]] = st.cost[act[check]]
        # a stall with steps left moves on instead of ending: alternately a bounce off the
        # limits it sits at (cs.bounce) and a flip (dualkin.ik.flips) that stays within the limits
        move = ended & stalled & (st.step[act] <= max_iterations - BOUNCE_ROOM)
        if move.any():
            cand = act[move]
            limited = cs.at_bounds(st.q[cand]).any(axis=1)
            q_flip, can_flip = flipped(cs, st.q[cand], flips, st.flips[cand])
            turn = (st.bounces[cand] + st.flips[cand]) % 2 == 0
            do_bounce = limited & (turn | ~can_flip)
            do_flip = can_flip & ~do_bounce
            if do_bounce.any():
                bb = cand[do_bounce]
                st.resume(prob, bb, cs.bounce(st.q[bb], BOUNCE_FRACTION), st.bounces)
            if do_flip.any():
                st.resume(prob, cand[do_flip], q_flip[do_flip], st.flips)
            move[move] = do_bounce | do_flip
            ended &= ~move
        left = st.attempts[act] <= restarts
        again = act[ended & left]
        act = act[~done & (~ended | left)]
        if again.size:
            st.start(prob, again, cs.restart(st.q[again], rng))
        if trace is not None:
            trace.append(st.q.copy())
        act = act[st.err[act] > tol]  # (a new seed may already be a solution)


def solve(dm, frame, targets, q0=None, *, n: int = 3, tol: float = 1e-10,
          max_iterations: int = 100, restarts: int = 5, joint_limits: bool = True,
          mode: str = "pose", weights=None, free_flyer: str = "free", seed=0,
          backend: str = "auto", trace: bool = False) -> IKResult:
    """Inverse kinematics of one frame (or several) for N targets at once, in Cayley-n
    coordinates.

    Each step is a bound-constrained Levenberg–Marquardt step on the residual
    **e** = cay_n⁻¹(T⁻¹ ⊗ X(q)) (automatic branch) with the Jacobian dcay_n⁻ᵀ(**e**) J_LOCAL
    (Eq. 89 in the body form; docs/ik.md). Joint limits are bounds of the step; angles
    of unbounded joints, and of revolute joints whose range spans 2π, wrap.

    Args:
        dm: a :class:`~dualkin.bridge.DualModel`.
        frame: the frame, by name or index; or a list of K frames, solved together (e.g.
            both hands of a humanoid: their residuals are stacked into one step).
        targets: N target poses of the frame in the world: a ``DualQuaternion`` batch
            ``(N,)`` (components (w, x, y, z), r + ε½pr), an array of homogeneous matrices
            ``(N, 4, 4)``, or a list of ``pin.SE3`` (anything with ``.homogeneous``). For K
            frames the same with a frame axis: ``(N, K)``, ``(N, K, 4, 4)``, or a list of N
            sequences of K ``pin.SE3``.
        q0: the first seed: None (random within the limits, from ``seed``), one
            configuration ``(nq,)`` or one per target ``(N, nq)``; it is brought into the
            limits (clamped; wrapping angles wrapped).
        n: the Cayley order (≥ 2: n = 1 is singular at half-turns).
        tol: success threshold on the error (m and rad).
        max_iterations: steps per attempt.
        restarts: how many times a target that failed an attempt restarts from a new
            random seed within the limits.
        joint_limits: enforce ``model.lowerPositionLimit`` / ``upperPositionLimit``.
        mode: ``"pose"``, ``"position"`` (the frame origin only) or ``"orientation"``.
        weights: 6 positive weights of the residual rows [e⁰; e] (3 translation-like rows,
            in 1/m, then 3 rotation rows), or one for all, or ``(K, 6)`` one row per frame;
            None: :data:`DEFAULT_WEIGHTS` (3, 3, 3, 1, 1, 1) for every frame. They shape the
            path, not the success test (``tol``, on the largest error over the frames).
        free_flyer: ``"free"`` (a free-flyer base moves as any joint) or ``"fixed"`` (it
            keeps the placement of q0, or the neutral one when q0 is None, through every
            seed and step).
        seed: int or ``numpy.random.Generator`` for the random seeds.
        trace: keep every iterate: ``IKResult.trace`` ``(T + 1, N, nq)``, the seeds then
            every target's current q after each of the T iterations of the batch (a target
            that has converged stays put; a restart shows as a jump). T·N·nq numbers: for
            views and studies of a few targets.
        backend: ``"auto"``, ``"numba"`` or ``"numpy"``: the backend of the forward
            kinematics, the Jacobians and the step (:mod:`dualkin.ik.step`).

    Returns:
        :class:`~dualkin.ik.IKResult` with ``q (N, nq)``, ``success``, ``iterations``,
        ``attempts``, ``error``, ``residual (N, 6)`` (``(N, K, 6)`` for K frames).
    """
    if not (hasattr(dm, "forward_kinematics") and hasattr(dm, "frames_parent_joint")):
        raise TypeError(f"dm must be a dualkin.bridge.DualModel, got {type(dm).__name__}")
    frames, single = _frames(dm, frame)
    K = len(frames)
    n = check_order(n)
    if n < 2:
        raise ValueError(f"n must be an integer ≥ 2 (Cayley-1 coordinates are infinite at a "
                         f"half-turn), got {n}")
    if not (isinstance(tol, (int, float, np.floating)) and np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a positive finite number, got {tol!r}")
    max_iterations = _int(max_iterations, "max_iterations", 1)
    restarts = _int(restarts, "restarts", 0)
    if mode not in res_.MODES:
        raise ValueError(f"mode must be one of {', '.join(res_.MODES)}, got {mode!r}")
    w = _weights(weights, K)
    if free_flyer not in ("free", "fixed"):
        raise ValueError(f"free_flyer must be 'free' or 'fixed', got {free_flyer!r}")
    if single:
        tr, ts = as_targets(targets)
        tr, ts = tr[:, None], ts[:, None]
    else:
        tr, ts = as_frame_targets(targets, K)
    N = tr.shape[0]
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    cs = ConfigurationSpace(dm, joint_limits=bool(joint_limits), free_flyer=free_flyer)
    q = _seed_configurations(dm, cs, q0, N, rng)
    prob = _Problem(dm, frames, tr, ts, n, mode, w, backend, cs.fixed_v)

    st = _State(prob, q, dm.nv)
    st.start(prob, np.arange(N), q.copy())
    sample = cs.random(8, np.random.default_rng(0))
    flips = orientation_moves(dm, frames[0], sample)
    for f in frames[1:]:  # a flip must keep the rotation of every frame
        flips = [t for t in flips if t in orientation_moves(dm, f, sample)]
    iterates = [st.q.copy()] if trace else None
    _run(prob, cs, st, float(tol), max_iterations, restarts, rng, flips, iterates)
    best_q = st.best_q
    dr, ds, e, err, _, _ = prob.evaluate(best_q, np.arange(N), jacobian=False)
    pos, ang = res_.pose_errors(dr, ds)
    if single:
        pos, ang, e = pos[:, 0], ang[:, 0], e[:, 0]
    return IKResult(q=best_q, success=(err <= tol) & cs.within_limits(best_q),
                    iterations=st.iterations, attempts=st.attempts, bounces=st.bounces,
                    flips=st.flips, error=err, position_error=pos, rotation_error=ang,
                    residual=e, frame=frames[0] if single else tuple(frames), n=n, mode=mode,
                    tol=float(tol), trace=None if iterates is None else np.stack(iterates))
