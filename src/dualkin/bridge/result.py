"""What ``dm.forward_kinematics`` returns: placements, twists, frames, Jacobians, Cayley-n.

A :class:`KinematicsResult` wraps the node buffers the engine filled (its own, or a
:class:`~dualkin.bridge.data.DualData`'s, which the next call with that data overwrites)
and computes everything else on demand, on the backend of the call that made it: the
compiled kernels (:mod:`dualkin.bridge.kernels`) or the numpy reference
(:mod:`dualkin.bridge.reference`).

Shapes (batch axes first, the joint, frame or column axis last among them):

* ``placements`` :class:`Placements` ``(*batch, njoints)`` == ``data.oMi``;
  ``parent_placements`` == ``data.liMi``; ``frame_placements`` ``(*batch, nframes)`` ==
  ``data.oMf``;
* ``twists`` :class:`Twists` ``(*batch, njoints)``, LOCAL == ``data.v``;
  ``joint_twists(reference)`` / ``frame_twists(reference)`` in LOCAL, WORLD and
  LOCAL_WORLD_ALIGNED (``pin.getFrameVelocity``);
* ``joint_jacobians()`` ``(*batch, 6, nv)`` == ``pin.computeJointJacobians``;
  ``joint_jacobian(j, reference)`` / ``frame_jacobian(f, reference)`` == ``getJointJacobian``
  / ``getFrameJacobian``, rows [v; ω] as in Pinocchio;
* ``placements.cayley(n, branch)`` Cayley-n coordinates; ``cayley_rates`` and
  ``cayley_jacobian`` their rates and Jacobian through dcay_n⁻¹ (Eq. 89, docs/maths.md §1.8).

The arrays are views of the buffers (batch last there, so they are not C-contiguous);
``.copy()`` detaches them.
"""

from __future__ import annotations

import numpy as np

from ..algebra import DualVector
from ..quaternion import DualQuaternion

__all__ = ["KinematicsResult", "Placements", "Twists", "REFERENCE_FRAMES", "reference_name"]

#: accepted names of the reference frames (also ``pin.LOCAL`` etc.)
REFERENCE_FRAMES = ("local", "world", "local_world_aligned")
_CODES = {"world": 0, "local": 1, "local_world_aligned": 2}


def reference_name(reference) -> str:
    """'local' | 'world' | 'local_world_aligned' from a string or a ``pin.ReferenceFrame``."""
    if isinstance(reference, str):
        key = reference.lower()
        key = {"lwa": "local_world_aligned", "spatial": "world", "body": "local"}.get(key, key)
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


class Placements(DualQuaternion):
    """Unit dual quaternions r + ε½pr of placements, batch ``(*batch, …)``; components (w,x,y,z).

    A :class:`~dualkin.quaternion.DualQuaternion` with conversions for robot results:
    :meth:`tensor` (orthogonal dual tensors Δ(q̂), Eq. 24), :meth:`cayley` (Cayley-n
    coordinates), :meth:`homogeneous` ``(…, 4, 4)``, :meth:`xyzquat` ``(…, 7)`` (Pinocchio
    order x, y, z, qx, qy, qz, qw) and :meth:`se3` (``pin.SE3`` objects). Arrays may be
    non-contiguous views of the FK buffers (they alias them; copy() to detach).
    """

    # (buffer (k, 8, ≥n), row indices, n, backend) of placements that are a result's rows:
    # the compiled Cayley-n conversion then reads them in place
    __slots__ = ("_rows",)

    @classmethod
    def _of_rows(cls, rows: np.ndarray, batch: tuple, backend: str):
        """The placements of buffer rows ``(k, 8, ≥n)``, batch ``(*batch, k)``."""
        out = _batch_last(rows, batch, 4, cls)
        object.__setattr__(out, "_rows", (rows, np.arange(rows.shape[0], dtype=np.int64),
                                          int(np.prod(batch, dtype=np.int64)), backend))
        return out

    def cayley(self, n: int, branch="auto") -> DualVector:
        """Cayley-n coordinates **v** with cay_n(**v**) = the pose (Eq. 46/47/49).

        ``branch``: an int 0 … n−1 (principal branch 0: v = tan(α/2n) u with the dual angle
        α and dual axis u) or ``"auto"`` (per pose the branch farthest from its singularity,
        which is the principal one). Compiled for the principal branch; the placements of
        a result (``res.placements``) are converted in place, with no copy.
        """
        from ..cayley.fast import cayley_inverse_fast
        from ..cayley.polynomials import check_order

        rows = getattr(self, "_rows", None)
        principal = (isinstance(branch, str) and branch == "auto") or (
            isinstance(branch, (int, np.integer)) and not isinstance(branch, bool) and branch == 0)
        if rows is None or rows[3] != "numba" or not principal:
            return cayley_inverse_fast(DualQuaternion._new(self.real, self.dual), n, branch)
        from ..cayley.fast import _g_series
        from .engine import kernels, run

        buf, nodes, count, _ = rows
        n = check_order(n)
        out = np.empty((nodes.size, 6, count))
        if any(run(kernels().cayley_blocks, count, count, buf, nodes, n, _g_series(n), out)):
            return cayley_inverse_fast(DualQuaternion._new(self.real, self.dual), n, branch)
        return _batch_last(out, self.batch_shape[:-1], 3, DualVector)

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
    twists of the paper, docs/maths.md §2) the real part is ω in world axes and the dual
    part the velocity ṗ of the frame origin in world axes.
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


