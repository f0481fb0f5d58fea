"""Wrist flips: discrete moves of q that keep the frame's orientation.

One job: find, for one DualModel and frame, the triples of consecutive revolute joints
(j, k, l) on the frame's chain for which

    q_j → q_j + π,  q_k → −q_k,  q_l → q_l + π

leaves the frame's rotation unchanged for every q (a spherical-wrist flip: R(a, π) R(b, −θ)
R(a, π) = R(b, θ) when b ⟂ a), and apply them. The triples are found numerically, by the
dual FK of a few random configurations, so no robot is special-cased. A flip moves the
frame's position (unless the wrist is exactly spherical at the frame): it takes an iterate
that stalled in one wrist family to the other one.
"""

from __future__ import annotations

import numpy as np

from ..bridge import JointKind

__all__ = ["wrist_flips", "apply_flip", "flipped"]

_TRIES = 8


def _chain_revolute_q(dm, frame: int) -> list[int]:
    """q indices of the 1-dof revolute (non-helical, non-mimic) joints on the frame's chain,
    base to tip."""
    node = int(dm.frames_node[frame])
    nodes = [k for k in range(1, dm.n_nodes) if dm.node_ancestors[node][k]] + [node]
    out = []
    for k in sorted(set(nodes)):
        if (int(dm.nodes_kind[k]) == JointKind.REVOLUTE and not dm.nodes_unbounded[k]
                and not dm.nodes_mimic[k]):
            out.append(int(dm.nodes_idx_q[k]))
    return out


def apply_flip(q: np.ndarray, flip: tuple[int, int, int], lower=None,
               upper=None) -> np.ndarray:
    """q ``(N, nq)`` with the flip (j, k, l) applied (a copy). With limits ``(nq,)``, the
    half-turns of j and l are taken as +π or −π, whichever stays within the limits (the
    pose is the same)."""
    j, k, l = flip
    out = np.array(q, copy=True)
    out[:, k] = -out[:, k]
    for i in (j, l):
        up = out[:, i] + np.pi
        if upper is not None and np.isfinite(upper[i]):
            out[:, i] = np.where(up > upper[i], out[:, i] - np.pi, up)
        else:
            out[:, i] = up
    return out


def flipped(cs, q: np.ndarray, flips, counter: np.ndarray):
    """(new q ``(N, nq)``, flipped ``(N,)`` bool): per row, the first flip that stays within
    the limits, starting from flip number ``counter`` (cycling), or q itself."""
    out = np.array(q, copy=True)
    done = np.zeros(q.shape[0], dtype=bool)
    F = len(flips)
    for step in range(F):
        which = (counter + step) % F
        for t, flip in enumerate(flips):
            rows = np.flatnonzero(~done & (which == t))
            if rows.size:
                qn = cs.wrap(apply_flip(q[rows], flip, cs.lower_q, cs.upper_q))
                ok = cs.within_limits(qn)
                out[rows[ok]] = qn[ok]
                done[rows[ok]] = True
    return out, done


def wrist_flips(dm, frame: int, q_sample: np.ndarray, tol: float = 1e-9) -> list[tuple]:
    """The flips (j, k, l) of q indices that keep the frame's rotation at every sample
    ``q_sample`` ``(S, nq)`` (within ``tol``)."""
    idx = _chain_revolute_q(dm, frame)
    triples = [(idx[a], idx[a + 1], idx[a + 2]) for a in range(len(idx) - 2)]
    if not triples:
        return []
    q = q_sample[:_TRIES]
    r0 = np.asarray(dm.forward_kinematics(q).frame_placement(frame).real)
    found = []
    for t in triples:
        r1 = np.asarray(dm.forward_kinematics(apply_flip(q, t)).frame_placement(frame).real)
        d = np.minimum(np.abs(r1 - r0).max(axis=1), np.abs(r1 + r0).max(axis=1))
        if np.all(d <= tol):
            found.append(t)
    return found
