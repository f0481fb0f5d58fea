"""A :class:`~dualkin.bridge.model.DualModel` flattened into the arrays of the numba kernel.

numpy only (no numba): the packing is plain data, built once per model and cached on it
(``dm._fast_pack``). Every node kind of :class:`~dualkin.bridge.model.JointKind` is
represented, so the kernel covers every Pinocchio 4.1 joint type that DualModel accepts
(mimic and composite joints included).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import DualModel, JointKind

__all__ = ["PackedModel", "packed"]

#: |angle| beyond which the kernel's sincos is not trusted (same as ``_trig.SINCOS_LIMIT``,
#: repeated here so that packing does not import numba)
ANGLE_LIMIT = 2.0**40


@dataclass(frozen=True)
class PackedModel:
    """Node and frame arrays in the kernel's argument order (see ``_fk.fk_blocks``).

    ``ints`` ``(n_nodes, 6)`` int64 columns: kind (JointKind code), parent (0 for node 0),
    mode (bit 0: unbounded (cos, sin) pair; bit 1: mimic), iq (first q row read), ivr
    (``nq + idx_v``: the row of v in the kernel's transposed q‖v block), axis code (1, 2,
    3 for an axis ±e_x, ±e_y, ±e_z, else 0). ``reals`` ``(n_nodes, 56)`` float64 columns:
    P (0–7, the constant placement [r; s]), L1 (8–15, P ⊗ E₁ of revolute (E₁ = u) and
    prismatic (E₁ = ε½u) nodes), scale (16) and offset (17) of a mimic (θ = scale·q +
    offset), pitch (18), axis, axis2, radii (19–27), screw (28–33, (ω, v) times the mimic
    scaling), Rᵀ and C = −Rᵀp̂ of P (34–51, row-major) and the axis again (52–54), the
    sign of an aligned axis (55). ``row_limit`` ``(nq,)``: the largest |q| the
    kernel's sincos trusts (inf for rows that are not angles). Per frame ``frame_node``
    (node of the parent joint) and ``F`` ``(nf, 8)`` its placement. ``units`` ``(k, 2)``
    int64: first q row and length (4 or 2) of every unit-norm block
    (:attr:`DualModel.unit_blocks`), normalised by the kernel.
    """

    nq: int
    nv: int
    ints: np.ndarray
    reals: np.ndarray
    row_limit: np.ndarray
    frame_node: np.ndarray
    F: np.ndarray
    units: np.ndarray

    def model_args(self) -> tuple:
        """``(ints, reals, row_limit, frame_node, F, units)``: the model arguments of
        ``fk_blocks``."""
        return (self.ints, self.reals, self.row_limit, self.frame_node, self.F, self.units)


# q rows that hold angles, by node kind (offsets from idx_q); unbounded pairs are in [-1, 1]
_ANGLE_ROWS = {
    JointKind.REVOLUTE: (0,),
    JointKind.HELICAL: (0,),
    JointKind.SPHERICAL_ZYX: (0, 1, 2),
    JointKind.UNIVERSAL: (0, 1),
    JointKind.ELLIPSOID: (0, 1, 2),
}


def _quat_matrix(r: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(n, 3, 3)`` of unit quaternions ``(n, 4)`` (w, x, y, z)."""
    w, x, y, z = r.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def _adjoint_blocks(placement: np.ndarray, axis: np.ndarray) -> tuple:
    """Per node: Rᵀ and C = −Rᵀp̂ of its constant placement (so that Δ(P)ᵀ(ω + εv) =
    Rᵀω + ε(Rᵀv + Cω)), the axis, and the axis code (1, 2, 3 = ±e_x, ±e_y, ±e_z, 0 other)
    with its sign — the constants of ``_fk._twist_revolute``."""
    r, d = placement[:, :4], placement[:, 4:]
    R = _quat_matrix(r)
    # p = 2 vec(d r*): vec(a b*) = b_w a_v − a_w b_v − a_v × b_v
    p = 2.0 * (r[:, :1] * d[:, 1:] - d[:, :1] * r[:, 1:] - np.cross(d[:, 1:], r[:, 1:]))
    RT = np.swapaxes(R, 1, 2)
    hat = np.zeros((len(p), 3, 3))
    hat[:, 0, 1], hat[:, 0, 2], hat[:, 1, 2] = -p[:, 2], p[:, 1], -p[:, 0]
    hat[:, 1, 0], hat[:, 2, 0], hat[:, 2, 1] = p[:, 2], -p[:, 1], p[:, 0]
    C = -RT @ hat
    code = np.zeros(len(axis), dtype=np.int64)
    sign = np.ones(len(axis))
    for k, u in enumerate(axis):
        nz = np.flatnonzero(u)
        if len(nz) == 1 and abs(u[nz[0]]) == 1.0:
            code[k] = nz[0] + 1
            sign[k] = u[nz[0]]
    blocks = np.concatenate([RT.reshape(-1, 9), C.reshape(-1, 9), axis], axis=1)
    return blocks, code, sign


