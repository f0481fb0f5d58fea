"""Batched forward kinematics and twist propagation in dual form.

``forward_kinematics(dm, q, v=None)`` (also ``DualModel.forward_kinematics``) takes
``q`` of shape ``(*batch, nq)`` and ``v`` of shape ``(*batch, nv)`` and returns a
:class:`KinematicsResult` with

* ``placements``: world placements of every joint as unit dual quaternions,
  batch ``(*batch, njoints)`` — ``data.oMi``;
* ``parent_placements``: parent-relative placements — ``data.liMi``;
* ``frame_placements``: world placements of every frame — ``data.oMf``;
* ``twists``: the LOCAL dual twist ω + εv of every joint — ``data.v``; and
  :meth:`KinematicsResult.joint_twists` / :meth:`KinematicsResult.frame_twists` in the
  LOCAL, WORLD and LOCAL_WORLD_ALIGNED reference frames (``getFrameVelocity``);
* Cayley-n coordinates (``placements.cayley(n)``) and their rates
  v̇ = dcay_n⁻¹(v) ω (:meth:`KinematicsResult.cayley_rates`, MATH.md §1.8);
* Jacobians (:mod:`dualkin.bridge.jacobians`), as methods of the result.

The algorithm (PERF.md). Each node's local transform is a linear combination
M_j(q) = Σ c_m(q) E_m of constant dual quaternions (:func:`dualkin.bridge.model.basis_of`),
so oMᵢ = oM_parent ⊗ P ⊗ M_j is a single product of the precomputed 8×8k matrix
[R(P⊗E_1) … R(P⊗E_k)] with the coefficients times the parent's dual quaternion. A revolute
joint's coefficients are (cos θ/2, sin θ/2), obtained from one vectorised ``tan(θ/4)``
as the Cayley map (1 − t² + 2t u)/(1 + t²) of the modified Rodrigues vector t u (paper
Eq. (35) cay(σ) = (1 + σ)²/(1 + |σ|²) with σ = tan(α/4) u, Eq. (38)); numpy's float64
``tan`` is vectorised here (≈ 3 ns), its ``sin``/``cos`` are not (≈ 22 ns). The LOCAL
twist recursion
vᵢ = Δ(ᵖMᵢ)ᵀ v_parent + S q̇ (Pinocchio's ``liMi.actInv(v[parent]) + jdata.v``) is
linear in (1, cos θ, sin θ) likewise. Python loops run over nodes only (and over chunks
of the batch that keep the working set in cache); every batch is vectorised.
"""

from __future__ import annotations

import math

import numpy as np

from ..algebra import DualVector
from ..quaternion import DualQuaternion
from .model import (
    DualModel,
    JointKind,
    dqmul,
    qmul,
    rotation_rows,
    translation_rows,
)

__all__ = [
    "forward_kinematics",
    "KinematicsResult",
    "Placements",
    "Twists",
    "REFERENCE_FRAMES",
    "DEFAULT_CHUNK_SIZE",
]

#: batch elements processed per pass over the joints (keeps the working set in cache).
#: Measured here: 3000–6000 are equally good, 2048 is 1.5–2× slower (power-of-two row
#: strides alias in the caches), 8192 makes OpenBLAS go multithreaded (erratic on 2 shared
#: cores, see :data:`BLAS_SINGLE_THREAD_MNK`).
DEFAULT_CHUNK_SIZE = 4608

#: every small matmul (m × k) @ (k × n) is split into column blocks with m·k·n below this,
#: under OpenBLAS's multithreading threshold: its threads are slower than one core when
#: another process shares the machine (measured: up to 30× slower at 8 × 16 × 8192)
BLAS_SINGLE_THREAD_MNK = 600_000


