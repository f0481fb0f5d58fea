"""Joint trajectories in continuous time: key frames to animate, q(t) and v(t) to integrate.

An animation shows K key frames; the end-effector twist that the Cayley-n integrator
follows needs the joint configuration and velocity at *any* time (RK4 evaluates the twist
between key frames). A :class:`JointTrajectory` gives both:

* ``times`` (K,) and ``configurations`` (K, nq): the key frames, k / fps;
* ``q(t)`` (…, nq) and ``v(t)`` (…, nv) for any times in [times[0], times[-1]], with
  ``q(times[k]) == configurations[k]`` and v the time derivative of q in Pinocchio's
  velocity convention (``pin.difference(q(t), q(t + h)) / h → v(t)``; LOCAL for free-flyer
  and spherical joints).

Two kinds:

* :class:`SmoothSweep` (the default): q(t) = q0 ⊕ δ(t), δ_j(t) = a_j (sin(2πt/P + φ_j) − sin φ_j)
  (⊕ = ``pin.integrate``), one period P = K / fps so the loop closes; it starts at q0 and
  stays inside finite position limits without clipping (each a_j is capped so that
  q0 + δ stays in [lower, upper]). v(t) = dIntegrate_dv(q0, δ(t)) δ̇(t).
* :class:`KeyframeTrajectory` (a trajectory the user gives): a C¹ cubic Hermite spline
  through the key frames in the tangent space of each key frame, with Catmull–Rom
  velocities; q(t) = Q_k ⊕ δ_k(τ) on segment k, δ_k a cubic with δ_k(0) = 0,
  δ_k(1) = Q_{k+1} ⊖ Q_k and end slopes chosen so that v is continuous at every key frame
  (the slope at τ = 1 is pulled back by the inverse of dIntegrate_dv(Q_k, δ_k(1))).
  Valid for every Pinocchio joint type.

Both use Pinocchio's configuration-space operations (``integrate``, ``difference``,
``dIntegrate``), one sample time at a time — not its kinematics: placements and twists of
a trajectory come from dual FK. They live in the bridge (the layer that may call
Pinocchio) so that the views, and anything else that animates or integrates a robot, take
them from its public API.
"""

from __future__ import annotations

import numpy as np

__all__ = ["JointTrajectory", "KeyframeTrajectory", "SmoothSweep", "as_trajectory"]


def _pin():
    import pinocchio as pin

    return pin


def _as_times(t) -> tuple[np.ndarray, bool]:
    t = np.asarray(t, dtype=float)
    return np.atleast_1d(t), t.ndim == 0


