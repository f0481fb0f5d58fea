"""``DualModel``: a ``pin.Model`` as immutable tables of dual quaternions and screws.

Pinocchio's split: a :class:`DualModel` holds what never changes (the tree, each node's
joint kind, constant placement and screw data), built once; the buffers of a batch live in
a :class:`~dualkin.bridge.data.DualData` (``dm.create_data(n)``, like
``model.createData()``), and ``dm.forward_kinematics(q, v, data=…)`` runs the engine
(:mod:`dualkin.bridge.engine`) on them. This module sits at the bottom of the bridge:
nothing it imports imports it back.

The tree is flattened into *nodes*: one per elementary joint (a composite joint becomes a
chain of nodes), node 0 the universe, parents before children. Per node, in plain arrays:

* ``nodes_kind`` (:class:`~dualkin.bridge.joints.JointKind`), ``nodes_parent``,
  ``nodes_joint`` (Pinocchio joint of the node), ``nodes_idx_q`` / ``nodes_idx_v`` (where it
  reads q and v; a mimic node the mimicked joint's), ``nodes_nq`` / ``nodes_nv``,
  ``nodes_ext_v`` (its first column in Pinocchio's extended Jacobian), ``nodes_unbounded``,
  ``nodes_mimic``, ``nodes_scaling`` / ``nodes_offset`` (mimic: θ = scaling·q + offset);
* ``nodes_placement`` ``(n, 8)``: the constant unit dual quaternion P of the node's frame
  before its motion (``model.jointPlacements``, times a composite's sub-placements),
  components [r_w, r_x, r_y, r_z, s_w, s_x, s_y, s_z];
* ``nodes_params`` ``(n, 12)``: axis, second axis, pitch, radii, scaling, offset (the row
  layout of :data:`dualkin.bridge.joints.PARAMETERS`); ``nodes_screw`` ``(n, 6)`` (ω; v)
  of one-dof nodes, times the mimic scaling;
* ``nodes_basis`` ``(n, 8, 8)``: the products P ⊗ E_m of the placement with the joint's
  basis (:func:`dualkin.bridge.joints.basis`, zero rows beyond it), so that the node's
  parent-relative placement is Σ_m c_m(q) P ⊗ E_m.

Conventions (docs/design.md): quaternions (w, x, y, z); pose q̂ = r + ε½pr; twist ω + εv;
joint indexing is Pinocchio's (joint 0 = universe); frames are ``model.frames``.
"""

from __future__ import annotations

import difflib
import re
import warnings

import numpy as np

from .._validation import shape_text
from ..quaternion import DualQuaternion
from . import joints
from .joints import NQ_NV, UNIT_BLOCK_TOLERANCE, JointKind

__all__ = [
    "DualModel",
    "JointKind",
    "NonUnitConfigurationError",
    "NonUnitConfigurationWarning",
    "SUPPORTED_JOINT_TYPES",
    "UNIT_BLOCK_TOLERANCE",
]



class NonUnitConfigurationWarning(UserWarning):
    """A unit-norm block of q was not unit and has been normalised."""


class NonUnitConfigurationError(ValueError):
    """A unit-norm block of q is not unit and ``non_unit="raise"`` was asked for."""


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


