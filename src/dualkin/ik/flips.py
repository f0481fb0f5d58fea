"""Flips: discrete moves of q that keep the frame's orientation (wrist, elbow, shoulder flips).

One job: find, for one DualModel and frame, the moves of the revolute joints on the frame's
chain

    q_j → s_j q_j + t_j,  s_j ∈ {1, −1},  t_j ∈ {0, π}

that leave the frame's rotation unchanged for every q, and apply them. The best known is the
spherical-wrist flip (q_j + π, −q_k, q_l + π) of three joints with j ∥ l ⟂ k, since
R(a, π) R(b, −θ) R(a, π) = R(b, θ) for b ⟂ a; on a 6R arm the shoulder flip is another
(ur5: q₁ + π, −q₂, −q₃, −q₄, q₅ + π). They are found numerically, by the dual FK of a few
random configurations and of their images under all 4ⁿ sign/half-turn patterns of the n
revolute joints on the chain (n ≤ :data:`MAX_CHAIN`; longer chains: only consecutive
triples), so no robot is special-cased. A flip moves the frame's position (unless the
kinematics make it an exact symmetry): it takes an iterate that stalled in one solution
family to another. The moves are cached per model and frame.
"""

from __future__ import annotations

import itertools
import weakref

import numpy as np

from ..bridge import JointKind

__all__ = ["orientation_moves", "apply_move", "flipped", "MAX_CHAIN"]

#: chains of at most this many revolute joints are searched exhaustively (4ⁿ patterns)
MAX_CHAIN = 7
_TRIES = 3  # random configurations a move must keep the rotation at
_SIGN = np.array([1.0, -1.0, 1.0, -1.0])
_SHIFT = np.array([0.0, 0.0, np.pi, np.pi])
_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _chain_revolute_q(dm, frame: int) -> list[int]:
    """q indices of the 1-dof revolute (non-helical, non-mimic, bounded or not but not
    (cos, sin)) joints on the frame's chain, base to tip."""
    node = int(dm.frames_node[frame])
    out = []
    for k in range(1, dm.n_nodes):
        if not (dm.node_ancestors[node][k] or k == node):
            continue
        if (int(dm.nodes_kind[k]) == JointKind.REVOLUTE and not dm.nodes_unbounded[k]
                and not dm.nodes_mimic[k]):
            out.append(int(dm.nodes_idx_q[k]))
    return out


def _rotation(dm, frame: int, q: np.ndarray) -> np.ndarray:
    """``(N, 4)`` the rotation quaternion of the frame at q (its joint's, times the frame's
    constant placement: no other frame is computed)."""
    from ..quaternion import real as rq

    joint = int(dm.frames_parent_joint[frame])
    X = dm.forward_kinematics(q, non_unit="warn").joint_placement(joint)
    return rq.hamilton(np.asarray(X.real), dm.frames_placement[frame][:4])


def _patterns(n: int) -> np.ndarray:
    """``(P, n)`` op codes (0: q, 1: −q, 2: q + π, 3: −q + π), identity excluded."""
    if n <= MAX_CHAIN:
        return np.array(list(itertools.product(range(4), repeat=n))[1:], dtype=np.int64)
    rows = []
    for a in range(n - 2):  # consecutive (q + π, −q, q + π) triples only
        row = np.zeros(n, dtype=np.int64)
        row[a], row[a + 1], row[a + 2] = 2, 1, 2
        rows.append(row)
    return np.array(rows, dtype=np.int64).reshape(-1, n)


def orientation_moves(dm, frame: int, sample: np.ndarray, tol: float = 1e-9) -> list[tuple]:
    """The moves ``(q indices, op codes)`` that keep the frame's rotation at every sample
    configuration ``(S, nq)`` (within ``tol``), fewest changed joints first."""
    per_model = _CACHE.setdefault(dm, {})
    if frame in per_model:
        return per_model[frame]
    chain = _chain_revolute_q(dm, frame)
    moves: list[tuple] = []
    if chain:
        ops = _patterns(len(chain))
        q = np.asarray(sample[:_TRIES], dtype=np.float64)
        P, S = ops.shape[0], q.shape[0]
        Q = np.broadcast_to(q, (P, S, q.shape[1])).copy()
        idx = np.array(chain)
        Q[:, :, idx] = _SIGN[ops][:, None, :] * Q[:, :, idx] + _SHIFT[ops][:, None, :]
        r0 = _rotation(dm, frame, q)
        r1 = _rotation(dm, frame, Q.reshape(P * S, -1)).reshape(P, S, 4)
        d = np.minimum(np.abs(r1 - r0).max(axis=-1), np.abs(r1 + r0).max(axis=-1)).max(axis=-1)
        good = np.flatnonzero(d <= tol)
        order = sorted(good, key=lambda p: (int(np.count_nonzero(ops[p])), int(p)))
        moves = [(tuple(chain), tuple(int(o) for o in ops[p])) for p in order]
    per_model[frame] = moves
    return moves


def apply_move(q: np.ndarray, move: tuple, lower=None, upper=None) -> np.ndarray:
    """q ``(N, nq)`` with ``move`` applied (a copy). With limits ``(nq,)``, each new angle is
    taken as x, x − 2π or x + 2π, the first within the limits (the pose is the same)."""
    chain, ops = move
    out = np.array(q, copy=True)
    for j, o in zip(chain, ops):
        if o == 0:
            continue
        x = _SIGN[o] * out[:, j] + _SHIFT[o]
        if lower is not None and np.isfinite(lower[j]) and np.isfinite(upper[j]):
            inside = (x >= lower[j]) & (x <= upper[j])
            down = x - 2.0 * np.pi
            x = np.where(inside, x, np.where((down >= lower[j]) & (down <= upper[j]), down,
                                             x + 2.0 * np.pi))
        out[:, j] = x
    return out


def flipped(cs, q: np.ndarray, moves, counter: np.ndarray):
    """(new q ``(N, nq)``, flipped ``(N,)`` bool): per row, the first move that stays within
    the limits, starting from move number ``counter`` (cycling), or q itself."""
    out = np.array(q, copy=True)
    done = np.zeros(q.shape[0], dtype=bool)
    F = len(moves)
    for step in range(F):
        if done.all():
            break
        which = (counter + step) % F
        for t in np.unique(which[~done]):
            rows = np.flatnonzero(~done & (which == t))
            qn = cs.wrap(apply_move(q[rows], moves[t], cs.lower_q, cs.upper_q))
            ok = cs.within_limits(qn)
            out[rows[ok]] = qn[ok]
            done[rows[ok]] = True
    return out, done