def _batch_last(rows: np.ndarray, batch: tuple, comp: int, cls):
    """``(m, 2·comp, ≥n)`` buffer rows → ``cls`` with arrays ``(*batch, m, comp)`` (views of
    the first n = prod(batch) columns)."""
    arr = np.moveaxis(rows[..., : int(np.prod(batch, dtype=np.int64))], -1, 0)
    m = rows.shape[0]
    return cls._new(arr[..., :comp].reshape(batch + (m, comp)),
                    arr[..., comp:].reshape(batch + (m, comp)))


class KinematicsResult:
    """Result of ``dm.forward_kinematics(q, v)`` for a batch of configurations (module doc).

    Attributes: ``model`` (the DualModel), ``batch_shape``, ``backend`` ("numba" or
    "numpy"), ``q`` and ``v`` (``(*batch, nq)`` / ``(*batch, nv)`` float64, as passed in
    whenever no conversion was needed: not copied, so modify them only once the result is
    no longer used).
    """

    def __init__(self, dm, batch, q2, v2, node_dq, node_tw, backend: str):
        # node_dq (n_nodes, 8, ≥n), node_tw (n_nodes, 6, ≥n) or None: the buffers, of which
        # the first n columns are this result's (the kernels read them whole: one layout)
        self.model = dm
        self.batch_shape = tuple(batch)
        self.backend = backend
        self._q2, self._v2 = q2, v2
        self._node_dq, self._node_tw = node_dq, node_tw
        self._cache: dict = {}

    @property
    def q(self) -> np.ndarray:
        """The configurations, unit blocks normalised (as the kinematics used them)."""
        if self.backend == "numba" and self.model.unit_blocks and "q" not in self._cache:
            import warnings

            with warnings.catch_warnings():  # (the call that made the result warned)
                warnings.simplefilter("ignore")
                self._cache["q"] = self.model.check_configuration(self._q2)
        q = self._cache.get("q", self._q2)
        return q.reshape(self.batch_shape + (self.model.nq,))

    @property
    def v(self):
        return None if self._v2 is None else self._v2.reshape(self.batch_shape + (self.model.nv,))

    @property
    def _n(self) -> int:
        return self._q2.shape[0]

    def _cached(self, key, compute):
        if key not in self._cache:
            self._cache[key] = compute()
        return self._cache[key]

    def _run(self, name: str, *args):
        from .engine import kernels, run

        return run(getattr(kernels(), name), self._n, self._n, *args)

    # --- buffer rows (components first, batch last) ------------------------------------------
    def _joint_rows(self) -> np.ndarray:
        dm = self.model
        if dm.is_chain_of_simple_joints:
            return self._node_dq
        return self._cached("joint_rows", lambda: self._node_dq[dm.joint_node])

    def _require_velocity(self) -> None:
        if self._node_tw is None:
            raise ValueError(
                "twists need velocities: call forward_kinematics(q, v) with v of shape"
                f" (*batch, {self.model.nv})"
            )

    def _joint_twist_rows(self) -> np.ndarray:
        self._require_velocity()
        dm = self.model
        if dm.is_chain_of_simple_joints:
            return self._node_tw
        return self._cached("joint_twist_rows", lambda: self._node_tw[dm.joint_node])

    def _frame_rows(self, with_v: bool = False):
        """``(frame placements (nf, 8, n), LOCAL frame twists (nf, 6, n) or None)``."""
        key = ("frames", with_v)
        if key not in self._cache and ("frames", True) in self._cache:
            return self._cache[("frames", True)]

        def compute():
            dm = self.model
            tw = self._node_tw if with_v else None
            if with_v:
                self._require_velocity()
            if self.backend == "numpy":
                from . import reference

                n = self._n
                return reference.frames(dm, self._node_dq[..., :n],
                                        None if tw is None else tw[..., :n])
            out_dq = np.empty((dm.nframes, 8, self._n))
            out_tw = np.empty((dm.nframes, 6, self._n)) if with_v else _EMPTY3
            self._run("frame_blocks", self._node_dq, tw if with_v else self._node_dq,
                      dm.frames_node, dm.frames_placement, out_dq, out_tw)
            return out_dq, (out_tw if with_v else None)

        return self._cached(key, compute)

    def _one_frame_rows(self, f: int) -> np.ndarray:
        """Placement rows ``(8, n)`` of frame f (all frames' if computed, else this one's)."""
        for key in (("frames", True), ("frames", False)):
            if key in self._cache:
                return self._cache[key][0][f]
        if self.backend == "numpy":
            return self._frame_rows()[0][f]
        dm = self.model
        out = np.empty((1, 8, self._n))
        self._run("frame_blocks", self._node_dq, self._node_dq, dm.frames_node[f : f + 1],
                  dm.frames_placement[f : f + 1], out, _EMPTY3)
        return out[0]

    def _expressed(self, key, dq_rows, tw_rows, ref: str) -> np.ndarray:
        """LOCAL twist rows re-expressed in WORLD (Δ(X) v) or LOCAL_WORLD_ALIGNED (R ω, R v)."""
        if ref == "local":
            return tw_rows

        def compute():
            if self.backend == "numpy":
                n = self._n
                X = _batch_last(dq_rows[..., :n], (n,), 4, DualQuaternion)
                T = _batch_last(tw_rows[..., :n], (n,), 3, DualVector)
                if ref == "world":
                    w = X.act_line(T)
                else:
                    from ..quaternion import real as rq

                    w = DualVector._new(rq.rotate(X.real, T.real), rq.rotate(X.real, T.dual))
                return np.moveaxis(np.concatenate([w.real, w.dual], -1), 0, -1)
            out = np.empty(tw_rows.shape)
            self._run("twist_blocks", dq_rows, tw_rows, _CODES[ref], out)
            return out

        return self._cached((key, ref), compute)

    # --- placements --------------------------------------------------------------------------
    @property
    def placements(self) -> Placements:
        """World placements oMᵢ of every joint, batch ``(*batch, njoints)``."""
        return Placements._of_rows(self._joint_rows(), self.batch_shape, self.backend)

    @property
    def parent_placements(self) -> Placements:
        """Parent-relative placements ᵖMᵢ = oM_parent⁻¹ ⊗ oMᵢ (``data.liMi``), ``(*batch, njoints)``."""
        def compute():
            X = _batch_last(self._joint_rows(), (self._n,), 4, DualQuaternion)
            P = X[..., self.model.parents.clip(0)]
            rel = P.quaternion_conjugate() * X
            return np.moveaxis(np.concatenate([rel.real, rel.dual], -1), 0, -1)

        return _batch_last(self._cached("parent_rows", compute), self.batch_shape, 4, Placements)

    @property
    def frame_placements(self) -> Placements:
        """World placements oM_f of every frame (``data.oMf``), batch ``(*batch, nframes)``."""
        return Placements._of_rows(self._frame_rows()[0], self.batch_shape, self.backend)

    def joint_placement(self, joint) -> Placements:
        """World placement of one joint (name or index), batch ``batch_shape``."""
        return self.placements[..., self.model.joint_id(joint)]

    def frame_placement(self, frame) -> Placements:
        """World placement of one frame (name or index), batch ``batch_shape``."""
        return self.frame_placements[..., self.model.frame_id(frame)]

    # --- twists ------------------------------------------------------------------------------
    @property
    def twists(self) -> Twists:
        """LOCAL dual twists of every joint (``data.v``), batch ``(*batch, njoints)``."""
        return self.joint_twists("local")

    def joint_twists(self, reference="local") -> Twists:
        """Twists of every joint in ``reference`` (local | world | local_world_aligned).

        LOCAL: the body twist Δ(oMᵢ)ᵀ **ω** (== ``data.v[i]``); WORLD: the spatial twist
        vect(Ṙ**R**ᵀ) (== ``oMi.act(data.v[i])``); LOCAL_WORLD_ALIGNED: (ω, ṗ) in world
        axes (not a dual twist: its linear part is the origin's velocity).
        """
        ref = reference_name(reference)
        rows = self._expressed("joints", self._joint_rows(), self._joint_twist_rows(), ref)
        return _batch_last(rows, self.batch_shape, 3, Twists)

    def frame_twists(self, reference="local") -> Twists:
        """Twists of every frame in ``reference`` (== ``pin.getFrameVelocity``), ``(*batch, nframes)``."""
        ref = reference_name(reference)
        dq, tw = self._frame_rows(with_v=True)
        return _batch_last(self._expressed("frames", dq, tw, ref), self.batch_shape, 3, Twists)

    def joint_twist(self, joint, reference="local") -> Twists:
        """Twist of one joint (name or index) in ``reference``, batch ``batch_shape``."""
        return self.joint_twists(reference)[..., self.model.joint_id(joint)]

    def frame_twist(self, frame, reference="local") -> Twists:
        """Twist of one frame (name or index) in ``reference`` (``getFrameVelocity``)."""
        return self.frame_twists(reference)[..., self.model.frame_id(frame)]

    # --- Jacobians ---------------------------------------------------------------------------
    def _jacobian(self, nodes, express: np.ndarray, ref: str, extended: bool) -> np.ndarray:
        dm = self.model
        nodes = np.ascontiguousarray(nodes, dtype=np.int64)
        if self.backend == "numpy":
            from . import reference

            n = self._n
            J = reference.jacobian(dm, self._q2, self._node_dq[..., :n], nodes, express[:, :n],
                                   _CODES[ref], extended)
        else:
            from .engine import _packed

            _, ints, reals, _, _ = _packed(dm)
            ncols = dm.nv_extended if extended else dm.nv
            adds, zero_cols = _column_writers(dm, nodes, extended, ncols)
            J = np.empty((6, ncols, self._n))
            self._run("jacobian_blocks", self._q2, ints, reals, self._node_dq, nodes, adds,
                      zero_cols, express, _CODES[ref], extended, J)
        return J

    def _finish(self, J: np.ndarray, form: str):
        """``(6, ncols, n)`` rows [v; ω] → ``(*batch, 6, ncols)`` or :class:`Twists`."""
        if form == "array":
            return np.moveaxis(J, -1, 0).reshape(self.batch_shape + J.shape[:2])
        if form == "dual":
            arr = np.moveaxis(J, (0, 2), (-1, 0))  # (n, ncols, 6)
            arr = arr.reshape(self.batch_shape + arr.shape[1:])
            return Twists._new(arr[..., 3:], arr[..., :3])
        raise ValueError(f"form must be 'array' or 'dual', got {form!r}")

    def _support(self, node: int) -> np.ndarray:
        dm = self.model
        return np.flatnonzero(dm.node_ancestors[node] & (dm.nodes_nv > 0))

    def joint_jacobians(self, extended: bool = False, form: str = "array"):
        """All WORLD joint screws, ``(*batch, 6, nv)`` (== ``pin.computeJointJacobians``).

        ``extended=True`` gives the ``(*batch, 6, nvExtended)`` matrix that Pinocchio
        returns for models with mimic joints (one column per mimic joint too);
        ``form="dual"`` the columns as :class:`Twists` ``(*batch, ncols)``.
        """
        dm = self.model
        nodes = np.flatnonzero(dm.nodes_nv > 0)
        J = self._jacobian(nodes, self._node_dq[0], "world", bool(extended))
        return self._finish(J, form)

    def joint_jacobian(self, joint, reference="local", form: str = "array"):
        """Jacobian of one joint (name or index) in ``reference`` (``pin.getJointJacobian``).

        Columns of degrees of freedom that do not move the joint are zero.
        """
        dm = self.model
        node = int(dm.joint_node[dm.joint_id(joint)])
        ref = reference_name(reference)
        return self._finish(self._jacobian(self._support(node), self._node_dq[node], ref,
                                           False), form)

    def frame_jacobian(self, frame, reference="local", form: str = "array"):
        """Jacobian of one frame (name or index) in ``reference`` (``pin.getFrameJacobian``)."""
        dm = self.model
        f = dm.frame_id(frame)
        ref = reference_name(reference)
        express = self._one_frame_rows(f) if ref != "world" else self._node_dq[0]
        return self._finish(self._jacobian(self._support(int(dm.frames_node[f])), express,
                                           ref, False), form)

    # --- Cayley-n ------------------------------------------------------------------------------
    def _pose_and_twist(self, frame, joint):
        if frame is not None and joint is not None:
            raise ValueError("give frame or joint, not both")
        if frame is not None:
            return self.frame_placement(frame), self.frame_twist(frame, "world")
        if joint is not None:
            return self.joint_placement(joint), self.joint_twist(joint, "world")
        return self.placements, self.joint_twists("world")

    def cayley_rates(self, n: int, branch="auto", *, frame=None, joint=None):
        """(v, v̇): Cayley-n coordinates and their rates v̇ = dcay_n⁻¹(v) ω (Eq. 89).

        ω is the spatial (WORLD) twist; dcay_n is the spatial tangent operator
        (docs/maths.md §1.8). With ``frame`` or ``joint`` (name or index) for that one,
        otherwise for every joint ``(*batch, njoints)``.
        """
        from ..kinematics.fast import dcay_inv_apply_fast

        pose, omega = self._pose_and_twist(frame, joint)
        coords = pose.cayley(n, branch)
        return coords, dcay_inv_apply_fast(coords, n, DualVector._new(omega.real, omega.dual))

    def cayley_jacobian(self, frame, n: int, branch="auto", form: str = "dual"):
        """Jacobian ∂**v**/∂q of the frame's Cayley-n coordinates **v** (tangent columns).

        **v̇** = dcay_n⁻¹(**v**) **ω** (Eq. 89) and **ω** = J_world q̇, so column k is
        dcay_n⁻¹(**v**) applied to the WORLD Jacobian's column k; as for every Pinocchio
        Jacobian the columns are tangent directions (a free-flyer's along its LOCAL twist).
        Returns ``(coords, J)``: ``form="dual"`` a ``DualVector`` batch ``(*batch, nv)``
        (real part ∂v, dual part ∂v⁰); ``form="array"`` ``(*batch, 6, nv)`` rows [v⁰; v].
        """
        from ..kinematics.fast import dcay_inv_apply_fast

        if form not in ("dual", "array"):
            raise ValueError(f"form must be 'array' or 'dual', got {form!r}")
        coords = self.frame_placement(frame).cayley(n, branch)
        Jw = self.frame_jacobian(frame, "world", form="dual")
        cb = DualVector._new(coords.real[..., None, :], coords.dual[..., None, :])
        cb = cb.broadcast_to(Jw.batch_shape)
        cols = dcay_inv_apply_fast(cb, n, DualVector._new(Jw.real, Jw.dual))
        if form == "dual":
            return coords, cols
        return coords, array_from_dual(cols)

    def __repr__(self) -> str:
        dm = self.model
        vel = "with twists" if self._node_tw is not None else "placements only"
        return (f"KinematicsResult('{dm.name}', batch_shape={self.batch_shape}, "
                f"njoints={dm.njoints}, nframes={dm.nframes}, {vel}, backend='{self.backend}')")


