"""Joint and frame Jacobians in dual form, and the Jacobian of Cayley-n coordinates.

Column k of a Jacobian is the screw (unit dual vector times the joint's rate factor) of
the degree of freedom k: in WORLD, the spatial twist Δ(oM_node) S_node e_k that the joint
produces at unit velocity; in LOCAL, that screw seen from the joint/frame,
Δ(oM_f)ᵀ(·); in LOCAL_WORLD_ALIGNED, (ω, v + ω × p_f) (not a dual twist, MATH.md §2).

Two forms, ``form="dual"`` and ``form="array"``:

* dual: :class:`~dualkin.bridge.fk.Twists` with batch ``(*batch, nv)`` (one dual vector
  ω + εv per column);
* array: ``(*batch, 6, nv)`` in Pinocchio's row order [v; ω] — equal to
  ``pin.getJointJacobian`` / ``pin.getFrameJacobian`` (and ``computeJointJacobians`` for
  :func:`joint_jacobians`).

Mimic joints (Pinocchio ≥ 3.4) add their screw, times their scaling, to the column of the
mimicked joint; ``computeJointJacobians`` instead keeps one column per mimic joint
(``model.nvExtended`` columns), which ``joint_jacobians(res, extended=True)`` reproduces.
"""

from __future__ import annotations

import numpy as np

from ..algebra import DualVector
from .fk import (
    KinematicsResult,
    Twists,
    _cross_rows,
    act_inverse_rows,
    act_rows,
    motion_subspace,
    reference_name,
    translation_rows,
)

__all__ = [
    "joint_jacobians",
    "joint_jacobian",
    "frame_jacobian",
    "cayley_jacobian",
    "dual_from_array",
    "array_from_dual",
]


def _node_world_screws(res: KinematicsResult) -> dict:
    """{node: world screws ``(6, nv_node, n)``} of every node with degrees of freedom."""

    def compute():
        dm = res.model
        n = res._n
        qT = np.ascontiguousarray(res.q.reshape(n, dm.nq).T)
        out = {}
        for k in range(1, dm.n_nodes):
            if dm.nodes_nv[k] == 0:
                continue
            S = motion_subspace(dm, k, qT, n)
            out[k] = act_rows(res._node_dq[k], S)
        return out

    return res._cached("node_world_screws", compute)


def _joint_world_columns(res: KinematicsResult, joint: int) -> np.ndarray:
    """World Jacobian rows ``(6, nv, n)`` of joint ``joint`` (cached: frames share them)."""
    return res._cached(
        ("joint_world_columns", joint),
        lambda: _world_columns(res, res.model.support_nodes[joint]),
    )


def _world_columns(res: KinematicsResult, support=None, extended: bool = False) -> np.ndarray:
    """World Jacobian rows ``(6, ncols, n)`` (ω; v) summed over the nodes in ``support``."""
    dm = res.model
    n = res._n
    ncols = dm.nv_extended if extended else dm.nv
    J = np.zeros((6, ncols, n))
    for k, cols in _node_world_screws(res).items():
        if support is not None and not support[k]:
            continue
        start = int(dm.nodes_ext_v[k] if extended else dm.nodes_idx_v[k])
        J[:, start : start + cols.shape[1]] += cols
    return J


def _rows_to_array(J: np.ndarray, batch: tuple) -> np.ndarray:
    """(6, ncols, n) rows (ω; v) → ``(*batch, 6, ncols)`` rows [v; ω] (Pinocchio)."""
    arr = np.concatenate([J[3:], J[:3]], axis=0)  # (6, ncols, n)
    arr = np.moveaxis(arr, -1, 0)  # (n, 6, ncols)
    return arr.reshape(batch + arr.shape[1:])


def _rows_to_dual(J: np.ndarray, batch: tuple) -> Twists:
    """(6, ncols, n) → Twists with batch ``(*batch, ncols)``."""
    arr = np.moveaxis(J, 0, -1)  # (ncols, n, 6)
    arr = np.moveaxis(arr, 1, 0)  # (n, ncols, 6)
    ncols = arr.shape[1]
    real = arr[..., :3].reshape(batch + (ncols, 3))
    dual = arr[..., 3:].reshape(batch + (ncols, 3))
    return Twists._new(real, dual)


def _express(J_world: np.ndarray, dq: np.ndarray, ref: str) -> np.ndarray:
    """World columns ``(6, ncols, n)`` expressed at a frame with placement rows ``dq (8, n)``."""
    if ref == "world":
        return J_world
    dqb = dq[:, None, :]
    if ref == "local":
        return act_inverse_rows(dqb, J_world)
    p = translation_rows(dqb)
    w = J_world[:3]
    return np.concatenate([w, J_world[3:] + _cross_rows(w, p)])


