"""``DualModel``: a Pinocchio ``pin.Model`` as plain arrays of dual quaternions and screws.

A :class:`DualModel` is built once from any ``pin.Model``. It flattens the kinematic tree
into *nodes*: one node per elementary joint (a ``JointModelComposite`` becomes a chain of
nodes, one per sub-joint), node 0 being the universe. Every node holds, in plain numpy
arrays that a compiled kernel can consume as they are,

* ``placement``: the constant unit dual quaternion P (8 floats, components
  ``[r_w, r_x, r_y, r_z, s_w, s_x, s_y, s_z]``) of the node's frame before its motion —
  Pinocchio's ``model.jointPlacements[i]`` (times the composite's sub-placements);
* ``kind`` (a :class:`JointKind` code), ``parent`` (node index), ``idx_q``/``idx_v``
  (where the node reads q and v; for a mimic joint the mimicked joint's), ``nq``/``nv``;
* ``screw``: the unit dual vector ω + εv of a one-degree-of-freedom joint in its own frame
  (revolute: u + ε0, prismatic: 0 + εu, helical: u + ε h u), real part first, and for
  mimic joints ``scaling`` and ``offset`` (θ = scaling·q + offset);
* ``basis``: the joint's local transform is written as a linear combination
  M_j(q) = Σ_m c_m(q) E_m of constant dual quaternions E_m (PERF.md: a revolute joint is
  linear in (cos θ/2, sin θ/2), a prismatic one in (1, x)); ``world_matrix`` then holds the
  8×8k matrix [R(P⊗E_1) … R(P⊗E_k)] of right multiplications, so that
  oMᵢ = oM_parent ⊗ P ⊗ M_j = world_matrix @ (c ⊗ oM_parent) is one small matmul per node.

Conventions (DESIGN.md): quaternions (w, x, y, z) inside dualkin (Pinocchio's (x, y, z, w)
only when reading q of free-flyer and spherical joints); a pose (R, p) is q̂ = r + ε½pr;
a twist is ω + εv; joint indexing is Pinocchio's (joint 0 = universe). Facts about
Pinocchio 4.1's joint models are in the docstring of :class:`JointKind`.
"""

from __future__ import annotations

import difflib
import re
import warnings
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from .._validation import shape_text
from ..quaternion import DualQuaternion

__all__ = [
    "DualModel",
    "JointKind",
    "NonUnitConfigurationError",
    "NonUnitConfigurationWarning",
    "UNIT_BLOCK_TOLERANCE",
]

#: a unit-norm block of q (quaternion of a free-flyer/spherical joint, (cos, sin) of an
#: unbounded revolute or planar joint) whose norm differs from 1 by more than this is
#: reported (warning or error, see :meth:`DualModel.check_configuration`).
UNIT_BLOCK_TOLERANCE = 1e-10


class NonUnitConfigurationWarning(UserWarning):
    """A unit-norm block of q was not unit and has been normalised."""


class NonUnitConfigurationError(ValueError):
    """A unit-norm block of q is not unit and ``non_unit="raise"`` was asked for."""


class JointKind(IntEnum):
    """Elementary joint kinds of a :class:`DualModel` node, with Pinocchio 4.1's definitions.

    Every kind below was checked against ``data.joints[i].M``, ``.S`` and ``.v`` of
    Pinocchio 4.1 (tests/test_fk.py). Motion subspaces S are in the joint's own frame,
    columns (ω, v) here, ``[v, ω]`` in Pinocchio.

    * ``FIXED``: no motion (an empty composite). nq = nv = 0.
    * ``REVOLUTE``: RX/RY/RZ, RevoluteUnaligned, and the unbounded RUBX/RUBY/RUBZ and
      RevoluteUnboundedUnaligned (flag ``unbounded``: nq = 2, q = (cos θ, sin θ),
      θ = atan2(sin, cos)). M = rotation about u by θ, S = (u, 0). Local dual
      quaternion cos(θ/2) + sin(θ/2) u, evaluated as the Cayley map (1 + σ)²/(1 + |σ|²) (Eq. 35) of
      σ = tan(θ/4) u (exact for every θ, one vectorised ``tan`` per joint).
    * ``PRISMATIC``: PX/PY/PZ, PrismaticUnaligned. M = translation x u, S = (0, u).
    * ``HELICAL``: HX/HY/HZ, HelicalUnaligned with ``pitch`` h: rotation θ about u and
      translation hθ u, i.e. the dual angle θ + ε hθ; S = (u, h u).
    * ``TRANSLATION``: q = (x, y, z), M = translation q, S = (0, I).
    * ``SPHERICAL``: q = (qx, qy, qz, qw) (Eigen order!), M = rotation of the quaternion,
      S = (I, 0): v is the angular velocity in the joint frame.
    * ``FREEFLYER``: q = (x, y, z, qx, qy, qz, qw), M = (R(quat), p), S = identity:
      v = [v_local, ω_local] is the LOCAL twist itself (not q̇).
    * ``PLANAR``: q = (x, y, cos θ, sin θ), M = (R_z(θ), (x, y, 0)), S constant: v = (vx,
      vy, ω) is the LOCAL twist (vx, vy, 0; 0, 0, ω).
    * ``SPHERICAL_ZYX``: q = (a, b, c), R = R_z(a) R_y(b) R_x(c), S = (ω-columns, 0) with
      columns (R_y R_x)ᵀe_z, R_xᵀe_y, e_x.
    * ``UNIVERSAL``: axes a₁ (``axis``), a₂ (``axis2``), q = (θ₁, θ₂),
      R = R(a₁, θ₁) R(a₂, θ₂), S columns (R(a₂, θ₂)ᵀ a₁, 0) and (a₂, 0).
    * ``ELLIPSOID``: radii (r_x, r_y, r_z) (``radii``), q = (a, b, c),
      R = R_x(a) R_y(b) R_z(c), p = diag(r) R e_z (the point of the ellipsoid with outer
      normal R e_z; it depends on a, b only); S columns (ω-part: (R_y R_z)ᵀe_x, R_zᵀe_y,
      e_z; v-part: Rᵀ ∂p/∂q_k).

    ``JointModelComposite`` is a chain of these nodes (M = Π_k jointPlacements[k] M_k).
    ``JointModelMimic`` (Pinocchio ≥ 3.4) is a one-dof node of the mimicking joint's kind
    (revolute, unbounded revolute, prismatic or helical — Pinocchio allows no other) with
    ``mimic`` set: it has nq = nv = 0 of its own, reads q and v of the mimicked joint,
    θ = scaling·q + offset (unbounded: scaling·atan2(sin, cos) + offset) and
    S = scaling·screw; ``computeJointJacobians`` gives it its own column (model.nvExtended
    columns in all), ``getJointJacobian`` adds it to the mimicked joint's column.
    """

    FIXED = 0
    REVOLUTE = 1
    PRISMATIC = 2
    HELICAL = 3
    TRANSLATION = 4
    SPHERICAL = 5
    FREEFLYER = 6
    PLANAR = 7
    SPHERICAL_ZYX = 8
    UNIVERSAL = 9
    ELLIPSOID = 10