def _amplitude_cap(down, up, s) -> np.ndarray:
    """Largest a with q0 + a (sin x − s) inside [q0 − down, q0 + up] for all x:
    a (1 + s) ≤ down and a (1 − s) ≤ up (huge "finite" limits such as ±DBL_MAX give inf)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        a_up = np.where(1 - s > 1e-12, up / (1 - s), np.inf)
        a_down = np.where(1 + s > 1e-12, down / (1 + s), np.inf)
    return np.minimum(a_up, a_down) * (1.0 - 1e-9)     # margin for rounding


class JointTrajectory:
    """Base class: key frames plus continuous q(t), v(t) (see the module docstring).

    Attributes: ``model``, ``fps``, ``times`` (K,), ``configurations`` (K, nq), ``duration``.
    """

    def __init__(self, model, fps: float):
        if not np.isfinite(fps) or fps <= 0:
            raise ValueError(f"fps must be a positive number, got {fps!r}")
        self.model = model
        self.fps = float(fps)
        self.times: np.ndarray
        self.configurations: np.ndarray

    @property
    def n_frames(self) -> int:
        return len(self.times)

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0])

    def _check_times(self, t: np.ndarray) -> None:
        lo, hi = self.times[0], self.times[-1]
        slack = 1e-9 * max(1.0, abs(hi))
        if np.any(t < lo - slack) or np.any(t > hi + slack):
            raise ValueError(f"times must lie in [{lo:g}, {hi:g}] (the trajectory), got "
                             f"[{t.min():g}, {t.max():g}]")

    def q(self, t) -> np.ndarray:
        """Configurations at times ``t`` (scalar → (nq,), array (N,) → (N, nq))."""
        t, scalar = _as_times(t)
        self._check_times(t)
        out = np.array([self._q(float(s)) for s in t]).reshape(len(t), self.model.nq)
        return out[0] if scalar else out

    def v(self, t) -> np.ndarray:
        """Velocities dq/dt at times ``t`` (scalar → (nv,), array (N,) → (N, nv))."""
        t, scalar = _as_times(t)
        self._check_times(t)
        out = np.array([self._v(float(s)) for s in t]).reshape(len(t), self.model.nv)
        return out[0] if scalar else out

    def _q(self, t: float) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def _v(self, t: float) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError


class SmoothSweep(JointTrajectory):
    """The default trajectory: every velocity direction oscillates about ``q0`` (default
    neutral) with its own phase (golden-angle spaced), one period over the ``n`` key frames.

    ``amplitude`` (rad or m) is the target amplitude of every tangent direction; on joints
    whose coordinates are their velocities and have finite limits it is reduced so that the
    whole period stays inside the limits (q0 itself is clipped into them first), and a joint
    close to a limit gets the phase that lets it swing away from it (a joint at its lower
    limit moves as a (1 − cos)).
    """

    def __init__(self, model, q0=None, n: int = 60, fps: float = 30.0,
                 amplitude: float = 0.6):
        super().__init__(model, fps)
        pin = _pin()
        if int(n) != n or n < 2:
            raise ValueError(f"n (key frames) must be an integer >= 2, got {n!r}")
        n = int(n)
        if not np.isfinite(amplitude) or amplitude < 0:
            raise ValueError(f"amplitude must be a finite number >= 0, got {amplitude!r}")
        q0 = np.array(pin.neutral(model) if q0 is None else q0, dtype=float)
        if q0.shape != (model.nq,):
            raise ValueError(f"q0 must have shape ({model.nq},) (nq), got {q0.shape}")
        lo = np.asarray(model.lowerPositionLimit, dtype=float)
        hi = np.asarray(model.upperPositionLimit, dtype=float)
        self.period = n / self.fps
        amp = np.full(model.nv, float(amplitude))
        phase = (2 * np.pi * 0.6180339887498949 * np.arange(model.nv)) % (2 * np.pi)
        for j in list(model.joints)[1:]:
            if j.nq != j.nv or j.nq == 0:
                continue
            sq, sv = slice(j.idx_q, j.idx_q + j.nq), slice(j.idx_v, j.idx_v + j.nv)
            ok = np.isfinite(lo[sq]) & np.isfinite(hi[sq]) & (hi[sq] >= lo[sq])
            q0[sq] = np.where(ok, np.clip(q0[sq], lo[sq], hi[sq]), q0[sq])
            down, up = q0[sq] - lo[sq], hi[sq] - q0[sq]
            a_golden = _amplitude_cap(down, up, np.sin(phase[sv]))
            # a joint near a limit: the phase whose swing fits the room on both sides,
            # sin φ = (D - U) / (D + U), allows amplitude (D + U) / 2
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                s_best = np.clip(np.where(down + up > 0, (down - up) / (down + up), 0.0), -1, 1)
            phi_best = np.where(np.cos(phase[sv]) >= 0, np.arcsin(s_best),
                                np.pi - np.arcsin(s_best))
            a_best = _amplitude_cap(down, up, s_best)
            better = ok & (a_golden < amplitude) & (a_best > a_golden)
            phase[sv] = np.where(better, phi_best, phase[sv])
            cap = np.where(better, a_best, a_golden)
            amp[sv] = np.where(ok, np.minimum(amp[sv], np.maximum(cap, 0.0)), amp[sv])
        self.phase = phase
        self.q0 = q0
        self.amplitude = amp
        self.times = np.arange(n) / self.fps
        self.configurations = self.q(self.times)

    def _delta(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        x = 2 * np.pi * t / self.period + self.phase
        d = self.amplitude * (np.sin(x) - np.sin(self.phase))
        dd = self.amplitude * (2 * np.pi / self.period) * np.cos(x)
        return d, dd

    def _q(self, t: float) -> np.ndarray:
        d, _ = self._delta(t)
        return np.asarray(_pin().integrate(self.model, self.q0, d))

    def _v(self, t: float) -> np.ndarray:
        pin = _pin()
        d, dd = self._delta(t)
        J = pin.dIntegrate(self.model, self.q0, d, pin.ArgumentPosition.ARG1)
        return np.asarray(J) @ dd


class KeyframeTrajectory(JointTrajectory):
    """A C¹ trajectory through given key frames ``configurations`` (K, nq), frame k at
    time k / fps (see the module docstring for the spline)."""

    def __init__(self, model, configurations, fps: float = 30.0):
        super().__init__(model, fps)
        pin = _pin()
        Q = np.array(configurations, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != model.nq:
            raise ValueError(f"a trajectory must be (K, nq = {model.nq}) configurations, got "
                             f"shape {Q.shape}")
        if len(Q) < 2:
            raise ValueError(f"a trajectory needs at least 2 key frames, got {len(Q)}")
        if not np.all(np.isfinite(Q)):
            raise ValueError("the trajectory has NaN or infinite configurations")
        K, dt = len(Q), 1.0 / self.fps
        self.times = np.arange(K) * dt
        self.configurations = Q
        fwd = np.array([pin.difference(model, Q[k], Q[k + 1]) for k in range(K - 1)])
        back = np.array([pin.difference(model, Q[k], Q[k - 1]) for k in range(1, K)])
        m = np.empty((K, model.nv))                       # velocity at key frame k
        m[0] = fwd[0] / dt
        m[-1] = -back[-1] / dt
        m[1:-1] = (fwd[1:] - back[:-1]) / (2 * dt)
        self.key_velocities = m
        self._d = fwd
        # slope at τ = 1 of segment k, expressed in the tangent space of Q_k
        self._m_end = np.array([
            np.linalg.solve(pin.dIntegrate(model, Q[k], fwd[k], pin.ArgumentPosition.ARG1),
                            m[k + 1]) for k in range(K - 1)])

    def _segment(self, t: float) -> tuple[int, float]:
        dt = 1.0 / self.fps
        k = int(np.clip(np.floor(t / dt), 0, len(self.times) - 2))
        return k, float(np.clip(t / dt - k, 0.0, 1.0))

    def _delta(self, k: int, tau: float) -> tuple[np.ndarray, np.ndarray]:
        dt = 1.0 / self.fps
        t2, t3 = tau * tau, tau * tau * tau
        h10, h01, h11 = t3 - 2 * t2 + tau, -2 * t3 + 3 * t2, t3 - t2
        g10, g01, g11 = 3 * t2 - 4 * tau + 1, -6 * t2 + 6 * tau, 3 * t2 - 2 * tau
        a, b, c = dt * self.key_velocities[k], self._d[k], dt * self._m_end[k]
        return h10 * a + h01 * b + h11 * c, (g10 * a + g01 * b + g11 * c) / dt

    def _q(self, t: float) -> np.ndarray:
        k, tau = self._segment(t)
        d, _ = self._delta(k, tau)
        return np.asarray(_pin().integrate(self.model, self.configurations[k], d))

    def _v(self, t: float) -> np.ndarray:
        pin = _pin()
        k, tau = self._segment(t)
        d, dd = self._delta(k, tau)
        J = pin.dIntegrate(self.model, self.configurations[k], d, pin.ArgumentPosition.ARG1)
        return np.asarray(J) @ dd


def as_trajectory(model, q=None, *, n: int = 60, fps: float = 30.0,
                  amplitude: float = 0.6) -> JointTrajectory:
    """A trajectory from what a caller has: ``q`` (T, nq) key frames → KeyframeTrajectory;
    ``q`` (nq,) or None → the SmoothSweep of ``n`` frames about it (default neutral);
    a JointTrajectory is returned as is."""
    if isinstance(q, JointTrajectory):
        return q
    if q is not None and np.ndim(q) == 2:
        return KeyframeTrajectory(model, q, fps)
    return SmoothSweep(model, q, n=n, fps=fps, amplitude=amplitude)