def _pack(dm: DualModel) -> PackedModel:
    nn = dm.n_nodes
    kind = dm.nodes_kind.astype(np.int64)
    parent = np.maximum(dm.nodes_parent, 0).astype(np.int64)
    mode = dm.nodes_unbounded.astype(np.int64) | (2 * dm.nodes_mimic.astype(np.int64))
    iq = np.maximum(dm.nodes_idx_q, 0).astype(np.int64)
    ivr = (dm.nq + np.maximum(dm.nodes_idx_v, 0)).astype(np.int64)
    L1 = np.zeros((nn, 8))
    for k in range(nn):
        if kind[k] in (JointKind.REVOLUTE, JointKind.PRISMATIC):
            L1[k] = dm.local_matrix[k][:, 1]
    vecs = np.concatenate([dm.nodes_axis, dm.nodes_axis2, dm.nodes_radii], axis=1)
    row_limit = np.full(dm.nq, np.inf)
    for k in range(1, nn):
        rows = _ANGLE_ROWS.get(JointKind(int(kind[k])), ())
        if kind[k] == JointKind.REVOLUTE and dm.nodes_unbounded[k]:
            rows = ()
        for r in rows:
            j = int(iq[k]) + r
            lim = ANGLE_LIMIT / max(1.0, abs(float(dm.nodes_scaling[k])))
            lim -= abs(float(dm.nodes_offset[k]))
            row_limit[j] = min(row_limit[j], lim)
    frame_node = dm.joint_node[dm.frames_parent_joint].astype(np.int64)

    adjoint, axis_code, axis_sign = _adjoint_blocks(dm.nodes_placement, dm.nodes_axis)
    ints = np.stack([kind, parent, mode, iq, ivr, axis_code], axis=1).astype(np.int64)
    reals = np.concatenate(
        [
            dm.nodes_placement,
            L1,
            dm.nodes_scaling[:, None],
            dm.nodes_offset[:, None],
            dm.nodes_pitch[:, None],
            vecs,
            dm.nodes_screw,
            adjoint,
            axis_sign[:, None],
        ],
        axis=1,
    )
    assert reals.shape[1] == 56
    return PackedModel(
        nq=dm.nq,
        nv=dm.nv,
        ints=np.ascontiguousarray(ints),
        reals=np.ascontiguousarray(reals, dtype=np.float64),
        row_limit=np.ascontiguousarray(row_limit),
        frame_node=np.ascontiguousarray(frame_node, dtype=np.int64),
        F=np.ascontiguousarray(dm.frames_placement, dtype=np.float64),
        units=np.array([(b[0], b[1]) for b in dm.unit_blocks], dtype=np.int64).reshape(-1, 2),
    )


def packed(dm: DualModel) -> PackedModel:
    """The kernel arrays of ``dm``, built on first use and cached on the model."""
    pm = getattr(dm, "_fast_pack", None)
    if pm is None:
        pm = _pack(dm)
        dm._fast_pack = pm
    return pm