def dq_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dual-quaternion product of two ``(8,)`` arrays [r; s] (Eq. 21)."""
    q = DualQuaternion._new(a[:4], a[4:]) * DualQuaternion._new(b[:4], b[4:])
    return np.concatenate([q.real, q.dual])


def dq_from_se3(M) -> np.ndarray:
    """``(8,)`` unit dual quaternion [r; ½ p r] of a ``pin.SE3`` (r with w ≥ 0)."""
    q = DualQuaternion.from_matrix(np.asarray(M.homogeneous), "placement")
    return np.concatenate([q.real, q.dual])


_IDENTITY8 = np.eye(8)[0]


class _Node:
    """One elementary joint while the tables are built."""

    def __init__(self, kind, parent, joint, placement, type_name=""):
        self.kind, self.parent, self.joint = kind, parent, joint
        self.placement, self.type_name = placement, type_name
        self.idx_q = self.idx_v = self.ext_v = -1
        self.unbounded = self.mimic = False
        self.scaling, self.offset, self.pitch = 1.0, 0.0, 0.0
        self.axis, self.axis2, self.radii = np.zeros(3), np.zeros(3), np.zeros(3)


class DualModel:
    """A ``pin.Model`` in dual form: unit dual quaternions of the placements, screws of the joints.

    Built once (``DualModel(model)``); ``create_data(n)`` makes the buffers of a batch and
    ``forward_kinematics(q, v=None, *, data=None, backend="auto")`` runs batched FK and
    twist propagation. Every joint type of Pinocchio 4.1 is supported
    (:mod:`dualkin.bridge.joints`); any other raises ``NotImplementedError`` naming the joint.
    The tables (module docstring) are read-only arrays.

    Conventions (docs/design.md): quaternions (w, x, y, z); pose q̂ = r + ε½pr; twist
    ω + εv (Pinocchio ``Motion.vector`` is [v, ω]); joint indexing is Pinocchio's (joint 0
    = universe, ``res.placements[..., i]`` == ``data.oMi[i]``); frames are ``model.frames``.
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
        self.joint_types = ("universe",) + tuple(
            model.joints[i].shortname() for i in range(1, self.njoints))
        self._build_nodes(model, pin)
        self._build_frames(model)
        self._build_unit_blocks()
        for value in vars(self).values():
            if isinstance(value, np.ndarray):
                value.flags.writeable = False

    # --- construction -----------------------------------------------------------------------
    def _build_nodes(self, model, pin) -> None:
        mimic_of = {}
        if hasattr(model, "mimicking_joints"):
            mimic_of = dict(zip(list(model.mimicking_joints), list(model.mimicked_joints)))
        q_probe = pin.neutral(model)
        self._v_probe = np.ones(model.nv)
        nodes: list[_Node] = [_Node(JointKind.FIXED, -1, 0, _IDENTITY8.copy())]
        joint_node = [0]
        for i in range(1, self.njoints):
            parent_node = joint_node[int(model.parents[i])]
            placement = dq_from_se3(model.jointPlacements[i])
            joint_node.append(self._add_joint(nodes, model.joints[i], i, self.joint_names[i],
                                              parent_node, placement, q_probe, mimic_of, pin,
                                              None))
        self.joint_node = np.array(joint_node, dtype=np.int64)
        n = self.n_nodes = len(nodes)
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
        self.nodes_nq = np.array([2 if nd.unbounded else NQ_NV[nd.kind][0] for nd in nodes],
                                 dtype=np.int64)
        self.nodes_nv = np.array([NQ_NV[nd.kind][1] for nd in nodes], dtype=np.int64)
        prm = np.zeros((n, joints.N_PARAMETERS))
        for k, nd in enumerate(nodes):
            prm[k, 0:3], prm[k, 3:6], prm[k, 6], prm[k, 7:10] = nd.axis, nd.axis2, nd.pitch, nd.radii
            prm[k, 10], prm[k, 11] = nd.scaling, nd.offset
        self.nodes_params = prm
        self.nodes_mode = (self.nodes_unbounded * joints.UNBOUNDED
                           + self.nodes_mimic * joints.MIMIC).astype(np.int64)
        screw = np.zeros((n, 6))
        for k in range(n):
            if self.nodes_kind[k] in joints.ONE_DOF:
                screw[k] = joints.subspace_velocity(int(self.nodes_kind[k]), prm[k], 1.0,
                                                    *([0.0] * 9))
        self.nodes_screw = screw
        self.nodes_basis = np.zeros((n, 8, 8))
        self.nodes_basis_size = np.zeros(n, dtype=np.int64)
        for k, nd in enumerate(nodes):
            E = joints.basis(int(nd.kind), prm[k])
            self.nodes_basis_size[k] = len(E)
            self.nodes_basis[k, : len(E)] = [dq_product(nd.placement, e) for e in E]
        anc = np.zeros((n, n), dtype=bool)
        for k in range(1, n):
            anc[k] = anc[self.nodes_parent[k]]
            anc[k, k] = True
        #: ``node_ancestors[k, j]``: node j lies on the path from the universe to node k
        self.node_ancestors = anc
        self.is_chain_of_simple_joints = bool(np.array_equal(self.joint_node,
                                                             np.arange(self.njoints)))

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
                    P = dq_product(placement, P)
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

    def _build_frames(self, model) -> None:
        self.frames_parent_joint = np.array([f.parentJoint for f in model.frames], dtype=np.int64)
        self.frames_node = self.joint_node[self.frames_parent_joint]
        self.frames_placement = np.array([dq_from_se3(f.placement) for f in model.frames])

    def _build_unit_blocks(self) -> None:
        """(start, length, joint index, label) of the unit-norm blocks of q."""
        blocks = []
        for k in range(1, self.n_nodes):
            block = joints.unit_block(int(self.nodes_kind[k]), bool(self.nodes_unbounded[k]))
            if block is not None and not self.nodes_mimic[k]:
                offset, length, label = block
                blocks.append((int(self.nodes_idx_q[k]) + offset, length,
                               int(self.nodes_joint[k]), label))
        self.unit_blocks = tuple(blocks)

    # --- lookups ----------------------------------------------------------------------------
    def joint_id(self, joint) -> int:
        """Index of a joint given by name or index; ``KeyError`` listing close names."""
        return _lookup(joint, self.joint_names, "joint", self.name)

    def frame_id(self, frame) -> int:
        """Index of a frame given by name or index; ``KeyError`` listing close names."""
        return _lookup(frame, self.frame_names, "frame", self.name)

    # --- input checks -----------------------------------------------------------------------
    def check_configuration(self, q, non_unit: str = "warn") -> np.ndarray:
        """q as float64 ``(*batch, nq)`` with unit blocks normalised, or a clear error.

        Wrong length or dtype (bool, complex, strings, objects), NaN or inf raise
        ``ValueError``/``TypeError`` naming the robot, nq and the joint. Unit-norm blocks
        (free-flyer and spherical quaternions (qx, qy, qz, qw), (cos θ, sin θ) of unbounded
        revolute and planar joints) are always normalised, without overflow or underflow
        for any finite entries; if one's norm differs from 1 by more than
        ``UNIT_BLOCK_TOLERANCE`` (1e-10), ``non_unit="warn"`` (default) emits a
        :class:`NonUnitConfigurationWarning` and ``non_unit="raise"`` raises
        :class:`NonUnitConfigurationError` (a ``ValueError``). A zero block always raises.
        (Pinocchio itself uses such blocks unnormalised, which gives non-rigid placements.)
        """
        if non_unit not in ("warn", "raise"):
            raise ValueError(f"non_unit must be 'warn' or 'raise', got {non_unit!r}")
        q = _as_real(q, "q", self.nq, "nq", self)
        if not self.unit_blocks:
            return q
        q = q.copy()
        for start, length, j, label in self.unit_blocks:
            block = q[..., start : start + length]
            scale = np.max(np.abs(block), axis=-1, keepdims=True)
            where = f"q[{start}:{start + length}], the {label} of joint {j} " \
                    f"'{self.joint_names[j]}' of robot '{self.name}',"
            if np.any(scale == 0.0):
                raise ValueError(f"{where} is zero and cannot be normalised")
            scaled = block / scale  # entries in [-1, 1]: the squares neither overflow nor underflow
            norm = np.sqrt(np.einsum("...i,...i->...", scaled, scaled))
            unit = scaled / norm[..., None]
            defect = np.abs(scale[..., 0] * norm - 1.0)
            if np.any(defect > UNIT_BLOCK_TOLERANCE):
                first = np.unravel_index(np.argmax(defect > UNIT_BLOCK_TOLERANCE), defect.shape)
                at = f" (first at batch index {tuple(int(i) for i in first)})" if defect.ndim else ""
                msg = f"{where} has norm {float((scale[..., 0] * norm)[first]):.12g} ≠ 1{at}"
                if non_unit == "raise":
                    raise NonUnitConfigurationError(msg + "; normalise it (non_unit='raise')")
                warnings.warn(msg + "; it has been normalised (pass non_unit='raise' to reject)",
                              NonUnitConfigurationWarning, stacklevel=4)
            q[..., start : start + length] = unit
        return q

    def check_velocity(self, v) -> np.ndarray:
        """v as float64 ``(*batch, nv)``, or a clear error naming nv and the robot."""
        return _as_real(v, "v", self.nv, "nv", self)

    def broadcast_batches(self, q: np.ndarray, v: np.ndarray | None) -> tuple:
        """``(q, v, batch)``: q ``(*bq, nq)`` and v ``(*bv, nv)`` (or None) broadcast to one
        batch shape (views), or a ``ValueError`` naming both batch shapes."""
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

    # --- computation ------------------------------------------------------------------------
    def create_data(self, n: int = 1, *, velocities: bool = True):
        """Buffers for batches of up to ``n`` configurations (:class:`~dualkin.bridge.data.DualData`).

        Like ``model.createData()``: pass it as ``forward_kinematics(q, v, data=data)`` and
        the result's arrays are views into it, overwritten by the next call with that data.
        """
        from .data import DualData

        return DualData(self, n, velocities=velocities)

    def forward_kinematics(self, q, v=None, *, data=None, backend: str = "auto",
                           non_unit: str = "warn"):
        """Batched forward kinematics (and twists with ``v``) in dual form.

        Args:
            q: configurations ``(*batch, nq)`` in Pinocchio's layout (free-flyer
                (x, y, z, qx, qy, qz, qw), unbounded revolute (cos θ, sin θ), …).
            v: velocities ``(*batch, nv)`` or None; the batch shapes of q and v broadcast.
            data: a :class:`~dualkin.bridge.data.DualData` from :meth:`create_data` to
                compute in (the result's arrays are views into it, valid until the next call
                with that data), or None for a result the caller owns.
            backend: ``"numba"`` (compiled kernels), ``"numpy"`` (the readable reference)
                or ``"auto"`` (numba when it can be imported).
            non_unit: unit-norm blocks of q that are not unit are normalised with a
                :class:`NonUnitConfigurationWarning` (``"warn"``) or rejected (``"raise"``).

        Returns:
            :class:`~dualkin.bridge.result.KinematicsResult`. The backends agree to ≤ 1e-14.
        """
        return _engine().forward_kinematics(self, q, v, data=data, backend=backend,
                                            non_unit=non_unit)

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


_ENGINE = None


def _engine():
    """The engine module, imported on the first call (it imports nothing back from here)."""
    global _ENGINE
    if _ENGINE is None:
        from . import engine

        _ENGINE = engine
    return _ENGINE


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


def _as_real(value, name: str, size: int, size_name: str, dm: DualModel) -> np.ndarray:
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
    if arr.size and not np.isfinite(arr).all():
        bad = tuple(np.argwhere(~np.isfinite(arr))[0].tolist())
        who = _component_owner(dm, bad[-1], name)
        raise ValueError(
            f"{name} must be finite, but {name}{list(bad)} = {float(arr[bad])!r}{who}"
            f" (robot '{dm.name}')"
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