#: Pinocchio shortnames of the one-dof joints, by kind, with the fixed axis where aligned.
_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
_SIMPLE = {
    "JointModelSpherical": JointKind.SPHERICAL,
    "JointModelFreeFlyer": JointKind.FREEFLYER,
    "JointModelPlanar": JointKind.PLANAR,
    "JointModelSphericalZYX": JointKind.SPHERICAL_ZYX,
    "JointModelTranslation": JointKind.TRANSLATION,
    "JointModelUniversal": JointKind.UNIVERSAL,
    "JointModelEllipsoid": JointKind.ELLIPSOID,
}
_NQ_NV = {
    JointKind.FIXED: (0, 0),
    JointKind.REVOLUTE: (1, 1),
    JointKind.PRISMATIC: (1, 1),
    JointKind.HELICAL: (1, 1),
    JointKind.TRANSLATION: (3, 3),
    JointKind.SPHERICAL: (4, 3),
    JointKind.FREEFLYER: (7, 6),
    JointKind.PLANAR: (4, 3),
    JointKind.SPHERICAL_ZYX: (3, 3),
    JointKind.UNIVERSAL: (2, 2),
    JointKind.ELLIPSOID: (3, 3),
}

#: every Pinocchio 4.1 joint model type name that DualModel handles
SUPPORTED_JOINT_TYPES = tuple(
    [f"JointModelR{a}" for a in "XYZ"]
    + ["JointModelRevoluteUnaligned"]
    + [f"JointModelRUB{a}" for a in "XYZ"]
    + ["JointModelRevoluteUnboundedUnaligned"]
    + [f"JointModelP{a}" for a in "XYZ"]
    + ["JointModelPrismaticUnaligned"]
    + [f"JointModelH{a}" for a in "XYZ"]
    + ["JointModelHelicalUnaligned"]
    + list(_SIMPLE)
    + ["JointModelComposite", "JointModelMimic"]
)


# --- dual-quaternion helpers on components-first arrays ------------------------------------
def qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of quaternions stored components-first: ``(4, …) × (4, …)``."""
    a0, a1, a2, a3 = a[0], a[1], a[2], a[3]
    b0, b1, b2, b3 = b[0], b[1], b[2], b[3]
    return np.stack(
        [
            a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
        ]
    )


def dqmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dual-quaternion product of components-first 8-arrays ``(8, …)`` (Eq. 21)."""
    return np.concatenate([qmul(a[:4], b[:4]), qmul(a[:4], b[4:]) + qmul(a[4:], b[:4])])


def dq_right_matrix(z: np.ndarray) -> np.ndarray:
    """The 8×8 matrix R(ẑ) with x̂ ⊗ ẑ = R(ẑ) x̂ for a constant dual quaternion ẑ ``(8,)``."""
    return np.stack([dqmul(e, z) for e in np.eye(8)], axis=1)


def dq_from_se3(M) -> np.ndarray:
    """``(8,)`` unit dual quaternion [r; ½ p r] of a ``pin.SE3`` (r canonical sign)."""
    q = DualQuaternion.from_matrix(np.asarray(M.homogeneous), "placement")
    return np.concatenate([q.real, q.dual])


def dq_conjugate(a: np.ndarray) -> np.ndarray:
    """Quaternion conjugate r* + εs* (the inverse of a unit dual quaternion), ``(8, …)``."""
    out = -a
    out[0] = a[0]
    out[4] = a[4]
    return out


