"""``load(name)``: one entry point for every robot dualkin knows.

A name is resolved in this order:

1. a path (``str`` or ``os.PathLike``) to a ``.urdf``, ``.xml`` or ``.mjcf`` file, or any
   string containing a path separator: loaded from disk (URDF or MJCF, told apart by the
   XML root element ``<robot>`` / ``<mujoco>``);
2. a project robot, the file stem of a file in ``robots/``: ``planar``, ``floating``,
   ``continuous_chain``, ``prismatic_chain``, ``spherical``, ``mimic``;
3. ``"all_joints"``: ``dualkin.robots.all_joints_model()``;
4. an ``example_robot_data`` robot name (``dualkin.robots.example_names()``).
"""

from __future__ import annotations

import difflib
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import pinocchio as pin

from . import all_joints as _aj
from ._files import PROJECT_FILES, project_file
from .example import all_example_names, example_names, load_example

ALL_JOINTS = "all_joints"

#: Default end-effector frame of the project robots.
PROJECT_END_EFFECTORS: dict[str, str] = {
    "planar": "tool",
    "floating": "tip",
    "continuous_chain": "tip",
    "prismatic_chain": "tip",
    "spherical": "tip",
    "mimic": "tip",
}

#: Default end-effector frames of example robots where the generic rule (the last frame
#: of the last joint) would pick a finger.
EXAMPLE_END_EFFECTORS: dict[str, str] = {
    "panda": "panda_hand_tcp",
    "panda_collision": "panda_hand_tcp",
    **{
        name: "tool0"
        for name in (
            "ur3",
            "ur3_gripper",
            "ur3_limited",
            "ur5",
            "ur5_gripper",
            "ur5_limited",
            "ur10",
            "ur10_limited",
        )
    },
    "kinova": "j2s6s200_end_effector",
}

_SUFFIXES = (".urdf", ".xml", ".mjcf")


@dataclass(frozen=True, eq=False)
class Robot:
    """A loaded robot.

    Attributes:
        name: the name it was loaded by (for a path: the file stem).
        model: the kinematic tree (``pin.Model``); joint 0 is the universe.
        visual_model, collision_model: ``pin.GeometryModel`` for display / collision, or
            ``None`` when loaded with ``geometry=False``.
        source: absolute path of the URDF/MJCF file, or ``"dualkin.robots.all_joints_model"``.
        end_effector: name of a frame of ``model`` to use as the default end effector.
    """

    name: str
    model: pin.Model
    visual_model: pin.GeometryModel | None
    collision_model: pin.GeometryModel | None
    source: str
    end_effector: str

    @property
    def end_effector_id(self) -> int:
        """Frame index of ``end_effector`` in ``model.frames``."""
        return self.model.getFrameId(self.end_effector)


def default_end_effector(model: pin.Model) -> str:
    """The last frame attached to the last joint of ``model`` (``universe`` if no joint)."""
    last = model.njoints - 1
    names = [f.name for f in model.frames if f.parentJoint == last]
    return names[-1] if names else model.frames[0].name


def available() -> list[str]:
    """Sorted names ``load`` accepts by name: project robots, ``all_joints``, example robots."""
    return sorted({*PROJECT_FILES, ALL_JOINTS, *example_names()})


def _format_kind(path: Path) -> str:
    try:
        root = ET.parse(str(path)).getroot().tag
    except ET.ParseError as exc:
        raise ValueError(f"load: {path} is not a well-formed XML file: {exc}") from None
    if root == "robot":
        return "urdf"
    if root == "mujoco":
        return "mjcf"
    raise ValueError(
        f"load: {path} has XML root <{root}>; expected <robot> (URDF) or <mujoco> (MJCF)"
    )