def _finish(J: np.ndarray, res: KinematicsResult, form: str):
    if form == "array":
        return _rows_to_array(J, res.batch_shape)
    if form == "dual":
        return _rows_to_dual(J, res.batch_shape)
    raise ValueError(f"form must be 'array' or 'dual', got {form!r}")


def joint_jacobians(res: KinematicsResult, extended: bool = False, form: str = "array"):
    """World screws of all degrees of freedom: ``pin.computeJointJacobians``.

    Returns ``(*batch, 6, nv)`` ([v; ω] rows) or with ``extended=True`` ``(*batch, 6,
    nvExtended)`` (Pinocchio's layout for mimic models); ``form="dual"`` gives
    :class:`Twists` with batch ``(*batch, ncols)``.
    """
    return _finish(_world_columns(res, None, extended), res, form)


def joint_jacobian(res: KinematicsResult, joint, reference="local", form: str = "array"):
    """Jacobian of joint ``joint`` (name or index) in ``reference`` (``pin.getJointJacobian``).

    Columns of degrees of freedom that do not move the joint are zero. ``form="array"``:
    ``(*batch, 6, nv)`` rows [v; ω]; ``form="dual"``: :class:`Twists` ``(*batch, nv)``.
    """
    dm = res.model
    j = dm.joint_id(joint)
    ref = reference_name(reference)
    Jw = _joint_world_columns(res, j)
    dq = res._node_dq[dm.joint_node[j]]
    return _finish(_express(Jw, dq, ref), res, form)


def frame_jacobian(res: KinematicsResult, frame, reference="local", form: str = "array"):
    """Jacobian of frame ``frame`` (name or index) in ``reference`` (``pin.getFrameJacobian``)."""
    dm = res.model
    f = dm.frame_id(frame)
    ref = reference_name(reference)
    Jw = _joint_world_columns(res, int(dm.frames_parent_joint[f]))
    dq = res._frame_rows()[f]
    return _finish(_express(Jw, dq, ref), res, form)


def cayley_jacobian(res: KinematicsResult, frame, n: int, branch="auto", form: str = "dual"):
    """Jacobian ∂**v**/∂q of the frame's Cayley-n coordinates **v** (tangent columns).

    **v̇** = dcay_n⁻¹(**v**) **ω** (Eq. 89, spatial convention) and **ω** = J_world q̇, so
    column k is dcay_n⁻¹(**v**) applied to the WORLD Jacobian's column k. As for every
    Pinocchio Jacobian, the columns are tangent directions (nv of them; for a free-flyer
    the derivative along its LOCAL twist, not along the quaternion components of q).

    Returns ``form="dual"``: ``DualVector`` batch ``(*batch, nv)`` (real part ∂v, dual part
    ∂v⁰); ``form="array"``: ``(*batch, 6, nv)`` with rows [v⁰; v] (dual part first, like
    Pinocchio's [linear; angular], so that blk(dcay_n) maps it to the WORLD Jacobian).
    Also returns the coordinates: ``(coords, jacobian)``.
    """
    try:
        from ..kinematics import dcay_inv
    except ImportError as exc:  # pragma: no cover - depends on the kinematics layer
        raise NotImplementedError(
            f"the Cayley Jacobian needs dualkin.kinematics.dcay_inv, not available here ({exc})"
        ) from None
    coords = res.frame_placement(frame).cayley(n, branch)
    Jw = frame_jacobian(res, frame, "world", form="dual")
    T = dcay_inv(coords, n)
    Tb = T[..., None]
    cols = Tb @ DualVector._new(Jw.real, Jw.dual)
    if form == "dual":
        return coords, cols
    if form == "array":
        return coords, array_from_dual(cols)
    raise ValueError(f"form must be 'array' or 'dual', got {form!r}")


def array_from_dual(cols: DualVector) -> np.ndarray:
    """DualVector columns, batch ``(*batch, ncols)`` → ``(*batch, 6, ncols)`` rows [dual; real]."""
    return np.concatenate([np.swapaxes(cols.dual, -1, -2), np.swapaxes(cols.real, -1, -2)], axis=-2)


def dual_from_array(J) -> Twists:
    """``(*batch, 6, ncols)`` rows [v; ω] (Pinocchio) → :class:`Twists` ``(*batch, ncols)``."""
    J = np.asarray(J, dtype=np.float64)
    if J.ndim < 2 or J.shape[-2] != 6:
        raise ValueError(f"J must have shape (*batch, 6, ncols), got {J.shape}")
    return Twists._new(np.swapaxes(J[..., 3:, :], -1, -2), np.swapaxes(J[..., :3, :], -1, -2))