def rotation_rows(r: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(3, 3, …)`` of unit quaternions stored components-first ``(4, …)``."""
    w, x, y, z = r[0], r[1], r[2], r[3]
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def translation_rows(dq: np.ndarray) -> np.ndarray:
    """p = 2 s r* ``(3, …)`` of unit dual quaternions ``(8, …)`` stored components-first."""
    rc = dq[:4].copy()
    rc[1:] *= -1.0
    return 2.0 * qmul(dq[4:], rc)[1:]


def action_matrix_6(dq: np.ndarray) -> np.ndarray:
    """6×6 real image of Δ(q̂) acting on twists ordered [ω; v] (real part first).

    [[Q, 0], [p̃Q, Q]]: ω' = Qω, v' = Qv + p × Qω (``M.act``). Its inverse is the transpose
    of the dual tensor, [[Qᵀ, 0], [−Qᵀp̃, Qᵀ]] (``M.actInv``).
    """
    Q = rotation_rows(dq[:4])
    p = translation_rows(dq)
    out = np.zeros((6, 6))
    out[:3, :3] = Q
    out[3:, 3:] = Q
    out[3:, :3] = skew(p) @ Q
    return out


def skew(u) -> np.ndarray:
    """ũ ``(3, 3)`` with ũ x = u × x."""
    u = np.asarray(u, dtype=np.float64)
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])


_E8 = np.eye(8)


def _pure(u) -> np.ndarray:
    """Real quaternion (0, u) as an ``(8,)`` dual quaternion."""
    out = np.zeros(8)
    out[1:4] = u
    return out


def _dual_pure(u) -> np.ndarray:
    """ε (0, u) as an ``(8,)`` dual quaternion."""
    out = np.zeros(8)
    out[5:8] = u
    return out


def basis_of(kind: JointKind, axis, axis2) -> np.ndarray:
    """The constant dual quaternions E_m ``(k, 8)`` with M_j(q) = Σ c_m(q) E_m.

    The coefficient functions c_m are in :mod:`dualkin.bridge.fk` (``_coefficients``):
    revolute (cos θ/2, sin θ/2) on [1, u]; prismatic (1, x) on [1, ε½u]; helical
    (c, s, τc, −τs), τ = hθ/2, on [1, u, εu, ε1]; translation (1, x, y, z) on
    [1, ε½i, ε½j, ε½k]; spherical and spherical-ZYX the quaternion's (w, x, y, z) on
    [1, i, j, k]; planar (c, s, xc + ys, yc − xs) on [1, k, ε½i, ε½j]; universal
    (c₁c₂, c₁s₂, s₁c₂, s₁s₂) on [1, a₂, a₁, a₁a₂]; free-flyer and ellipsoid the 8
    components of the dual quaternion on the unit basis.
    """
    one = _E8[0]
    if kind == JointKind.FIXED:
        return one[None].copy()
    if kind == JointKind.REVOLUTE:
        return np.stack([one, _pure(axis)])
    if kind == JointKind.PRISMATIC:
        return np.stack([one, _dual_pure(0.5 * np.asarray(axis))])
    if kind == JointKind.HELICAL:
        return np.stack([one, _pure(axis), _dual_pure(axis), _E8[4]])
    if kind == JointKind.TRANSLATION:
        return np.stack([one, 0.5 * _E8[5], 0.5 * _E8[6], 0.5 * _E8[7]])
    if kind in (JointKind.SPHERICAL, JointKind.SPHERICAL_ZYX):
        return _E8[:4].copy()
    if kind == JointKind.PLANAR:
        return np.stack([one, _E8[3], 0.5 * _E8[5], 0.5 * _E8[6]])
    if kind == JointKind.UNIVERSAL:
        a1, a2 = _pure(axis), _pure(axis2)
        return np.stack([one, a2, a1, dqmul(a1, a2)])
    if kind in (JointKind.FREEFLYER, JointKind.ELLIPSOID):
        return _E8.copy()
    raise AssertionError(kind)  # pragma: no cover


# --- the model ------------------------------------------------------------------------------
@dataclass
class _Node:
    kind: JointKind
    parent: int
    joint: int
    placement: np.ndarray
    idx_q: int = -1
    idx_v: int = -1
    ext_v: int = -1
    unbounded: bool = False
    mimic: bool = False
    scaling: float = 1.0
    offset: float = 0.0
    axis: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axis2: np.ndarray = field(default_factory=lambda: np.zeros(3))
    pitch: float = 0.0
    radii: np.ndarray = field(default_factory=lambda: np.zeros(3))
    type_name: str = ""


class DualModel:
    """A ``pin.Model`` in dual form: unit dual quaternions of the placements, screws of the joints.

    Built once (``DualModel(model)``), then ``forward_kinematics(q, v=None)`` runs batched
    FK and twist propagation on ``(*batch, nq)`` / ``(*batch, nv)`` arrays. Every joint
    type of Pinocchio 4.1 is supported (see :class:`JointKind`); any other raises
    ``NotImplementedError`` naming the joint and its type.

    Conventions (DESIGN.md): quaternions (w, x, y, z); pose q̂ = r + ε½pr; twist ω + εv
    (Pinocchio ``Motion.vector`` is [v, ω]); joint indexing is Pinocchio's (joint 0 =
    universe, ``res.placements[..., i]`` == ``data.oMi[i]``); frames are ``model.frames``.

    Node arrays (``nodes_*``, length ``n_nodes``, node 0 = universe) are plain numpy
    arrays meant for compiled kernels: ``nodes_kind`` (int8 :class:`JointKind`),
    ``nodes_parent``, ``nodes_joint`` (Pinocchio joint of the node), ``nodes_idx_q``,
    ``nodes_idx_v`` (where the node reads q, v), ``nodes_nq``, ``nodes_nv``,
    ``nodes_ext_v`` (first column in Pinocchio's extended Jacobian), ``nodes_unbounded``,
    ``nodes_mimic``, ``nodes_scaling``, ``nodes_offset`` (mimic: θ = scaling·q + offset),
    ``nodes_placement`` ``(n, 8)`` (constant dual quaternion before the node's motion),
    ``nodes_axis``, ``nodes_axis2``, ``nodes_pitch``, ``nodes_radii``, ``nodes_screw``
    ``(n, 6)`` (ω, v) of one-dof nodes (times ``scaling``); per node also ``basis[i]``
    ``(k, 8)``, ``world_matrix[i]`` ``(8, 8k)`` and ``local_matrix[i]`` ``(8, k)``
    (see :func:`basis_of`). ``joint_node[i]`` is the node whose frame is Pinocchio's joint
    i (the last sub-joint of a composite).
    """

    def __init__(self, model, name: str | None = None):
        try:
            import pinocchio as pin
        except ImportError as exc:  # pragma: no cover - pinocchio is a dependency
            raise ImportError("DualModel needs Pinocchio: pip install 'pin>=4.1'") from exc
        if not isinstance(model, pin.Model):
            raise TypeError(
                f"DualModel(model): model must be a pinocchio.Model, got {type(model)!r}"
            )
        self.model = model
        self.name = name if name is not None else (model.name or "model")
        self.nq = int(model.nq)
        self.nv = int(model.nv)
        self.nv_extended = int(getattr(model, "nvExtended", model.nv))
        self.njoints = int(model.njoints)
        self.nframes = int(model.nframes)
        self.joint_names = tuple(model.names)
        self.frame_names = tuple(f.name for f in model.frames)
        self.parents = np.array(model.parents, dtype=np.int64)
        self.joint_types = tuple(model.joints[i].shortname() for i in range(self.njoints))
        self.joint_types = ("universe",) + self.joint_types[1:]
        self._build_nodes(model, pin)
        self._build_frames(model)
        self._build_unit_blocks()
        self._build_support()

    # --- construction -----------------------------------------------------------------------
    def _build_nodes(self, model, pin) -> None:
        mimic_of = {}
        if hasattr(model, "mimicking_joints"):
            mimic_of = dict(zip(list(model.mimicking_joints), list(model.mimicked_joints)))
        q_probe = pin.neutral(model)
        self._v_probe = np.ones(model.nv)
        nodes: list[_Node] = [_Node(JointKind.FIXED, -1, 0, _identity8())]
        joint_node = [0]
        for i in range(1, self.njoints):
            jm = model.joints[i]
            name = self.joint_names[i]
            parent_node = joint_node[int(model.parents[i])]
            placement = dq_from_se3(model.jointPlacements[i])
            last = self._add_joint(
                nodes, jm, i, name, parent_node, placement, q_probe, mimic_of, pin, ext=None
            )
            joint_node.append(last)
        self._nodes = nodes
        self.joint_node = np.array(joint_node, dtype=np.int64)
        n = len(nodes)
        self.n_nodes = n
        self.nodes_kind = np.array([nd.kind for nd in nodes], dtype=np.int8)
        self.nodes_parent = np.array([nd.parent for nd in nodes], dtype=np.int64)
        self.nodes_joint = np.array([nd.joint for nd in nodes], dtype=np.int64)
        self.nodes_idx_q = np.array([nd.idx_q for nd in nodes], dtype=np.int64)
        self.nodes_idx_v = np.array([nd.idx_v for nd in nodes], dtype=np.int64)
        self.nodes_ext_v = np.array([nd.ext_v for nd in nodes], dtype=np.int64)
        self.nodes_unbounded = np.array([nd.unbounded for nd in nodes], dtype=bool)
        self.nodes_mimic = np.array([nd.mimic for nd in nodes], dtype=bool)
        self.nodes_scaling = np.array([nd.scaling for nd in nodes])
        self.nodes_offset = np.array([nd.offset for nd in nodes])
        self.nodes_placement = np.array([nd.placement for nd in nodes])
        self.nodes_axis = np.array([nd.axis for nd in nodes])
        self.nodes_axis2 = np.array([nd.axis2 for nd in nodes])
        self.nodes_pitch = np.array([nd.pitch for nd in nodes])
        self.nodes_radii = np.array([nd.radii for nd in nodes])
        nqv = [_NQ_NV[nd.kind] for nd in nodes]
        self.nodes_nq = np.array(
            [2 if nd.unbounded else qv[0] for nd, qv in zip(nodes, nqv)], dtype=np.int64
        )
        self.nodes_nv = np.array([qv[1] for qv in nqv], dtype=np.int64)
        screw = np.zeros((n, 6))
        for k, nd in enumerate(nodes):
            if nd.kind == JointKind.REVOLUTE:
                screw[k, :3] = nd.axis
            elif nd.kind == JointKind.PRISMATIC:
                screw[k, 3:] = nd.axis
            elif nd.kind == JointKind.HELICAL:
                screw[k, :3] = nd.axis
                screw[k, 3:] = nd.pitch * nd.axis
        self.nodes_screw = screw * self.nodes_scaling[:, None]
        self.basis = [basis_of(nd.kind, nd.axis, nd.axis2) for nd in nodes]
        self.local_matrix = [
            np.stack([dqmul(nd.placement, e) for e in B], axis=1)
            for nd, B in zip(nodes, self.basis)
        ]
        self.world_matrix = [
            np.concatenate([dq_right_matrix(dqmul(nd.placement, e)) for e in B], axis=1)
            for nd, B in zip(nodes, self.basis)
        ]
        # 6×6 actInv of the constant placement on [ω; v] twists
        self.placement_act_inv = np.array(
            [action_matrix_6(dq_conjugate(nd.placement)) for nd in nodes]
        )
        self.velocity_matrix = [self._velocity_matrix(k) for k in range(n)]
        self.is_chain_of_simple_joints = bool(np.all(self.joint_node == np.arange(self.njoints)))

    def _add_joint(self, nodes, jm, i, name, parent_node, placement, q_probe, mimic_of, pin, ext):
        type_name = jm.shortname()
        ext_v = int(jm.idx_vExtended) if hasattr(jm, "idx_vExtended") else int(jm.idx_v)
        if ext is not None:
            ext_v = ext
        if type_name == "JointModelComposite":
            comp = jm.extract()
            subs = list(comp.joints)
            if not subs:
                nodes.append(_Node(JointKind.FIXED, parent_node, i, placement, type_name=type_name))
                return len(nodes) - 1
            last = parent_node
            col = ext_v
            for k, (sub, sub_placement) in enumerate(zip(subs, comp.jointPlacements)):
                P = dq_from_se3(sub_placement)
                if k == 0:
                    P = dqmul(placement, P)
                last = self._add_joint(nodes, sub, i, name, last, P, q_probe, mimic_of, pin, col)
                col += int(sub.nv)
            return last
        node = _Node(JointKind.FIXED, parent_node, i, placement, type_name=type_name)
        node.idx_q = int(jm.idx_q)
        node.idx_v = int(jm.idx_v)
        node.ext_v = ext_v
        inner = type_name
        if type_name == "JointModelMimic":
            mimicked = mimic_of.get(i)
            text = str(jm.extract())
            match = re.search(r"Mimicking joint type:\s*(\w+)", text)
            if mimicked is None or match is None:
                raise NotImplementedError(
                    f"joint {i} '{name}' of type JointModelMimic: cannot find the mimicked joint"
                    f" or the mimicking joint type in this Pinocchio build"
                )
            inner = match.group(1)
            extracted = jm.extract()
            node.mimic = True
            node.scaling = float(extracted.scaling)
            node.offset = float(extracted.offset)
        if inner in _SIMPLE:
            if node.mimic:
                raise NotImplementedError(
                    f"joint {i} '{name}': mimic of {inner} is not a Pinocchio mimic type"
                )
            node.kind = _SIMPLE[inner]
            if node.kind == JointKind.UNIVERSAL:
                e = jm.extract()
                node.axis = _unit_axis(e.axis1, i, name, inner)
                node.axis2 = _unit_axis(e.axis2, i, name, inner)
            elif node.kind == JointKind.ELLIPSOID:
                e = jm.extract()
                node.radii = np.array([e.radius_x, e.radius_y, e.radius_z], dtype=np.float64)
        else:
            kind, unbounded = _one_dof_kind(inner)
            if kind is None:
                raise NotImplementedError(
                    f"joint {i} '{name}' has type {type_name}"
                    + (f" (mimicking {inner})" if node.mimic else "")
                    + f", which DualModel does not handle; supported: {', '.join(SUPPORTED_JOINT_TYPES)}"
                )
            node.kind = kind
            node.unbounded = unbounded
            axis, pitch = self._probe_screw(jm, node, q_probe, self._v_probe, i, name, inner)
            node.axis = axis
            node.pitch = pitch
        nodes.append(node)
        return len(nodes) - 1

    @staticmethod
    def _probe_screw(jm, node, q_probe, v_probe, i, name, inner):
        """Axis u and pitch h of a one-dof joint from Pinocchio's joint velocity at v = 1.

        ``jdata.v`` = scaling·(h u, u) is read (not ``jdata.S``: for a mimic helical joint
        Pinocchio 4.1's S lacks the pitch term, although its M and v have it), because
        RevoluteUnboundedUnaligned exposes no axis to Python and a mimic joint hides the
        mimicking model. Attributes are used where Python exposes them.
        """
        suffix = inner[len("JointModel") :]
        if node.mimic and suffix == "HelicalUnaligned":
            raise NotImplementedError(
                f"joint {i} '{name}' is a JointModelMimic of JointModelHelicalUnaligned: Pinocchio"
                " 4.1 does not expose its axis and crashes when evaluating it"
            )
        tail = suffix[-1]
        if tail in "XYZ" and suffix[:-1] in ("R", "RUB", "P", "H"):
            axis = np.array(_AXES[tail])
            pitch = 0.0
            if suffix[:-1] == "H":
                if node.mimic:
                    vel = _probe_velocity(jm, q_probe, v_probe)
                    k = "XYZ".index(tail)
                    pitch = float(vel[k] / vel[3 + k])
                else:
                    pitch = float(jm.extract().pitch)
            return axis, pitch
        vel = _probe_velocity(jm, q_probe, v_probe)
        scale = node.scaling if node.mimic else 1.0
        if scale == 0.0:
            raise NotImplementedError(
                f"joint {i} '{name}': a mimic joint with scaling 0 and an unaligned axis hides"
                " its axis from Python"
            )
        vel = vel / scale
        lin, ang = vel[:3], vel[3:]
        if node.kind == JointKind.PRISMATIC:
            return _unit_axis(lin, i, name, inner), 0.0
        axis = _unit_axis(ang, i, name, inner)
        pitch = float(jm.extract().pitch) if node.kind == JointKind.HELICAL else 0.0
        return axis, pitch

    def _velocity_matrix(self, k: int):
        """Constant matrices of the LOCAL twist recursion of node k (one-dof nodes).

        vₖ = Σ_m g_m(θ) G_m v_parent + S q̇ with Δ(M_j)ᵀ = Σ g_m K_m, G_m = K_m Δ(P)ᵀ.
        Revolute: g = (1, cos θ, sin θ), K = blockdiag(uuᵀ), blockdiag(I − uuᵀ),
        blockdiag(−ũ); prismatic: g = (1, x), K = (I, [[0, 0], [−ũ, 0]]); helical:
        g = (1, cos θ, sin θ, θ cos θ, θ sin θ) with the extra −hθ ũ coupling. Returns the
        ``(6, 6k + 1)`` matrix [G_1 … G_k, S] (the last column multiplies q̇), or None.
        """
        nd = self._nodes[k]
        if nd.kind not in (JointKind.REVOLUTE, JointKind.PRISMATIC, JointKind.HELICAL):
            return None
        u = nd.axis
        X = self.placement_act_inv[k]
        uu = np.outer(u, u)
        U = skew(u)
        Z = np.zeros((3, 3))

        def blk(a, b, c):
            return np.block([[a, Z], [b, c]])

        if nd.kind == JointKind.PRISMATIC:
            Ks = [np.eye(6), blk(Z, -U, Z)]
        else:
            rot = [uu, np.eye(3) - uu, -U]
            Ks = [blk(R, Z, R) for R in rot]
            if nd.kind == JointKind.HELICAL:
                h = nd.pitch
                Ks += [blk(Z, -h * U @ rot[1], Z), blk(Z, -h * U @ rot[2], Z)]
        G = [K @ X for K in Ks]
        return np.concatenate(G + [self.nodes_screw[k][:, None]], axis=1)

    def _build_frames(self, model) -> None:
        self.frames_parent_joint = np.array([f.parentJoint for f in model.frames], dtype=np.int64)
        self.frames_placement = np.array([dq_from_se3(f.placement) for f in model.frames])
        self.frames_right_matrix = np.array([dq_right_matrix(p) for p in self.frames_placement])
        self.frames_act_inv = np.array(
            [action_matrix_6(dq_conjugate(p)) for p in self.frames_placement]
        )

    def _build_unit_blocks(self) -> None:
        """(start, length, joint index, label) of the unit-norm blocks of q."""
        blocks = []
        for k in range(1, self.n_nodes):
            kind = self.nodes_kind[k]
            if self.nodes_mimic[k]:
                continue
            j = int(self.nodes_joint[k])
            iq = int(self.nodes_idx_q[k])
            if kind == JointKind.FREEFLYER:
                blocks.append((iq + 3, 4, j, "quaternion (qx, qy, qz, qw)"))
            elif kind == JointKind.SPHERICAL:
                blocks.append((iq, 4, j, "quaternion (qx, qy, qz, qw)"))
            elif kind == JointKind.PLANAR:
                blocks.append((iq + 2, 2, j, "(cos θ, sin θ)"))
            elif kind == JointKind.REVOLUTE and self.nodes_unbounded[k]:
                blocks.append((iq, 2, j, "(cos θ, sin θ)"))
        self.unit_blocks = tuple(blocks)

    def _build_support(self) -> None:
        """Ancestor masks: ``support_nodes[i]`` = nodes on the path universe → joint i."""
        n = self.n_nodes
        anc = np.zeros((n, n), dtype=bool)
        for k in range(1, n):
            p = int(self.nodes_parent[k])
            anc[k] = anc[p]
            anc[k, k] = True
        self.node_ancestors = anc
        self.support_nodes = anc[self.joint_node]

    # --- lookups ----------------------------------------------------------------------------
    def joint_id(self, joint) -> int:
        """Index of a joint given by name or index; ``KeyError`` listing close names."""
        return _lookup(joint, self.joint_names, "joint", self.name)

    def frame_id(self, frame) -> int:
        """Index of a frame given by name or index; ``KeyError`` listing close names."""
        return _lookup(frame, self.frame_names, "frame", self.name)

    # --- input checks -----------------------------------------------------------------------
    def check_configuration(self, q, non_unit: str = "warn", *, finite: bool = True,
                            unit: bool = True) -> np.ndarray:
        """q as float64 ``(*batch, nq)`` with unit blocks projected, or a clear error.

        Wrong length or dtype (bool, complex, strings, objects), NaN or inf raise
        ``ValueError``/``TypeError`` naming the robot, nq and the joint. Unit-norm blocks
        (free-flyer and spherical quaternions (qx, qy, qz, qw), (cos θ, sin θ) of unbounded
        revolute and planar joints) are always normalised; if one's norm differs from 1 by
        more than ``UNIT_BLOCK_TOLERANCE`` (1e-10), ``non_unit="warn"`` (default) emits a
        :class:`NonUnitConfigurationWarning` and ``non_unit="raise"`` raises
        :class:`NonUnitConfigurationError` (a ``ValueError``).
        A zero block always raises. (Pinocchio itself uses such blocks unnormalised, which
        gives non-rigid placements.)

        ``finite=False`` skips the NaN/inf scan and ``unit=False`` the unit blocks (for
        callers that do both themselves, as the compiled kernel does, and call this again
        to report what they found).
        """
        if non_unit not in ("warn", "raise"):
            raise ValueError(f"non_unit must be 'warn' or 'raise', got {non_unit!r}")
        q = _as_real(q, "q", self.nq, "nq", self, finite)
        if not self.unit_blocks or not unit:
            return q
        q = q.copy()
        for start, length, j, label in self.unit_blocks:
            block = q[..., start : start + length]
            norm = np.sqrt(np.einsum("...i,...i->...", block, block))
            if np.any(norm == 0.0):
                raise ValueError(
                    f"q[{start}:{start + length}], the {label} of joint {j} "
                    f"'{self.joint_names[j]}' of robot '{self.name}', is zero and cannot be"
                    " normalised"
                )
            defect = np.abs(norm - 1.0)
            if np.any(defect > UNIT_BLOCK_TOLERANCE):
                where = ""
                if defect.ndim:
                    where = f" (first at batch index {tuple(np.argwhere(defect > UNIT_BLOCK_TOLERANCE)[0].tolist())})"
                msg = (
                    f"q[{start}:{start + length}], the {label} of joint {j} "
                    f"'{self.joint_names[j]}' of robot '{self.name}', has norm "
                    f"{float(np.ravel(norm)[np.argmax(np.ravel(defect))]):.12g} ≠ 1{where}"
                )
                if non_unit == "raise":
                    raise NonUnitConfigurationError(msg + "; normalise it (non_unit='raise')")
                warnings.warn(
                    msg + "; it has been normalised (pass non_unit='raise' to reject)",
                    NonUnitConfigurationWarning,
                    stacklevel=3,
                )
            q[..., start : start + length] = block / norm[..., None]
        return q

    def broadcast_batches(self, q: np.ndarray, v: np.ndarray | None) -> tuple:
        """``(q, v, batch)``: checked q ``(*bq, nq)`` and v ``(*bv, nv)`` (or None) broadcast
        to one batch shape (numpy's rules; views, no copies), or a ``ValueError`` naming
        both batch shapes."""
        batch = q.shape[:-1]
        if v is None or v.shape[:-1] == batch:
            return q, v, batch
        try:
            batch = np.broadcast_shapes(batch, v.shape[:-1])
        except ValueError:
            raise ValueError(
                f"q and v must have batch shapes that broadcast (robot '{self.name}'), got q "
                f"{shape_text(q.shape)} (batch {shape_text(q.shape[:-1])}) and v "
                f"{shape_text(v.shape)} (batch {shape_text(v.shape[:-1])})"
            ) from None
        return (np.broadcast_to(q, batch + (self.nq,)), np.broadcast_to(v, batch + (self.nv,)),
                batch)

    def check_velocity(self, v, *, finite: bool = True) -> np.ndarray:
        """v as float64 ``(*batch, nv)``, or a clear error naming nv and the robot.

        ``finite=False`` skips the NaN/inf scan (see :meth:`check_configuration`).
        """
        return _as_real(v, "v", self.nv, "nv", self, finite)

    # --- computation ------------------------------------------------------------------------
    def forward_kinematics(
        self,
        q,
        v=None,
        *,
        non_unit: str = "warn",
        chunk_size: int | None = None,
        backend: str = "auto",
    ):
        """Batched forward kinematics (and twists with ``v``) in dual form.

        ``backend="auto"`` (default) runs the compiled kernel of :mod:`dualkin.bridge.fast`
        when numba is installed and the batch has at least ``fast.AUTO_MIN_BATCH``
        elements, else the numpy reference; ``"numba"`` always the kernel, ``"numpy"``
        always the reference implementation :func:`dualkin.bridge.fk.forward_kinematics`
        (see there for the arguments and the result). ``chunk_size`` bounds the reference's
        temporaries; the kernel has none per configuration and ignores it, so "auto" with a
        ``chunk_size`` runs the reference. For 10⁷ configurations in bounded memory use
        :func:`dualkin.bridge.chunked.forward_kinematics_chunked`.
        Both return the same result type and agree to ≤ 1e-14.
        """
        if backend == "numpy" or (backend == "auto" and chunk_size is not None):
            from .fk import forward_kinematics

            return forward_kinematics(self, q, v, non_unit=non_unit, chunk_size=chunk_size)
        if backend not in ("numba", "auto"):
            raise ValueError(f"backend must be 'numpy', 'numba' or 'auto', got {backend!r}")
        from .fast import forward_kinematics as fast_forward_kinematics

        return fast_forward_kinematics(self, q, v, non_unit=non_unit, backend=backend)

    def neutral(self) -> np.ndarray:
        """Pinocchio's neutral configuration ``(nq,)``."""
        import pinocchio as pin

        return np.array(pin.neutral(self.model))

    def __repr__(self) -> str:
        kinds = sorted({JointKind(k).name for k in self.nodes_kind[1:]})
        return (
            f"DualModel('{self.name}', nq={self.nq}, nv={self.nv}, njoints={self.njoints},"
            f" nframes={self.nframes}, kinds={kinds})"
        )


def tail_index(axis_letter: str) -> int:
    return "XYZ".index(axis_letter)


def _identity8() -> np.ndarray:
    out = np.zeros(8)
    out[0] = 1.0
    return out


def _one_dof_kind(type_name: str):
    """(kind, unbounded) of a Pinocchio one-dof joint type name, or (None, False)."""
    s = type_name[len("JointModel") :] if type_name.startswith("JointModel") else type_name
    table = {
        "RevoluteUnaligned": (JointKind.REVOLUTE, False),
        "RevoluteUnboundedUnaligned": (JointKind.REVOLUTE, True),
        "PrismaticUnaligned": (JointKind.PRISMATIC, False),
        "HelicalUnaligned": (JointKind.HELICAL, False),
    }
    if s in table:
        return table[s]
    if len(s) >= 2 and s[-1] in "XYZ":
        head = s[:-1]
        if head == "R":
            return JointKind.REVOLUTE, False
        if head == "RUB":
            return JointKind.REVOLUTE, True
        if head == "P":
            return JointKind.PRISMATIC, False
        if head == "H":
            return JointKind.HELICAL, False
    return None, False


def _probe_velocity(jm, q_probe, v_probe) -> np.ndarray:
    """Pinocchio's ``jdata.v`` ``[v, ω]`` (6,) of a one-dof joint at ``q_probe`` and v = 1."""
    jd = jm.createData()
    jm.calc(jd, q_probe, v_probe)
    return np.asarray(jd.v.vector, dtype=np.float64).reshape(6)


def _unit_axis(axis, i, name, type_name) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64).reshape(3)
    norm = float(np.linalg.norm(axis))
    if abs(norm - 1.0) > 1e-9:
        raise ValueError(
            f"joint {i} '{name}' ({type_name}) has an axis of norm {norm:.12g}: Pinocchio uses"
            " it unnormalised, which makes its placements non-rigid; build the model with a"
            " unit axis"
        )
    return axis / norm


def _lookup(key, names, what: str, robot: str) -> int:
    if isinstance(key, (bool, np.bool_)):
        raise TypeError(f"{what} must be a name or an index, got {key!r}")
    if isinstance(key, (int, np.integer)):
        k = int(key)
        if not 0 <= k < len(names):
            raise IndexError(
                f"{what} index {k} is out of range for robot '{robot}' (0 … {len(names) - 1})"
            )
        return k
    if isinstance(key, str):
        try:
            return names.index(key)
        except ValueError:
            close = difflib.get_close_matches(key, names, n=5, cutoff=0.5)
            hint = f"; close matches: {', '.join(close)}" if close else ""
            raise KeyError(f"robot '{robot}' has no {what} named '{key}'{hint}") from None
    raise TypeError(f"{what} must be a name or an index, got {type(key).__name__}")


def _as_real(value, name: str, size: int, size_name: str, dm: DualModel,
             finite: bool = True) -> np.ndarray:
    arr = np.asarray(value)
    if arr.dtype == object or arr.dtype.kind not in "iuf":
        raise TypeError(
            f"{name} must be a real array of shape (*batch, {size}) ({size_name} = {size} for"
            f" robot '{dm.name}'), got dtype {arr.dtype}"
        )
    arr = arr.astype(np.float64, copy=False)
    if arr.ndim == 0 or arr.shape[-1] != size:
        raise ValueError(
            f"{name} must have shape (*batch, {size}) ({size_name} = {size} for robot"
            f" '{dm.name}'), got shape {shape_text(arr.shape)}"
        )
    # one reduction without a temporary decides the common case: the sum of finite values
    # is finite unless it overflows, and only then (or for a NaN/inf) is every entry checked
    if (finite and arr.size and not np.isfinite(np.add.reduce(arr, axis=None))
            and not np.isfinite(arr).all()):
        bad = tuple(np.argwhere(~np.isfinite(arr))[0].tolist())
        comp = bad[-1]
        who = _component_owner(dm, comp, name)
        raise ValueError(
            f"{name} must be finite, but {name}{list(bad)} = {float(arr[bad])!r}{who} (robot '{dm.name}')"
        )
    return arr


def _component_owner(dm: DualModel, comp: int, name: str) -> str:
    idx = dm.nodes_idx_q if name == "q" else dm.nodes_idx_v
    size = dm.nodes_nq if name == "q" else dm.nodes_nv
    for k in range(1, dm.n_nodes):
        if not dm.nodes_mimic[k] and idx[k] <= comp < idx[k] + size[k]:
            j = int(dm.nodes_joint[k])
            return f" (joint {j} '{dm.joint_names[j]}')"
    return ""
