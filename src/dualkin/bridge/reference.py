"""The numpy reference backend: the plain algorithm in DualQuaternion and DualVector operations.

This is the judge the compiled kernels (:mod:`dualkin.bridge.kernels`) are tested against,
written to be read, not tuned: a loop over the nodes of the tree (parents first), each step
one line of the paper's algebra on the whole batch, and the joint formulas taken from the
joint-kind table (:mod:`dualkin.bridge.joints`), the same functions the kernels compile.

Per node k with parent p (docs/design.md conventions):

* A_k = P_k ⊗ M_k(q), M_k = Σ_m c_m(q) E_m — the parent-relative placement (``data.liMi``);
* oM_k = oM_p ⊗ A_k (Eq. 21) — the world placement (``data.oMi``);
* v_k = Δ(A_k)ᵀ v_p + S_k(q) q̇ — the LOCAL twist (``data.v``), Δ(A)ᵀ = ``actInv``.

Frames: oM_f = oM_k ⊗ F, v_f = Δ(F)ᵀ v_k. Jacobian column of dof j of node k: the WORLD
screw Δ(oM_k) S_k e_j, then Δ(X)ᵀ for LOCAL or (ω, v + ω × p_X) for LOCAL_WORLD_ALIGNED.

Arrays come in and go out in the engine's layout: q ``(n, nq)`` (unit blocks normalised),
v ``(n, nv)``, placements ``(n_nodes, 8, n)``, twists ``(n_nodes, 6, n)``, Jacobians
``(6, ncols, n)`` with rows [v; ω].
"""

from __future__ import annotations

import numpy as np

from ..algebra import DualVector
from ..quaternion import DualQuaternion
from . import joints

__all__ = ["forward_kinematics", "frames", "jacobian"]


def _dq(rows: np.ndarray) -> DualQuaternion:
    """``(8, …)`` components-first rows → DualQuaternion with the trailing batch."""
    return DualQuaternion._new(np.moveaxis(rows[:4], 0, -1), np.moveaxis(rows[4:], 0, -1))


def _rows(x) -> np.ndarray:
    """DualQuaternion / DualVector with batch (n,) → components-first rows ``(8 or 6, n)``."""
    return np.concatenate([x.real, x.dual], axis=-1).T


def _columns(block: np.ndarray, start: int, count: int, n: int) -> list:
    """``count`` rows of ``block (width, n)`` from ``start``, zeros past its end."""
    return [block[start + j] if 0 <= start + j < len(block) else np.zeros(n)
            for j in range(count)]


def _local(dm, k: int, qT: np.ndarray) -> DualQuaternion:
    """A_k = P_k ⊗ Σ_m c_m(q) E_m, batch (n,)."""
    kind, prm, n = int(dm.nodes_kind[k]), dm.nodes_params[k], qT.shape[1]
    qs = _columns(qT, int(dm.nodes_idx_q[k]), 7, n)
    theta = ch = sh = np.zeros(n)
    mode = int(dm.nodes_mode[k])
    if kind in joints.ONE_DOF and mode == joints.UNBOUNDED:  # (cos θ, sin θ) read as they are
        ch, sh = joints.unbounded_half_angles(qs[0], qs[1])
    elif kind in joints.ONE_DOF:
        theta = joints.joint_angle(mode, prm[10], prm[11], qs[0], qs[1])
        ch, sh = np.cos(0.5 * theta), np.sin(0.5 * theta)
    c = joints.coefficients(kind, prm, ch, sh, theta, *qs)
    E = joints.basis(kind, prm)
    M = sum(np.multiply.outer(np.broadcast_to(c[m], (n,)), E[m]) for m in range(len(E)))
    P = dm.nodes_placement[k]
    return DualQuaternion._new(P[:4], P[4:]) * DualQuaternion._new(M[:, :4], M[:, 4:])


def _subspace(dm, k: int, qT: np.ndarray, vT: np.ndarray) -> DualVector:
    """S_k(q) q̇ (ω + εv), batch (n,): ``vT`` rows of v, or unit rows for a Jacobian column."""
    kind, prm, n = int(dm.nodes_kind[k]), dm.nodes_params[k], qT.shape[1]
    qs = _columns(qT, int(dm.nodes_idx_q[k]), 3, n)
    vs = _columns(vT, int(dm.nodes_idx_v[k]), 6, n)
    s = [np.broadcast_to(x, (n,)) for x in joints.subspace_velocity(kind, prm, vs[0], *qs, *vs)]
    return DualVector._new(np.stack(s[:3], -1), np.stack(s[3:], -1))


def forward_kinematics(dm, q: np.ndarray, v: np.ndarray | None):
    """``(placements (n_nodes, 8, n), twists (n_nodes, 6, n) or None)`` of checked q, v."""
    n = q.shape[0]
    qT, vT = q.T, None if v is None else v.T
    world = [DualQuaternion.identity((n,))]
    twist = [DualVector.zeros((n,))]
    for k in range(1, dm.n_nodes):
        p = int(dm.nodes_parent[k])
        A = _local(dm, k, qT)
        world.append(world[p] * A)
        if vT is not None:
            twist.append(A.act_inverse_line(twist[p]) + _subspace(dm, k, qT, vT))
    placements = np.stack([_rows(x) for x in world])
    twists = None if vT is None else np.stack([_rows(x) for x in twist])
    return placements, twists


def frames(dm, node_dq: np.ndarray, node_tw: np.ndarray | None):
    """Frame placements ``(nframes, 8, n)`` and LOCAL frame twists (or None)."""
    out_dq, out_tw = [], []
    for f in range(dm.nframes):
        k = int(dm.frames_node[f])
        F = dm.frames_placement[f]
        F = DualQuaternion._new(F[:4], F[4:])
        out_dq.append(_rows(_dq(node_dq[k]) * F))
        if node_tw is not None:
            tw = node_tw[k]
            out_tw.append(_rows(F.act_inverse_line(DualVector._new(tw[:3].T, tw[3:].T))))
    return np.stack(out_dq), (np.stack(out_tw) if node_tw is not None else None)


def jacobian(dm, q: np.ndarray, node_dq: np.ndarray, nodes, express: np.ndarray,
             reference: int, extended: bool) -> np.ndarray:
    """Jacobian ``(6, ncols, n)`` rows [v; ω] of the dofs of ``nodes``, at ``express (8, n)``.

    ``reference``: 0 WORLD, 1 LOCAL, 2 LOCAL_WORLD_ALIGNED (see the module docstring).
    """
    n = q.shape[0]
    qT = q.T
    ncols = dm.nv_extended if extended else dm.nv
    out = np.zeros((6, ncols, n))
    X = _dq(express)
    p = X.translation()
    for k in nodes:
        k = int(k)
        col0 = int(dm.nodes_ext_v[k] if extended else dm.nodes_idx_v[k])
        for j in range(int(dm.nodes_nv[k])):
            unit = np.zeros((dm.nv, n))
            unit[int(dm.nodes_idx_v[k]) + j] = 1.0
            w = _dq(node_dq[k]).act_line(_subspace(dm, k, qT, unit))
            if reference == 1:
                w = X.act_inverse_line(w)
            elif reference == 2:
                w = DualVector._new(w.real, w.dual + np.cross(w.real, p))
            out[:3, col0 + j] += w.dual.T
            out[3:, col0 + j] += w.real.T
    return out
