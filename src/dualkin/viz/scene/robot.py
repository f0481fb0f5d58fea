"""A robot's geometry in a meshcat scene, placed from per-joint 4x4 placements.

Meshes are loaded by Pinocchio's ``pinocchio.visualize.MeshcatVisualizer`` (Collada with
its own materials, STL, OBJ, coal primitives) into ``/dualkin/robots/<name>/visuals/<geom>``.
Placements are **not** computed by Pinocchio: :meth:`RobotVisual.set_joint_placements`
takes joint placements from any forward kinematics, (njoints, 4, 4) in Pinocchio's joint
indexing (0 = universe), and sets oMg = oMi[parentJoint] · placement · diag(meshScale), the
formula of ``pin.updateGeometryPlacements`` + ``MeshcatVisualizer.updatePlacements``.

Colour: a Collada mesh keeps several three.js materials in an array, and meshcat's
``color`` property only recolours single-material meshes, so a robot drawn with
``color=`` (a translucent "ghost") has its mesh files loaded as geometry only
(``_meshfile_geometry``) with one ``MeshLambertMaterial`` of that colour and opacity.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .geometry import as_rgba, color_int, geometry_placements

__all__ = ["RobotVisual", "geometry_arrays", "local_outline"]

_NAME_RE = re.compile(r"[A-Za-z0-9_.\-]+")


def geometry_arrays(geometry_model):
    """``(names, parent_joints (n,), placements (n, 4, 4), scales (n, 3))`` of a
    ``pin.GeometryModel`` (attributes only; works on any object with ``geometryObjects``)."""
    objs = list(geometry_model.geometryObjects)
    names = [g.name for g in objs]
    parents = np.array([int(g.parentJoint) for g in objs], dtype=int)
    placements = np.array([np.asarray(g.placement.homogeneous) for g in objs]).reshape(-1, 4, 4)
    scales = np.array([np.asarray(g.meshScale, dtype=float) for g in objs]).reshape(-1, 3)
    return names, parents, placements, scales


#: the 26 directions of a cube's faces, edges and corners: support points along them
_DIRECTIONS = np.array([(x, y, z) for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)
                        if (x, y, z) != (0, 0, 0)], dtype=float)


def local_outline(geometry_model) -> np.ndarray:
    """(ngeom, 26, 3) points of every geometry object in its own frame that outline it: for
    a mesh, its vertex farthest along each of 26 directions (coal loads mesh vertices scaled
    by ``meshScale``); for a primitive, the corners of coal's ``aabb_local``; a geometry with
    neither contributes its origin. Points on the surface: a camera framed on them does not
    leave the margin an axis-aligned box would."""
    out = np.zeros((len(geometry_model.geometryObjects), len(_DIRECTIONS), 3))
    for k, g in enumerate(geometry_model.geometryObjects):
        try:
            V = np.asarray(g.geometry.vertices(), dtype=float).reshape(-1, 3)
        except (AttributeError, RuntimeError, TypeError):
            V = np.zeros((0, 3))
        if len(V) and np.all(np.isfinite(V)):
            out[k] = V[np.argmax(V @ _DIRECTIONS.T, axis=0)]
            continue
        try:
            g.geometry.computeLocalAABB()
            lo = np.asarray(g.geometry.aabb_local.min_, dtype=float)
            hi = np.asarray(g.geometry.aabb_local.max_, dtype=float)
        except (AttributeError, RuntimeError, TypeError):
            continue
        if np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi >= lo):
            out[k] = 0.5 * (lo + hi) + 0.5 * np.sign(_DIRECTIONS) * (hi - lo)
    return out


def _make_loader_class():
    import meshcat.geometry as mg
    from pinocchio.visualize import MeshcatVisualizer

    class _Loader(MeshcatVisualizer):
        """Pinocchio's loader; with ``dk_material`` set, mesh files become geometry-only
        meshes with that material (so colour and opacity apply to Collada files too)."""

        dk_material = None

        def loadViewerGeometryObject(self, geometry_object, geometry_type, color=None):
            suffix = Path(geometry_object.meshPath).suffix.lower()
            if self.dk_material is None or suffix not in (".dae", ".stl", ".obj"):
                if self.dk_material is not None:
                    r, g, b, a = self.dk_rgba
                    color = [r, g, b, a]
                return super().loadViewerGeometryObject(geometry_object, geometry_type, color)
            path = geometry_object.meshPath
            if suffix == ".stl":
                geom = mg.StlMeshGeometry.from_file(path)
            else:
                with open(path) as f:
                    geom = mg.MeshGeometry(f.read(), suffix[1:])
            node = self.viewer[self.getViewerNodeName(geometry_object, geometry_type)]
            node.set_object(geom, self.dk_material)

    return _Loader


class RobotVisual:
    """One robot in a scene (made by :meth:`dualkin.viz.Viewer.add_robot`).

    Attributes: ``name``, ``path`` (its root node), ``geometry_names``, ``node_paths``
    (one per visual geometry object), ``parent_joints``, ``placements``, ``scales``,
    ``njoints``.
    """

    def __init__(self, vis, model, visual_model, *, name: str = "robot",
                 collision_model=None, color=None, opacity: float | None = None,
                 root: str = "/dualkin/robots"):
        if not _NAME_RE.fullmatch(name):
            raise ValueError(f"robot name must match {_NAME_RE.pattern}, got {name!r}")
        import warnings

        self.name = name
        self.path = f"{root}/{name}"
        self._vis = vis
        self.model = model
        self.visual_model = visual_model
        self.njoints = int(model.njoints)
        Loader = _make_loader_class()
        loader = Loader(model, collision_model, visual_model)
        if color is not None or opacity is not None:
            import meshcat.geometry as mg

            rgba = as_rgba(0xD0D0D0 if color is None else color, opacity)
            loader.dk_rgba = rgba
            loader.dk_material = mg.MeshLambertMaterial(color=color_int(rgba[:3]),
                                                        opacity=rgba[3])
        self.rgba = None if loader.dk_material is None else loader.dk_rgba
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*get_image.*")
            loader.initViewer(viewer=vis)
        loader.loadViewerModel(rootNodeName=self.path)
        self._loader = loader
        (self.geometry_names, self.parent_joints, self.placements,
         self.scales) = geometry_arrays(visual_model)
        self.visuals_path = f"{self.path}/visuals"
        self.node_paths = [f"{self.visuals_path}/{n}" for n in self.geometry_names]
        self._nodes = [vis[p] for p in self.node_paths]
        self._outline = local_outline(visual_model)

    def bounding_points(self, joint_placements) -> np.ndarray:
        """World points (..., ngeom · 26, 3) outlining every visual geometry
        (:func:`local_outline`), from joint placements (..., njoints, 4, 4): what framing a
        camera on the robot needs."""
        oMg = self.geometry_placements(joint_placements, scaled=False)   # (..., ngeom, 4, 4)
        P = np.einsum("...gij,gkj->...gki", oMg[..., :3, :3], self._outline) \
            + oMg[..., None, :3, 3]
        return P.reshape(*P.shape[:-3], -1, 3)

    def geometry_placements(self, joint_placements, scaled: bool = True) -> np.ndarray:
        """oMg (..., ngeom, 4, 4) from joint placements (..., njoints, 4, 4); with
        ``scaled`` the mesh scale is folded in (the matrix meshcat receives)."""
        oMi = np.asarray(joint_placements, dtype=float)
        if oMi.shape[-3:] != (self.njoints, 4, 4):
            raise ValueError(f"{self.name}: joint placements must be (..., {self.njoints}, 4, 4) "
                             f"(Pinocchio joint indexing, 0 = universe), got {oMi.shape}")
        return geometry_placements(oMi, self.parent_joints, self.placements,
                                   self.scales if scaled else None)

    def set_joint_placements(self, joint_placements) -> np.ndarray:
        """Place every visual geometry from (njoints, 4, 4) joint placements; returns the
        (ngeom, 4, 4) matrices sent."""
        oMg = self.geometry_placements(joint_placements)
        if oMg.ndim != 3:
            raise ValueError("set_joint_placements takes one configuration, (njoints, 4, 4)")
        for node, T in zip(self._nodes, oMg):
            node.set_transform(T)
        return oMg

    def set_visible(self, visible: bool) -> None:
        self._vis[self.visuals_path].set_property("visible", bool(visible))

    def __repr__(self) -> str:
        return f"<RobotVisual {self.name!r} at {self.path}: {len(self.node_paths)} geometries>"