def small_matmul(A: np.ndarray, B: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``A @ B`` (broadcasting leading axes) in column blocks that keep OpenBLAS single-threaded."""
    m, k = A.shape[-2:]
    n = B.shape[-1]
    lead = int(np.prod(np.broadcast_shapes(A.shape[:-2], B.shape[:-2]), dtype=np.int64))
    cols = max(1, BLAS_SINGLE_THREAD_MNK // max(1, m * k * max(1, lead)))
    if n <= cols:
        return np.matmul(A, B, out=out)
    if out is None:
        out = np.empty(np.broadcast_shapes(A.shape[:-2], B.shape[:-2]) + (m, n))
    for a in range(0, n, cols):
        np.matmul(A, B[..., a : a + cols], out=out[..., a : a + cols])
    return out

#: accepted names of the reference frames (also ``pin.LOCAL`` etc.)
REFERENCE_FRAMES = ("local", "world", "local_world_aligned")


def reference_name(reference) -> str:
    """'local' | 'world' | 'local_world_aligned' from a string or a ``pin.ReferenceFrame``."""
    if isinstance(reference, str):
        key = reference.lower()
        aliases = {"lwa": "local_world_aligned", "spatial": "world", "body": "local"}
        key = aliases.get(key, key)
        if key in REFERENCE_FRAMES:
            return key
        raise ValueError(
            f"reference must be one of {', '.join(REFERENCE_FRAMES)} (or pin.LOCAL, pin.WORLD,"
            f" pin.LOCAL_WORLD_ALIGNED), got {reference!r}"
        )
    name = str(getattr(reference, "name", reference)).lower()
    if name in REFERENCE_FRAMES:
        return name
    raise ValueError(
        f"reference must be one of {', '.join(REFERENCE_FRAMES)} or a pin.ReferenceFrame,"
        f" got {reference!r}"
    )


# --- result value objects -------------------------------------------------------------------
class Placements(DualQuaternion):
    """Unit dual quaternions r + ε½pr of placements, batch ``(*batch, …)``; components (w,x,y,z).

    A :class:`~dualkin.quaternion.DualQuaternion` with conversions for robot results:
    :meth:`tensor` (orthogonal dual tensors Δ(q̂), Eq. 24), :meth:`cayley` (Cayley-n
    coordinates), :meth:`homogeneous` ``(…, 4, 4)``, :meth:`xyzquat` ``(…, 7)`` (Pinocchio
    order x, y, z, qx, qy, qz, qw) and :meth:`se3` (``pin.SE3`` objects). Arrays may be
    non-contiguous views of the FK buffers (they alias them; copy() to detach).
    """

    __slots__ = ()

    def cayley(self, n: int, branch="auto") -> DualVector:
        """Cayley-n coordinates **v** with cay_n(**v**) = the pose (Eq. 46/47/49).

        ``branch``: an int 0 … n−1 (principal branch 0: v = tan(α/2n) u with the dual angle
        α and dual axis u) or ``"auto"`` (per element, the branch farthest from its
        singularity). Needs :func:`dualkin.cayley.cayley_inverse`.
        """
        try:
            from ..cayley import cayley_inverse
        except ImportError as exc:  # pragma: no cover - depends on the cayley layer
            raise NotImplementedError(
                "Cayley-n coordinates need dualkin.cayley.cayley_inverse, which is not"
                f" available in this build ({exc})"
            ) from None
        return cayley_inverse(DualQuaternion._new(self.real, self.dual), n, branch)

    def homogeneous(self) -> np.ndarray:
        """Homogeneous matrices ``(*batch, 4, 4)`` (== ``pin.SE3.homogeneous``)."""
        return self.matrix()

    def xyzquat(self) -> np.ndarray:
        """Pinocchio XYZQUAT ``(*batch, 7)``: translation then quaternion (x, y, z, w)."""
        out = np.empty(self.batch_shape + (7,))
        out[..., :3] = self.translation()
        out[..., 3:6] = self.real[..., 1:]
        out[..., 6] = self.real[..., 0]
        return out

    def se3(self):
        """``pin.SE3`` (unbatched) or a numpy object array of ``pin.SE3`` of the batch shape."""
        import pinocchio as pin

        H = self.homogeneous()
        if not self.batch_shape:
            return pin.SE3(H)
        flat = H.reshape(-1, 4, 4)
        out = np.empty(flat.shape[0], dtype=object)
        for k in range(flat.shape[0]):  # object conversion only, not computation
            out[k] = pin.SE3(flat[k])
        return out.reshape(self.batch_shape)


class Twists(DualVector):
    """Dual twists ω + εv (angular + ε·linear), batch ``(*batch, …)``.

    ``vector6()`` gives Pinocchio's ``Motion.vector`` layout ``[v, ω]`` ``(…, 6)`` and
    ``motion()`` ``pin.Motion`` objects. For LOCAL_WORLD_ALIGNED results (which are not
    twists of the paper, MATH.md §2) the real part is ω in world axes and the dual part
    is the velocity ṗ of the frame origin in world axes.
    """

    __slots__ = ()

    def vector6(self) -> np.ndarray:
        """``(*batch, 6)`` in Pinocchio's order [v, ω]."""
        return np.concatenate([self.dual, self.real], axis=-1)

    def motion(self):
        """``pin.Motion`` (unbatched) or an object array of them with the batch shape."""
        import pinocchio as pin

        vec = self.vector6()
        if not self.batch_shape:
            return pin.Motion(vec)
        flat = vec.reshape(-1, 6)
        out = np.empty(flat.shape[0], dtype=object)
        for k in range(flat.shape[0]):  # object conversion only
            out[k] = pin.Motion(flat[k])
        return out.reshape(self.batch_shape)


# --- the computation -----------------------------------------------------------------------
class _Plan:
    """Per-model precomputation of the FK loop (cached on the DualModel)."""

    def __init__(self, dm: DualModel):
        self.dm = dm
        kind = dm.nodes_kind
        self.angle_nodes = np.flatnonzero(
            (kind == JointKind.REVOLUTE) | (kind == JointKind.HELICAL)
        )
        self.prismatic_nodes = np.flatnonzero(kind == JointKind.PRISMATIC)
        self.angle_row = {int(k): r for r, k in enumerate(self.angle_nodes)}
        self.prismatic_row = {int(k): r for r, k in enumerate(self.prismatic_nodes)}
        an = self.angle_nodes
        self.angle_q = dm.nodes_idx_q[an]
        self.angle_unbounded = np.flatnonzero(dm.nodes_unbounded[an])
        self.angle_scaled = bool(np.any(dm.nodes_mimic[an]))
        self.angle_scale = dm.nodes_scaling[an][:, None]
        # rows of q read as a plain slice (a view, no gather) when they are consecutive and
        # used as they are (no (cos, sin) pairs, no mimic scaling, which rewrite theta)
        self.angle_slice = None
        aq = self.angle_q
        if (
            aq.size
            and not self.angle_unbounded.size
            and not self.angle_scaled
            and np.array_equal(aq, np.arange(aq[0], aq[0] + aq.size))
        ):
            self.angle_slice = slice(int(aq[0]), int(aq[0]) + int(aq.size))
        self.angle_offset = dm.nodes_offset[an][:, None]
        pn = self.prismatic_nodes
        self.prismatic_q = dm.nodes_idx_q[pn]
        self.prismatic_scaled = bool(np.any(dm.nodes_mimic[pn]))
        self.prismatic_scale = dm.nodes_scaling[pn][:, None]
        self.prismatic_offset = dm.nodes_offset[pn][:, None]
        self.revolute_in_angle = np.flatnonzero(kind[an] == JointKind.REVOLUTE)
        self.helical_in_angle = np.flatnonzero(kind[an] == JointKind.HELICAL)
        self.helical_half_pitch = 0.5 * dm.nodes_pitch[an][self.helical_in_angle][:, None]
        # (node, row) pairs as Python ints: no numpy scalars or enums in the per-call loops
        self.revolute_pairs = [(int(an[r]), int(r)) for r in self.revolute_in_angle]
        self.helical_pairs = [(int(an[r]), int(r)) for r in self.helical_in_angle]
        self.prismatic_pairs = [(int(k), r) for r, k in enumerate(pn)]
        grouped = set(int(k) for k in an) | set(int(k) for k in pn)
        self.generic_nodes = [k for k in range(1, dm.n_nodes) if k not in grouped]
        self.steps = []
        kmax = 1
        kvmax = 1
        for i in range(1, dm.n_nodes):
            k = dm.basis[i].shape[0]
            kmax = max(kmax, k)
            G = dm.velocity_matrix[i]
            if G is not None:
                kvmax = max(kvmax, G.shape[1])
            self.steps.append(
                (
                    i,
                    int(dm.nodes_parent[i]),
                    k,
                    dm.world_matrix[i],
                    dm.local_matrix[i],
                    G,
                    int(dm.nodes_idx_v[i]),
                    int(kind[i]),
                )
            )
        self.kmax = kmax
        self.kvmax = kvmax
        self.generic_velocity_nodes = [st[0] for st in self.steps if st[5] is None]


def _plan(dm: DualModel) -> _Plan:
    plan = getattr(dm, "_fk_plan", None)
    if plan is None:
        plan = _Plan(dm)
        dm._fk_plan = plan
    return plan


def forward_kinematics(
    dm: DualModel, q, v=None, *, non_unit: str = "warn", chunk_size: int | None = None
) -> KinematicsResult:
    """Placements (and, with ``v``, twists) of every joint and frame, batched.

    Args:
        dm: the :class:`~dualkin.bridge.DualModel`.
        q: configurations ``(*batch, nq)`` in Pinocchio's layout (free-flyer
            (x, y, z, qx, qy, qz, qw), unbounded revolute (cos θ, sin θ), …).
        v: velocities ``(*batch, nv)`` or None; batch shapes of q and v broadcast.
        non_unit: policy for unit-norm blocks of q that are not unit (free-flyer and
            spherical quaternions, (cos θ, sin θ) pairs): ``"warn"`` (default) normalises
            them with a :class:`~dualkin.bridge.model.NonUnitConfigurationWarning`,
            ``"raise"`` rejects them (``ValueError``). See
            :meth:`DualModel.check_configuration`.
        chunk_size: batch elements per pass (default :data:`DEFAULT_CHUNK_SIZE`).

    Returns:
        :class:`KinematicsResult`.
    """
    q = dm.check_configuration(q, non_unit)
    q, v, batch = dm.broadcast_batches(q, None if v is None else dm.check_velocity(v))
    n = math.prod(batch)
    chunk = int(chunk_size or DEFAULT_CHUNK_SIZE)
    if chunk < 1:
        raise ValueError(f"chunk_size must be ≥ 1, got {chunk_size}")
    plan = _plan(dm)
    qT = np.ascontiguousarray(q.reshape(n, dm.nq).T)
    vT = None if v is None else np.ascontiguousarray(v.reshape(n, dm.nv).T)
    buf = _run(dm, plan, qT, vT, n, chunk)
    return KinematicsResult(dm, batch, q, v, buf[0], buf[1], _LazyCoefficients(dm, qT), None)


def _coefficients(dm: DualModel, plan: _Plan, qT: np.ndarray, n: int, with_velocity: bool):
    """Per node: coefficients c_m ``(k, n)`` of the local transform and velocity factors g."""
    coefs: list = [None] * dm.n_nodes
    gvel: list = [None] * dm.n_nodes
    theta = None
    na = plan.angle_nodes.size
    if na:
        theta = qT[plan.angle_slice] if plan.angle_slice is not None else qT[plan.angle_q]
        if plan.angle_unbounded.size:
            rows = plan.angle_q[plan.angle_unbounded]
            theta[plan.angle_unbounded] = np.arctan2(qT[rows + 1], qT[rows])
        if plan.angle_scaled:
            theta = theta * plan.angle_scale + plan.angle_offset
        # cos(θ/2) = 2/(1 + t²) − 1, sin(θ/2) = 2t/(1 + t²) with t = tan(θ/4)
        t = np.multiply(theta, 0.25)
        np.tan(t, out=t)
        w = np.multiply(t, t)
        w += 1.0
        np.divide(2.0, w, out=w)
        cs = np.empty((na, 2, n))
        np.subtract(w, 1.0, out=cs[:, 0])
        np.multiply(t, w, out=cs[:, 1])
        for k, r in plan.revolute_pairs:
            coefs[k] = cs[r]
        if plan.helical_pairs:
            h = plan.helical_in_angle
            tau = plan.helical_half_pitch * theta[h]
            c, s = cs[h, 0], cs[h, 1]
            hel = np.stack([c, s, tau * c, -tau * s], axis=1)
            for j, (k, _r) in enumerate(plan.helical_pairs):
                coefs[k] = hel[j]
        if with_velocity:
            c, s = cs[:, 0], cs[:, 1]
            g = np.empty((na, 5 if plan.helical_pairs else 3, n))
            g[:, 0] = 1.0
            np.subtract(c * c, s * s, out=g[:, 1])
            np.multiply(2.0 * c, s, out=g[:, 2])
            if plan.helical_pairs:
                h = plan.helical_in_angle
                g[h, 3] = theta[h] * g[h, 1]
                g[h, 4] = theta[h] * g[h, 2]
            for k, r in plan.revolute_pairs:
                gvel[k] = g[r, :3]
            for k, r in plan.helical_pairs:
                gvel[k] = g[r]
    npr = plan.prismatic_nodes.size
    if npr:
        x = qT[plan.prismatic_q]
        if plan.prismatic_scaled:
            x = x * plan.prismatic_scale + plan.prismatic_offset
        cx = np.empty((npr, 2, n))
        cx[:, 0] = 1.0
        cx[:, 1] = x
        for k, r in plan.prismatic_pairs:
            coefs[k] = cx[r]
            gvel[k] = cx[r]
    for k in plan.generic_nodes:
        coefs[k] = local_coefficients(dm, k, qT, n)
    return coefs, gvel, theta


def _half_angles(theta):
    return np.cos(0.5 * theta), np.sin(0.5 * theta)


def local_coefficients(dm: DualModel, k: int, qT: np.ndarray, n: int) -> np.ndarray:
    """Coefficients ``(k_basis, n)`` of a multi-dof node's local transform on its basis.

    See :func:`dualkin.bridge.model.basis_of` for the bases. qT is q transposed ``(nq, n)``
    with unit blocks already normalised.
    """
    kind = dm.nodes_kind[k]
    iq = int(dm.nodes_idx_q[k])
    if kind == JointKind.FIXED:
        return np.ones((1, n))
    if kind == JointKind.TRANSLATION:
        return np.concatenate([np.ones((1, n)), qT[iq : iq + 3]])
    if kind == JointKind.SPHERICAL:
        return qT[[iq + 3, iq, iq + 1, iq + 2]]
    if kind == JointKind.FREEFLYER:
        r = qT[[iq + 6, iq + 3, iq + 4, iq + 5]]
        p = np.concatenate([np.zeros((1, n)), qT[iq : iq + 3]])
        return np.concatenate([r, 0.5 * qmul(p, r)])
    if kind == JointKind.PLANAR:
        x, y = qT[iq], qT[iq + 1]
        c, s = _half_angles(np.arctan2(qT[iq + 3], qT[iq + 2]))
        return np.stack([c, s, x * c + y * s, y * c - x * s])
    if kind == JointKind.SPHERICAL_ZYX:
        ca, sa = _half_angles(qT[iq])
        cb, sb = _half_angles(qT[iq + 1])
        cg, sg = _half_angles(qT[iq + 2])
        z = np.zeros(n)
        rz = np.stack([ca, z, z, sa])
        ry = np.stack([cb, z, sb, z])
        rx = np.stack([cg, sg, z, z])
        return qmul(qmul(rz, ry), rx)
    if kind == JointKind.UNIVERSAL:
        c1, s1 = _half_angles(qT[iq])
        c2, s2 = _half_angles(qT[iq + 1])
        return np.stack([c1 * c2, c1 * s2, s1 * c2, s1 * s2])
    if kind == JointKind.ELLIPSOID:
        a, b = qT[iq], qT[iq + 1]
        ca, sa = _half_angles(a)
        cb, sb = _half_angles(b)
        cg, sg = _half_angles(qT[iq + 2])
        z = np.zeros(n)
        r = qmul(qmul(np.stack([ca, sa, z, z]), np.stack([cb, z, sb, z])), np.stack([cg, z, z, sg]))
        radii = dm.nodes_radii[k][:, None]
        p = radii * np.stack([np.sin(b), -np.sin(a) * np.cos(b), np.cos(a) * np.cos(b)])
        p4 = np.concatenate([np.zeros((1, n)), p])
        return np.concatenate([r, 0.5 * qmul(p4, r)])
    raise AssertionError(f"no coefficient function for node kind {kind}")  # pragma: no cover


def motion_subspace(dm: DualModel, k: int, qT: np.ndarray, n: int) -> np.ndarray:
    """S(q) of node k in its own frame, ``(6, nv_k, n)``, rows (ω; v) (real part first).

    Pinocchio's ``jdata.S`` with the rows swapped ([v; ω] there). One-dof nodes: the
    constant screw times the mimic scaling.
    """
    kind = dm.nodes_kind[k]
    iq = int(dm.nodes_idx_q[k])
    if kind in (JointKind.REVOLUTE, JointKind.PRISMATIC, JointKind.HELICAL):
        return np.broadcast_to(dm.nodes_screw[k][:, None, None], (6, 1, n))
    if kind == JointKind.FIXED:
        return np.zeros((6, 0, n))
    S = np.zeros((6, int(dm.nodes_nv[k]), n))
    if kind == JointKind.TRANSLATION:
        S[3:, :, :] = np.eye(3)[:, :, None]
    elif kind == JointKind.SPHERICAL:
        S[:3, :, :] = np.eye(3)[:, :, None]
    elif kind == JointKind.FREEFLYER:
        S[3:, 0:3, :] = np.eye(3)[:, :, None]
        S[:3, 3:6, :] = np.eye(3)[:, :, None]
    elif kind == JointKind.PLANAR:
        S[3, 0] = 1.0
        S[4, 1] = 1.0
        S[2, 2] = 1.0
    elif kind == JointKind.SPHERICAL_ZYX:
        b, g = qT[iq + 1], qT[iq + 2]
        cb, sb, cg, sg = np.cos(b), np.sin(b), np.cos(g), np.sin(g)
        S[0, 0], S[1, 0], S[2, 0] = -sb, cb * sg, cb * cg
        S[1, 1], S[2, 1] = cg, -sg
        S[0, 2] = 1.0
    elif kind == JointKind.UNIVERSAL:
        a1 = dm.nodes_axis[k][:, None]
        a2 = dm.nodes_axis2[k][:, None]
        t2 = qT[iq + 1]
        c, s = np.cos(t2), np.sin(t2)
        # R(a2, t2)ᵀ a1 = c a1 − s (a2 × a1) + (1 − c)(a2·a1) a2
        S[:3, 0] = (
            c * a1
            - s * np.cross(a2.ravel(), a1.ravel())[:, None]
            + (1.0 - c) * float(a2.ravel() @ a1.ravel()) * a2
        )
        S[:3, 1] = a2
    elif kind == JointKind.ELLIPSOID:
        a, b, g = qT[iq], qT[iq + 1], qT[iq + 2]
        ca, sa, cb, sb, cg, sg = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(g), np.sin(g)
        S[0, 0], S[1, 0], S[2, 0] = cb * cg, -cb * sg, sb
        S[0, 1], S[1, 1] = sg, cg
        S[2, 2] = 1.0
        r = dm.nodes_radii[k][:, None]
        dpa = r * np.stack([np.zeros(n), -ca * cb, -sa * cb])
        dpb = r * np.stack([cb, sa * sb, -ca * sb])
        cz = _ellipsoid_rotation(ca, sa, cb, sb, cg, sg)  # (3, 3, n)
        S[3:, 0] = np.einsum("jin,jn->in", cz, dpa)
        S[3:, 1] = np.einsum("jin,jn->in", cz, dpb)
    else:  # pragma: no cover
        raise AssertionError(kind)
    return S


def _ellipsoid_rotation(ca, sa, cb, sb, cg, sg):
    """R_x(a) R_y(b) R_z(c) ``(3, 3, n)`` from cosines and sines."""
    return np.array(
        [
            [cb * cg, -cb * sg, sb],
            [ca * sg + sa * sb * cg, ca * cg - sa * sb * sg, -sa * cb],
            [sa * sg - ca * sb * cg, sa * cg + ca * sb * sg, ca * cb],
        ]
    )


def _run(dm, plan: _Plan, qT, vT, n, chunk):
    """The loop over nodes, inside a loop over batch chunks.

    Per chunk the coefficients are computed first (:func:`_coefficients` on the chunk's
    columns, so that they are still in cache), then every node in topological order:
    oMᵢ = W @ (c ⊗ oM_parent) and, with velocities, vᵢ = G @ [g ⊗ v_parent; q̇].
    """
    nn = dm.n_nodes
    buf = np.empty((nn, 8, n))
    buf[0] = 0.0
    buf[0, 0] = 1.0
    tw = None
    if vT is not None:
        tw = np.empty((nn, 6, n))
        tw[0] = 0.0
    generic = plan.generic_velocity_nodes
    cmax = min(chunk, n) if n else 1
    ws = np.empty(8 * plan.kmax * cmax)
    wv = np.empty(plan.kvmax * cmax) if vT is not None else None
    steps = plan.steps
    matmul = small_matmul
    multiply = np.multiply
    if tw is None:
        _run_placements(plan, buf, qT, n, chunk, ws)
        return buf, tw
    for a in range(0, n, chunk):
        b = min(a + chunk, n)
        nb = b - a
        qc = qT[:, a:b]
        coefs, gvel, _ = _coefficients(dm, plan, qc, nb, with_velocity=tw is not None)
        if tw is not None:
            vc = vT[:, a:b]
            sq = {}  # generic nodes: S(q) q̇
            for i in generic:
                S = motion_subspace(dm, i, qc, nb)
                iv = int(dm.nodes_idx_v[i])
                nv = S.shape[1]
                sq[i] = np.einsum("ikn,kn->in", S, vc[iv : iv + nv]) if nv else np.zeros((6, nb))
        for i, p, k, W, L, G, iv, _kind in steps:
            c = coefs[i]
            out = buf[i, :, a:b]
            if p == 0:
                matmul(L, c, out=out)
            else:
                X = ws[: 8 * k * nb].reshape(k, 8, nb)
                multiply(c[:, None, :], buf[p, :, a:b], out=X)
                matmul(W, X.reshape(8 * k, nb), out=out)
            if tw is None:
                continue
            tout = tw[i, :, a:b]
            if G is not None:
                if p == 0:
                    multiply(dm.nodes_screw[i][:, None], vc[iv], out=tout)
                else:
                    g = gvel[i]
                    kg = g.shape[0]
                    Xv = wv[: (6 * kg + 1) * nb].reshape(6 * kg + 1, nb)
                    multiply(g[:, None, :], tw[p, :, a:b], out=Xv[: 6 * kg].reshape(kg, 6, nb))
                    Xv[6 * kg] = vc[iv]
                    matmul(G, Xv, out=tout)
            else:
                if p == 0:
                    tout[...] = sq[i]
                else:
                    local = small_matmul(L, c)
                    tout[...] = act_inverse_rows(local, tw[p, :, a:b]) + sq[i]
    return buf, tw


def _run_placements(plan: _Plan, buf, qT, n, chunk, ws) -> None:
    """The hot path of :func:`_run` without velocities: oMᵢ = W @ (c ⊗ oM_parent) per node.

    Same arithmetic, fewer Python operations per node: one view of the chunk's columns
    per chunk, the X workspace views made once per (k, chunk), and ``np.matmul`` called
    directly when it stays under :data:`BLAS_SINGLE_THREAD_MNK`.
    """
    dm = plan.dm
    steps = plan.steps
    matmul = np.matmul
    multiply = np.multiply
    for a in range(0, n, chunk):
        b = min(a + chunk, n)
        nb = b - a
        coefs, _, _ = _coefficients(dm, plan, qT[:, a:b], nb, with_velocity=False)
        bc = buf[:, :, a:b]
        views = {}
        for i, p, k, W, L, _G, _iv, _kind in steps:
            if p == 0:
                small_matmul(L, coefs[i], out=bc[i])
                continue
            v = views.get(k)
            if v is None:
                X3 = ws[: 8 * k * nb].reshape(k, 8, nb)
                v = views[k] = (X3, X3.reshape(8 * k, nb), 64 * k * nb <= BLAS_SINGLE_THREAD_MNK)
            X3, X2, direct = v
            multiply(coefs[i][:, None, :], bc[p], out=X3)
            if direct:
                matmul(W, X2, out=bc[i])
            else:
                small_matmul(W, X2, out=bc[i])


class _LazyCoefficients:
    """``coefs[k]`` over the whole batch (for ``parent_placements``), computed on first use."""

    def __init__(self, dm, qT):
        self._dm = dm
        self._qT = qT
        self._coefs = None

    def __getitem__(self, k):
        if self._coefs is None:
            dm = self._dm
            self._coefs = _coefficients(dm, _plan(dm), self._qT, self._qT.shape[1], False)[0]
        return self._coefs[k]


def _per_item_matmul(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A[f] @ B[f]`` for stacks ``(F, m, k)``, ``(F, k, n)``, single-threaded BLAS blocks."""
    out = np.empty(A.shape[:-1] + (B.shape[-1],))
    for f in range(A.shape[0]):
        small_matmul(A[f], B[f], out=out[f])
    return out


# --- twist actions on components-first arrays ------------------------------------------------
def _cross_rows(a, b):
    return np.stack(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _rot_apply(R, x):
    """R x for R ``(3, 3, …)`` and x ``(3, …)``."""
    return np.einsum("ij...,j...->i...", R, x)


def _rot_apply_T(R, x):
    """Rᵀ x for R ``(3, 3, …)`` and x ``(3, …)``."""
    return np.einsum("ji...,j...->i...", R, x)


def act_rows(dq, tw):
    """Δ(q̂) acting on twists: ω' = Qω, v' = Qv + p × Qω (``M.act``); rows first."""
    R = rotation_rows(dq[:4])
    p = translation_rows(dq)
    w = _rot_apply(R, tw[:3])
    return np.concatenate([w, _rot_apply(R, tw[3:]) + _cross_rows(p, w)])


def act_inverse_rows(dq, tw):
    """Δ(q̂)ᵀ acting on twists: ω' = Qᵀω, v' = Qᵀ(v − p × ω) (``M.actInv``); rows first."""
    R = rotation_rows(dq[:4])
    p = translation_rows(dq)
    w = _rot_apply_T(R, tw[:3])
    return np.concatenate([w, _rot_apply_T(R, tw[3:] - _cross_rows(p, tw[:3]))])


def rotate_rows(dq, tw):
    """Both halves rotated by Q only (LOCAL → LOCAL_WORLD_ALIGNED)."""
    R = rotation_rows(dq[:4])
    return np.concatenate([_rot_apply(R, tw[:3]), _rot_apply(R, tw[3:])])


def _to_batch_last(rows: np.ndarray, batch: tuple, comp: int, cls):
    """(m, comp_total, n) components-first buffer → cls with arrays ``(*batch, m, comp)``."""
    arr = np.moveaxis(rows, -1, 0)  # (n, m, C)
    m = rows.shape[0]
    real = arr[..., :comp].reshape(batch + (m, comp))
    dual = arr[..., comp:].reshape(batch + (m, comp))
    return cls._new(real, dual)


class KinematicsResult:
    """Result of :func:`forward_kinematics` for a batch of configurations.

    Attributes (all batch-leading, joint or frame axis last among the batch axes):
        placements: :class:`Placements`, batch ``(*batch, njoints)`` == ``data.oMi``.
        parent_placements: :class:`Placements` ``(*batch, njoints)`` == ``data.liMi``.
        frame_placements: :class:`Placements` ``(*batch, nframes)`` == ``data.oMf``.
        twists: :class:`Twists` ``(*batch, njoints)``, LOCAL == ``data.v`` (needs v).
        batch_shape, q, v, model (the DualModel). q and v are the arrays passed in
        whenever no conversion was needed (float64, unit blocks normalised): not copied, for
        speed. Quantities computed on first access (parent placements, Jacobians, Cayley
        rates) read them, so modify them in place only once the result is no longer used.

    Methods give twists in the three reference frames, one joint/frame by name, the
    Cayley-n rates and the Jacobians (see :mod:`dualkin.bridge.jacobians`).
    """

    def __init__(self, dm, batch, q, v, node_dq, node_twist, coefs, theta):
        self.model = dm
        self.batch_shape = tuple(batch)
        self.q = q
        self.v = v
        self._node_dq = node_dq  # (n_nodes, 8, n)
        self._node_twist = node_twist  # (n_nodes, 6, n) LOCAL, or None
        self._coefs = coefs
        self._theta = theta
        self._cache: dict = {}

    # --- internal buffers ---------------------------------------------------------------------
    @property
    def _n(self) -> int:
        return self._node_dq.shape[-1]

    def _joint_rows(self) -> np.ndarray:
        dm = self.model
        if dm.is_chain_of_simple_joints:
            return self._node_dq
        return self._node_dq[dm.joint_node]

    def _joint_twist_rows(self) -> np.ndarray:
        self._require_velocity()
        dm = self.model
        if dm.is_chain_of_simple_joints:
            return self._node_twist
        return self._node_twist[dm.joint_node]

    def _require_velocity(self):
        if self._node_twist is None:
            raise ValueError(
                "twists need velocities: call forward_kinematics(q, v) with v of shape"
                f" (*batch, {self.model.nv})"
            )

    def _cached(self, key, fn):
        if key not in self._cache:
            self._cache[key] = fn()
        return self._cache[key]

    def _frame_rows(self) -> np.ndarray:
        def compute():
            dm = self.model
            parent = self._joint_rows()[dm.frames_parent_joint]
            return _per_item_matmul(dm.frames_right_matrix, parent)

        return self._cached("frame_rows", compute)

    def _parent_rows(self) -> np.ndarray:
        def compute():
            dm = self.model
            n = self._n
            out = np.empty((dm.njoints, 8, n))
            out[0] = 0.0
            out[0, 0] = 1.0
            for j in range(1, dm.njoints):
                nodes = np.flatnonzero(dm.nodes_joint == j)
                acc = None
                for k in nodes:
                    loc = small_matmul(dm.local_matrix[k], self._coefs[k])
                    acc = loc if acc is None else dqmul(acc, loc)
                out[j] = acc
            return out

        return self._cached("parent_rows", compute)

    # --- placements -----------------------------------------------------------------------------
    @property
    def placements(self) -> Placements:
        """World placements oMᵢ of every joint, batch ``(*batch, njoints)``."""
        return _to_batch_last(self._joint_rows(), self.batch_shape, 4, Placements)

    @property
    def parent_placements(self) -> Placements:
        """Parent-relative placements ᵖMᵢ (``data.liMi``), batch ``(*batch, njoints)``."""
        return _to_batch_last(self._parent_rows(), self.batch_shape, 4, Placements)

    @property
    def frame_placements(self) -> Placements:
        """World placements oM_f of every frame (``data.oMf``), batch ``(*batch, nframes)``."""
        return _to_batch_last(self._frame_rows(), self.batch_shape, 4, Placements)

    def joint_placement(self, joint) -> Placements:
        """World placement of one joint (name or index), batch ``batch_shape``."""
        return self.placements[..., self.model.joint_id(joint)]

    def frame_placement(self, frame) -> Placements:
        """World placement of one frame (name or index), batch ``batch_shape``."""
        return self.frame_placements[..., self.model.frame_id(frame)]

    # --- twists -------------------------------------------------------------------------------
    @property
    def twists(self) -> Twists:
        """LOCAL dual twists of every joint (``data.v``), batch ``(*batch, njoints)``."""
        return self.joint_twists("local")

    def _joint_twist_ref_rows(self, ref: str) -> np.ndarray:
        local = self._joint_twist_rows()
        if ref == "local":
            return local
        dq = self._joint_rows()
        if ref == "world":
            return self._cached(
                "jt_world",
                lambda: act_rows(np.moveaxis(dq, 1, 0), np.moveaxis(local, 1, 0)).swapaxes(0, 1),
            )
        return self._cached(
            "jt_lwa",
            lambda: rotate_rows(np.moveaxis(dq, 1, 0), np.moveaxis(local, 1, 0)).swapaxes(0, 1),
        )

    def joint_twists(self, reference="local") -> Twists:
        """Twists of every joint in ``reference`` (local | world | local_world_aligned).

        LOCAL: the body twist Δ(oMᵢ)ᵀ **ω** (== ``data.v[i]``); WORLD: the spatial twist
        vect(Ṙ**R**ᵀ) (== ``oMi.act(data.v[i])``); LOCAL_WORLD_ALIGNED: (ω, ṗ) in world
        axes (not a dual twist: its linear part is the origin's velocity).
        """
        rows = self._joint_twist_ref_rows(reference_name(reference))
        return _to_batch_last(rows, self.batch_shape, 3, Twists)

    def _frame_twist_ref_rows(self, ref: str) -> np.ndarray:
        dm = self.model
        if ref == "world":
            return self._joint_twist_ref_rows("world")[dm.frames_parent_joint]

        def local():
            parent = self._joint_twist_rows()[dm.frames_parent_joint]
            return _per_item_matmul(dm.frames_act_inv, parent)

        loc = self._cached("ft_local", local)
        if ref == "local":
            return loc
        return self._cached(
            "ft_lwa",
            lambda: rotate_rows(
                np.moveaxis(self._frame_rows(), 1, 0), np.moveaxis(loc, 1, 0)
            ).swapaxes(0, 1),
        )

    def frame_twists(self, reference="local") -> Twists:
        """Twists of every frame in ``reference`` (== ``pin.getFrameVelocity``), ``(*batch, nframes)``."""
        rows = self._frame_twist_ref_rows(reference_name(reference))
        return _to_batch_last(rows, self.batch_shape, 3, Twists)

    def joint_twist(self, joint, reference="local") -> Twists:
        """Twist of one joint (name or index) in ``reference``, batch ``batch_shape``."""
        return self.joint_twists(reference)[..., self.model.joint_id(joint)]

    def frame_twist(self, frame, reference="local") -> Twists:
        """Twist of one frame (name or index) in ``reference`` (``getFrameVelocity``)."""
        return self.frame_twists(reference)[..., self.model.frame_id(frame)]

    # --- Cayley-n -------------------------------------------------------------------------------
    def cayley_rates(self, n: int, branch="auto", *, frame=None, joint=None):
        """(v, v̇): Cayley-n coordinates and their rates v̇ = dcay_n⁻¹(v) ω (Eq. 89).

        ω is the spatial (WORLD) twist; dcay_n is the spatial tangent operator (MATH.md
        §1.8). With ``frame`` or ``joint`` (name or index) for that one, otherwise for
        every joint ``(*batch, njoints)``. Needs :func:`dualkin.kinematics.dcay_inv`.
        """
        try:
            from ..kinematics import dcay_inv
        except ImportError as exc:  # pragma: no cover - depends on the kinematics layer
            raise NotImplementedError(
                f"Cayley-n rates need dualkin.kinematics.dcay_inv, not available here ({exc})"
            ) from None
        if frame is not None and joint is not None:
            raise ValueError("give frame or joint, not both")
        if frame is not None:
            pose = self.frame_placement(frame)
            omega = self.frame_twist(frame, "world")
        elif joint is not None:
            pose = self.joint_placement(joint)
            omega = self.joint_twist(joint, "world")
        else:
            pose = self.placements
            omega = self.joint_twists("world")
        coords = pose.cayley(n, branch)
        rate = dcay_inv(coords, n) @ DualVector._new(omega.real, omega.dual)
        return coords, rate

    # --- Jacobians (see jacobians.py) -------------------------------------------------------------
    def joint_jacobians(self, extended: bool = False, form: str = "array"):
        """All world-frame joint screws as ``(*batch, 6, nv)`` (== ``pin.computeJointJacobians``).

        ``extended=True`` gives the ``(*batch, 6, nvExtended)`` matrix that Pinocchio
        returns for models with mimic joints (one column per mimic joint too);
        ``form="dual"`` the columns as :class:`Twists` ``(*batch, ncols)``.
        """
        from .jacobians import joint_jacobians

        return joint_jacobians(self, extended=extended, form=form)

    def joint_jacobian(self, joint, reference="local", form: str = "array"):
        """Jacobian of one joint (``pin.getJointJacobian``); see :func:`.jacobians.joint_jacobian`."""
        from .jacobians import joint_jacobian

        return joint_jacobian(self, joint, reference, form=form)

    def frame_jacobian(self, frame, reference="local", form: str = "array"):
        """Jacobian of one frame (``pin.getFrameJacobian``); see :func:`.jacobians.frame_jacobian`."""
        from .jacobians import frame_jacobian

        return frame_jacobian(self, frame, reference, form=form)

    def cayley_jacobian(self, frame, n: int, branch="auto", form: str = "dual"):
        """Jacobian of a frame's Cayley-n coordinates; see :func:`.jacobians.cayley_jacobian`."""
        from .jacobians import cayley_jacobian

        return cayley_jacobian(self, frame, n, branch, form=form)

    def __repr__(self) -> str:
        dm = self.model
        vel = "with twists" if self._node_twist is not None else "placements only"
        return (
            f"KinematicsResult('{dm.name}', batch_shape={self.batch_shape}, "
            f"njoints={dm.njoints}, nframes={dm.nframes}, {vel})"
        )


__all__ += ["act_rows", "act_inverse_rows", "rotate_rows", "local_coefficients", "motion_subspace"]