_EMPTY3 = np.zeros((0, 6, 0))


def _column_writers(dm, nodes: np.ndarray, extended: bool, ncols: int):
    """``(adds (n_nodes,) int8, zero_cols)`` for the Jacobian kernel: a node whose columns an
    earlier node of ``nodes`` already wrote (a mimic node and its mimicked joint) adds to
    them; columns that no node writes are zeroed."""
    written = np.zeros(ncols, dtype=bool)
    adds = np.zeros(dm.n_nodes, dtype=np.int8)
    for k in nodes:
        start = int(dm.nodes_ext_v[k] if extended else dm.nodes_idx_v[k])
        cols = slice(start, start + int(dm.nodes_nv[k]))
        adds[k] = bool(written[cols].any())
        written[cols] = True
    return adds, np.flatnonzero(~written).astype(np.int64)


def array_from_dual(cols: DualVector) -> np.ndarray:
    """DualVector columns, batch ``(*batch, ncols)`` → ``(*batch, 6, ncols)`` rows [dual; real]."""
    return np.concatenate([np.swapaxes(cols.dual, -1, -2), np.swapaxes(cols.real, -1, -2)], axis=-2)


def dual_from_array(J) -> Twists:
    """``(*batch, 6, ncols)`` rows [v; ω] (Pinocchio) → :class:`Twists` ``(*batch, ncols)``."""
    J = np.asarray(J, dtype=np.float64)
    if J.ndim < 2 or J.shape[-2] != 6:
        raise ValueError(f"J must have shape (*batch, 6, ncols), got {J.shape}")
    return Twists._new(np.swapaxes(J[..., 3:, :], -1, -2), np.swapaxes(J[..., :3, :], -1, -2))
