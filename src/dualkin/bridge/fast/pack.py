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

    ``ints`` ``(n_nodes, 5)`` int64 columns: kind (JointKind code), parent (0 for node 0),
    mode (bit 0: unbounded (cos, sin) pair; bit 1: mimic), iq (first q row read), ivr
    (``nq + idx_v``: the row of v in the kernel's transposed q‖v block). ``reals``
    ``(n_nodes, 34)`` float64 columns: P (0–7, the constant placement [r; s]), L1 (8–15,
    P ⊗ E₁ of revolute (E₁ = u) and prismatic (E₁ = ε½u) nodes), scale (16) and offset
    (17) of a mimic (θ = scale·q + offset), pitch (18), axis, axis2, radii (19–27), screw
    (28–33, (ω, v) times the mimic scaling). ``row_limit`` ``(nq,)``: the largest |q| the
    kernel's sincos trusts (inf for rows that are not angles). Per frame ``frame_node``
    (node of the parent joint) and ``F`` ``(nf, 8)`` its placement.
    """

    nq: int
    nv: int
    ints: np.ndarray
    reals: np.ndarray
    row_limit: np.ndarray
    frame_node: np.ndarray
    F: np.ndarray

    def model_args(self) -> tuple:
        """``(ints, reals, row_limit, frame_node, F)``: the model arguments of ``fk_blocks``."""
        return (self.ints, self.reals, self.row_limit, self.frame_node, self.F)


# q rows that hold angles, by node kind (offsets from idx_q); unbounded pairs are in [-1, 1]
_ANGLE_ROWS = {
    JointKind.REVOLUTE: (0,),
    JointKind.HELICAL: (0,),
    JointKind.SPHERICAL_ZYX: (0, 1, 2),
    JointKind.UNIVERSAL: (0, 1),
    JointKind.ELLIPSOID: (0, 1, 2),
}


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

    ints = np.stack([kind, parent, mode, iq, ivr], axis=1).astype(np.int64)
    reals = np.concatenate(
        [
            dm.nodes_placement,
            L1,
            dm.nodes_scaling[:, None],
            dm.nodes_offset[:, None],
            dm.nodes_pitch[:, None],
            vecs,
            dm.nodes_screw,
        ],
        axis=1,
    )
    assert reals.shape[1] == 34
    return PackedModel(
        nq=dm.nq,
        nv=dm.nv,
        ints=np.ascontiguousarray(ints),
        reals=np.ascontiguousarray(reals, dtype=np.float64),
        row_limit=np.ascontiguousarray(row_limit),
        frame_node=np.ascontiguousarray(frame_node, dtype=np.int64),
        F=np.ascontiguousarray(dm.frames_placement, dtype=np.float64),
    )


def packed(dm: DualModel) -> PackedModel:
    """The kernel arrays of ``dm``, built on first use and cached on the model."""
    pm = getattr(dm, "_fast_pack", None)
    if pm is None:
        pm = _pack(dm)
        dm._fast_pack = pm
    return pm