def _load_file(path: Path, *, name: str, mimic: bool, geometry: bool, ee: str | None) -> Robot:
    path = path.expanduser().resolve()
    if not path.is_file():
        raise FileNotFoundError(f"load: no robot file at {path}")
    kind = _format_kind(path)
    visual = collision = None
    if kind == "urdf":
        try:
            model = pin.buildModelFromUrdf(str(path), mimic=mimic)
        except ValueError as exc:
            raise ValueError(f"load: Pinocchio cannot build {path} (mimic={mimic}): {exc}") from exc
        if geometry:
            # "package://pkg/..." resolves against these; primitive shapes need none.
            dirs = [str(p) for p in (path.parent, *list(path.parents)[:3])]
            visual = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.VISUAL, None, dirs)
            collision = pin.buildGeomFromUrdf(
                model, str(path), pin.GeometryType.COLLISION, None, dirs
            )
    else:  # MJCF has no mimic tags (its <equality> constraints are not joints): mimic is moot
        model = pin.buildModelFromMJCF(str(path))
        if geometry:
            visual = pin.buildGeomFromMJCF(model, str(path), pin.GeometryType.VISUAL)
            collision = pin.buildGeomFromMJCF(model, str(path), pin.GeometryType.COLLISION)
    return Robot(name, model, visual, collision, str(path), ee or default_end_effector(model))


def _looks_like_path(name: str | os.PathLike) -> bool:
    if isinstance(name, os.PathLike):
        return True
    return name.lower().endswith(_SUFFIXES) or "/" in name or os.sep in name


def _unknown(name: str) -> ValueError:
    names = available()
    close = difflib.get_close_matches(name, names, n=5, cutoff=0.5)
    hint = f"close matches: {', '.join(close)}" if close else "no close match"
    return ValueError(
        f"load: unknown robot name {name!r} ({hint}). dualkin.robots.available() lists all "
        f"{len(names)} names; a path to a .urdf/.xml/.mjcf file is also accepted"
    )


def load(name: str | os.PathLike, *, mimic: bool = False, geometry: bool = True) -> Robot:
    """Load a robot by name or path (resolution order in the module docstring).

    Args:
        name: a project robot, ``"all_joints"``, an example robot name, or a file path.
        mimic: build URDF ``<mimic>`` tags as ``JointModelMimic`` joints (Pinocchio's
            ``buildModelFromUrdf(path, mimic=True)`` for files, ``transformJointIntoMimic``
            for example robots). Without it the tagged joints are independent joints.
            Ignored for MJCF (no mimic tags) and ``all_joints`` (always has mimic joints).
        geometry: also build the visual and collision ``GeometryModel``s (for example
            robots this reads meshes and dominates the time); ``False`` leaves them ``None``.

    Returns:
        a ``Robot``.

    Raises:
        ValueError: unknown name (the message lists close matches), or a model
            Pinocchio cannot build (e.g. ``mimic=True`` on a robot whose mimicked joint
            comes after the mimicking one).
        FileNotFoundError: a path that does not exist.
        RuntimeError: an example robot this Pinocchio cannot load (cassie needs SDFormat).
        TypeError: ``name`` is neither ``str`` nor ``os.PathLike``.
    """
    if not isinstance(name, (str, os.PathLike)):
        raise TypeError(f"load: name must be a str or os.PathLike, got {type(name).__name__}")
    if _looks_like_path(name):
        path = Path(name)
        return _load_file(path, name=path.stem, mimic=mimic, geometry=geometry, ee=None)
    if name in PROJECT_FILES:
        return _load_file(
            project_file(name),
            name=name,
            mimic=mimic,
            geometry=geometry,
            ee=PROJECT_END_EFFECTORS[name],
        )
    if name == ALL_JOINTS:
        model = _aj.all_joints_model()
        visual = collision = None
        if geometry:
            visual = _aj.all_joints_geometry(model)
            collision = _aj.all_joints_geometry(model)
        return Robot(
            name, model, visual, collision, "dualkin.robots.all_joints_model", _aj.END_EFFECTOR
        )
    if name in all_example_names():
        loaded = load_example(name, mimic=mimic, geometry=geometry)
        ee = EXAMPLE_END_EFFECTORS.get(name) or default_end_effector(loaded.model)
        return Robot(
            name, loaded.model, loaded.visual_model, loaded.collision_model, loaded.source, ee
        )
    raise _unknown(name)
