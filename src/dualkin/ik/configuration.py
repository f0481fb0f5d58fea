"""The configuration space of a :class:`~dualkin.bridge.DualModel` as inverse kinematics needs it.

One job: q ⊕ dq (``pin.integrate`` with dt = 1), joint limits in the tangent space, and
random seeds within the limits — batched over configurations, driven by the model's node
tables (``nodes_kind``, ``nodes_idx_q``, ``nodes_idx_v``, ``nodes_unbounded``,
``nodes_mimic``), with no Python loop over configurations.

Per joint kind (q in Pinocchio's layout, dq a tangent vector, as Pinocchio's ``v``):

* Euclidean kinds (revolute, prismatic, helical, translation, spherical ZYX, universal,
  ellipsoid: nq = nv): q + dq;
* unbounded revolute (q = (cos θ, sin θ), nv = 1): the pair rotated by dθ (it wraps);
* spherical (q = (qx, qy, qz, qw)), free-flyer (x, y, z, qx, qy, qz, qw) and planar
  (x, y, cos θ, sin θ): the joint's local pose M composed on the right with exp(dq), dq
  being the LOCAL twist [v, ω] (docs/maths.md §2: exp6 is the dual-quaternion exponential
  of ½(ω + εv));
* fixed and mimic nodes have no coordinates of their own.

Limits: ``model.lowerPositionLimit`` / ``upperPositionLimit`` on the Euclidean coordinates
(a magnitude ≥ 1e300 or a non-finite value means none, as in
:mod:`dualkin.robots.sampling`); unit-norm blocks have none (Pinocchio's ±1.01 there is not
a limit). A revolute joint whose range spans at least 2π *wraps*: its angle is brought back
into the range by a multiple of 2π, which leaves every pose unchanged. A free-flyer's or a
planar joint's translation limits, if finite, are enforced by clamping q after a step.
"""

from __future__ import annotations

import numpy as np

from ..algebra import DualVector
from ..bridge import JointKind
from ..quaternion import DualQuaternion

__all__ = ["ConfigurationSpace"]

#: a limit of at least this magnitude is "no limit" (as dualkin.robots.sampling)
UNBOUNDED_THRESHOLD = 1e300
_TWO_PI = 2.0 * np.pi
_EUCLIDEAN = (JointKind.REVOLUTE, JointKind.PRISMATIC, JointKind.HELICAL, JointKind.TRANSLATION,
              JointKind.SPHERICAL_ZYX, JointKind.UNIVERSAL, JointKind.ELLIPSOID)
_LIE = (JointKind.SPHERICAL, JointKind.FREEFLYER, JointKind.PLANAR)


class ConfigurationSpace:
    """Integration, limits and seeds of one DualModel's configurations (module docstring).

    Attributes (index arrays are int64):
        nq, nv: sizes of q and of a tangent vector dq.
        euclid_q, euclid_v: matching q and dq indices of the Euclidean coordinates.
        lower_v, upper_v: ``(nv,)`` bounds of each tangent coordinate for the step (−inf/inf
            where there is none, where a revolute joint wraps, and for Lie-group joints).
        wrap_q: q indices of revolute coordinates that wrap (range ≥ 2π);
            ``wrap_lower`` / ``wrap_upper`` their limits.
        lower_q, upper_q: ``(nq,)`` the limits applied to q after a step (±inf where none,
            for unit-norm blocks and for wrapping coordinates).
        fixed_q, fixed_v: with ``free_flyer="fixed"``, the q and tangent indices of the
            free-flyer joints, which keep their coordinates (``base``: the neutral ones,
            for random seeds; a restart keeps those of the failed attempt).
    """

    def __init__(self, dm, joint_limits: bool = True, free_flyer: str = "free"):
        self.dm = dm
        self.nq, self.nv = dm.nq, dm.nv
        model = dm.model
        lo = np.array(model.lowerPositionLimit, dtype=np.float64)
        hi = np.array(model.upperPositionLimit, dtype=np.float64)
        none = ~(np.isfinite(lo) & np.isfinite(hi)) | (np.abs(lo) >= UNBOUNDED_THRESHOLD) | (
            np.abs(hi) >= UNBOUNDED_THRESHOLD)
        if not joint_limits:
            none[:] = True
        lo = np.where(none, -np.inf, lo)
        hi = np.where(none, np.inf, hi)
        bad = np.flatnonzero(hi < lo)
        if bad.size:
            raise ValueError(f"robot '{dm.name}': lowerPositionLimit > upperPositionLimit at q "
                             f"indices {bad.tolist()}")
        eq, ev, wrap, unb_q, unb_v = [], [], [], [], []
        self._lie = []  # (kind, q index, v index) of spherical, free-flyer and planar nodes
        lower_q = np.full(self.nq, -np.inf)
        upper_q = np.full(self.nq, np.inf)
        for k in range(1, dm.n_nodes):
            kind = JointKind(int(dm.nodes_kind[k]))
            if dm.nodes_mimic[k] or kind == JointKind.FIXED:
                continue
            iq, iv, nv = int(dm.nodes_idx_q[k]), int(dm.nodes_idx_v[k]), int(dm.nodes_nv[k])
            if dm.nodes_unbounded[k]:
                unb_q.append(iq)
                unb_v.append(iv)
            elif kind in _EUCLIDEAN:
                for m in range(nv):
                    eq.append(iq + m)
                    ev.append(iv + m)
                    if kind == JointKind.REVOLUTE and np.isfinite(hi[iq] - lo[iq]) and (
                            hi[iq] - lo[iq] >= _TWO_PI):
                        wrap.append(iq)
                    else:
                        lower_q[iq + m], upper_q[iq + m] = lo[iq + m], hi[iq + m]
            elif kind in _LIE:
                self._lie.append((kind, iq, iv))
                # translation limits (free-flyer x, y, z; planar x, y) are clamped after a step
                nlin = 3 if kind == JointKind.FREEFLYER else (2 if kind == JointKind.PLANAR else 0)
                lower_q[iq : iq + nlin], upper_q[iq : iq + nlin] = lo[iq : iq + nlin], hi[
                    iq : iq + nlin]
            else:  # pragma: no cover - every kind of the table is handled above
                raise NotImplementedError(f"joint kind {kind.name} in configuration space")
        self.euclid_q = np.array(eq, dtype=np.int64)
        self.euclid_v = np.array(ev, dtype=np.int64)
        self.unbounded_q = np.array(unb_q, dtype=np.int64)
        self.unbounded_v = np.array(unb_v, dtype=np.int64)
        self.wrap_q = np.array(wrap, dtype=np.int64)
        self.wrap_lower, self.wrap_upper = lo[self.wrap_q], hi[self.wrap_q]
        self.lower_q, self.upper_q = lower_q, upper_q
        self.lower_v = np.full(self.nv, -np.inf)
        self.upper_v = np.full(self.nv, np.inf)
        self.lower_v[self.euclid_v] = lower_q[self.euclid_q]
        self.upper_v[self.euclid_v] = upper_q[self.euclid_q]
        # free_flyer="fixed": the free-flyer joints keep their coordinates (seeds, steps)
        ff = [(iq, iv) for kind, iq, iv in self._lie if kind == JointKind.FREEFLYER]
        fixed = free_flyer == "fixed"
        self.fixed_q = np.array([iq + m for iq, _ in ff for m in range(7)] if fixed else [],
                                dtype=np.int64)
        self.fixed_v = np.array([iv + m for _, iv in ff for m in range(6)] if fixed else [],
                                dtype=np.int64)
        self.base = dm.neutral()[self.fixed_q] if self.fixed_q.size else np.zeros(0)
        self._clamped_q = np.flatnonzero(np.isfinite(lower_q) | np.isfinite(upper_q))

    # --- q ⊕ dq --------------------------------------------------------------------------------
    def integrate(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """q ⊕ dq ``(N, nq)`` for q ``(N, nq)`` and dq ``(N, nv)`` (== ``pin.integrate``)."""
        out = np.array(q, dtype=np.float64, copy=True)
        if self.euclid_q.size:
            out[:, self.euclid_q] += dq[:, self.euclid_v]
        if self.unbounded_q.size:
            c, s = q[:, self.unbounded_q], q[:, self.unbounded_q + 1]
            d = dq[:, self.unbounded_v]
            cd, sd = np.cos(d), np.sin(d)
            c2, s2 = c * cd - s * sd, s * cd + c * sd
            norm = np.hypot(c2, s2)
            out[:, self.unbounded_q], out[:, self.unbounded_q + 1] = c2 / norm, s2 / norm
        for kind, iq, iv in self._lie:
            _integrate_lie(kind, q, dq, iq, iv, out)
        if self.fixed_q.size:  # a fixed base keeps its coordinates bit for bit
            out[:, self.fixed_q] = q[:, self.fixed_q]
        return out

    def wrap(self, q: np.ndarray) -> np.ndarray:
        """q with the angles of wrapping revolute joints brought into their range (in place)."""
        if self.wrap_q.size:
            w = q[:, self.wrap_q]
            lo, hi = self.wrap_lower, self.wrap_upper
            out = (w < lo) | (w > hi)
            if out.any():
                q[:, self.wrap_q] = np.where(out, lo + np.mod(w - lo, _TWO_PI), w)
        return q

    def project(self, q: np.ndarray) -> np.ndarray:
        """q with wrapping angles brought into their range and the others clamped (in place)."""
        self.wrap(q)
        if self._clamped_q.size:
            c = self._clamped_q
            q[:, c] = np.clip(q[:, c], self.lower_q[c], self.upper_q[c])
        return q

    def within_limits(self, q: np.ndarray, slack: float = 0.0) -> np.ndarray:
        """``(N,)`` True where every limited coordinate of q is within [lower − slack, upper + slack]."""
        c = self._clamped_q
        if not c.size:
            return np.ones(q.shape[0], dtype=bool)
        x = q[:, c]
        return np.all((x >= self.lower_q[c] - slack) & (x <= self.upper_q[c] + slack), axis=1)

    def random(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``(n, nq)`` random configurations within the limits (:func:`dualkin.robots.random_configurations`)."""
        from ..robots import random_configurations

        q = random_configurations(self.dm.model, n, rng=rng)
        if self.fixed_q.size:  # a fixed base sits at the neutral placement
            q[:, self.fixed_q] = self.base
        return q

    def at_bounds(self, q: np.ndarray) -> np.ndarray:
        """``(N, nq)`` bool: the limited coordinates of q that sit at their lower or upper limit
        (within 1e-9 of their range)."""
        fin = np.isfinite(self.lower_q) & np.isfinite(self.upper_q)
        lo, hi = np.where(fin, self.lower_q, 0.0), np.where(fin, self.upper_q, 0.0)
        tiny = 1e-9 * (hi - lo)
        return fin & ((q - lo <= tiny) | (hi - q <= tiny))

    def bounce(self, q: np.ndarray, fraction: float) -> np.ndarray:
        """q with every coordinate at a bound moved to ``fraction`` of its range away from that
        bound (lower + fraction·(upper − lower) from the lower limit, upper − fraction·(…) from
        the upper); the others unchanged. Deterministic: no new random numbers."""
        fin = np.isfinite(self.lower_q) & np.isfinite(self.upper_q)
        lo, hi = np.where(fin, self.lower_q, 0.0), np.where(fin, self.upper_q, 0.0)
        tiny = 1e-9 * (hi - lo)
        q = np.where(fin & (q - lo <= tiny), lo + fraction * (hi - lo), q)
        return np.where(fin & (hi - q <= tiny), hi - fraction * (hi - lo), q)

    def restart(self, failed: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """New random seeds ``(N, nq)`` within the limits for the targets whose attempts ended
        at ``failed`` ``(N, nq)``: uniform as :meth:`random`; a fixed base keeps the failed
        attempt's placement. (Drawing the coordinates a failed attempt left at a bound in
        the far half of their range was tried: no change in the success rates.)"""
        new = self.random(failed.shape[0], rng)
        if self.fixed_q.size:  # a fixed base keeps its placement
            new[:, self.fixed_q] = failed[:, self.fixed_q]
        return new


def _integrate_lie(kind, q, dq, iq, iv, out) -> None:
    """out[:, joint] = M(q) ⊗ exp(dq) for a spherical, free-flyer or planar joint."""
    n = q.shape[0]
    zeros = np.zeros((n, 3))
    if kind == JointKind.SPHERICAL:
        r = np.stack([q[:, iq + 3], q[:, iq], q[:, iq + 1], q[:, iq + 2]], -1)
        M = DualQuaternion._new(r, np.zeros((n, 4)))
        tw = DualVector._new(dq[:, iv : iv + 3], zeros)
    elif kind == JointKind.FREEFLYER:
        r = np.stack([q[:, iq + 6], q[:, iq + 3], q[:, iq + 4], q[:, iq + 5]], -1)
        M = DualQuaternion.from_rotation_translation(r / np.linalg.norm(r, axis=-1, keepdims=True),
                                                     q[:, iq : iq + 3])
        tw = DualVector._new(dq[:, iv + 3 : iv + 6], dq[:, iv : iv + 3])
    else:  # planar: (x, y, cos θ, sin θ), dq = (vx, vy, ω)
        half = 0.5 * np.arctan2(q[:, iq + 3], q[:, iq + 2])
        r = np.stack([np.cos(half), zeros[:, 0], zeros[:, 0], np.sin(half)], -1)
        p = np.stack([q[:, iq], q[:, iq + 1], zeros[:, 0]], -1)
        M = DualQuaternion.from_rotation_translation(r, p)
        w = np.stack([zeros[:, 0], zeros[:, 0], dq[:, iv + 2]], -1)
        v = np.stack([dq[:, iv], dq[:, iv + 1], zeros[:, 0]], -1)
        tw = DualVector._new(w, v)
    M2 = (M * DualQuaternion.from_euler_vector(tw)).normalize()
    r2 = M2.real
    if kind == JointKind.SPHERICAL:
        out[:, iq : iq + 4] = np.stack([r2[:, 1], r2[:, 2], r2[:, 3], r2[:, 0]], -1)
    elif kind == JointKind.FREEFLYER:
        out[:, iq : iq + 3] = M2.translation()
        out[:, iq + 3 : iq + 7] = np.stack([r2[:, 1], r2[:, 2], r2[:, 3], r2[:, 0]], -1)
    else:
        p2 = M2.translation()
        theta = 2.0 * np.arctan2(r2[:, 3], r2[:, 0])
        out[:, iq : iq + 4] = np.stack([p2[:, 0], p2[:, 1], np.cos(theta), np.sin(theta)], -1)
