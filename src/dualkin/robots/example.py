"""Example robots of ``example_robot_data`` (package example-robot-data-loaders 5.0.0).

The names are the keys of ``example_robot_data.robots_loader.ROBOTS`` (72 in 5.0.0).
``cassie`` is an SDF model: it needs a Pinocchio built with SDFormat
(``pin.WITH_SDFORMAT``), which the PyPI ``pin`` wheel is not, so it is left out of
``example_names()`` there. Note that example-robot-data 5.0.0 maps ``"ur3"`` to its
UR5 loader (``ur3`` loads ``ur5_robot.urdf``); this module keeps that behaviour.

Two ways to load:

* ``geometry=True``: the package's own loader (``ROBOTS[name]()``), meshes and all;
  most of the time goes into reading meshes (about 90 s for all 71 robots here);
* ``geometry=False``: the kinematic model only, rebuilt the way the loader builds it
  (``pin.buildModelFromUrdf`` with a free-flyer root where the loader uses one, the SRDF
  rotor parameters, armature and reference configurations, the ±1 free-flyer limits),
  in milliseconds. Loaders that change the model in their own ``__init__`` (``human``,
  ``talos_legs``) go through the full loader and drop the geometry.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from os.path import join, normpath

import example_robot_data.robots_loader as _erd
import pinocchio as pin
from example_robot_data.utils import RobotLoader, getModelPath, readParamsFromSrdf

from .mimic import apply_urdf_mimic

#: Loaders whose own ``__init__`` only changes geometry (and ``q0``), not the model.
_GEOMETRY_ONLY_OVERRIDES = frozenset({"PandaLoaderCollision"})


def _loader_class(name: str) -> type[RobotLoader]:
    try:
        return _erd.ROBOTS[name]
    except KeyError:
        raise ValueError(f"not an example_robot_data robot name: {name!r}") from None


def _needs_sdf(cls: type[RobotLoader]) -> bool:
    return not cls.urdf_filename


def all_example_names() -> list[str]:
    """Every name ``example_robot_data`` knows (``ROBOTS`` keys), sorted, loadable or not."""
    return sorted(_erd.ROBOTS)


def example_names() -> list[str]:
    """Sorted names of the example robots this Pinocchio can load (cassie needs SDFormat)."""
    sdf_ok = bool(getattr(pin, "WITH_SDFORMAT", False))
    return sorted(n for n, c in _erd.ROBOTS.items() if sdf_ok or not _needs_sdf(c))


@dataclass(frozen=True, eq=False)
class ExampleModels:
    """What loading an example robot gives: model, geometry (or None), URDF/SDF path."""

    model: pin.Model
    visual_model: pin.GeometryModel | None
    collision_model: pin.GeometryModel | None
    source: str


def _sdf_error(name: str) -> RuntimeError:
    return RuntimeError(
        f"example robot {name!r} is an SDF model and this Pinocchio {pin.__version__} was "
        "built without SDFormat (pinocchio.WITH_SDFORMAT is False); it cannot be loaded"
    )


def _model_only(cls: type[RobotLoader]) -> tuple[pin.Model, str]:
    """The loader's model without reading meshes (see the module docstring)."""
    rel = join(cls.path, cls.urdf_subpath, cls.urdf_filename)
    model_path = cls.model_path if cls.model_path is not None else getModelPath(rel)
    urdf = join(model_path, rel)
    if cls.free_flyer:
        model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    else:
        model = pin.buildModelFromUrdf(urdf)
    if cls.srdf_filename:
        srdf = join(model_path, cls.path, cls.srdf_subpath, cls.srdf_filename)
        readParamsFromSrdf(model, srdf, False, cls.has_rotor_parameters, cls.ref_posture)
    if cls.free_flyer:  # RobotLoader.addFreeFlyerJointLimits
        upper, lower = model.upperPositionLimit, model.lowerPositionLimit
        upper[:7], lower[:7] = 1.0, -1.0
        model.upperPositionLimit, model.lowerPositionLimit = upper, lower
    return model, normpath(urdf)


def _fast_path_ok(cls: type[RobotLoader]) -> bool:
    return cls.__init__ is RobotLoader.__init__ or cls.__name__ in _GEOMETRY_ONLY_OVERRIDES


def load_example(name: str, *, mimic: bool = False, geometry: bool = True) -> ExampleModels:
    """Load the example robot ``name`` (a key of ``example_robot_data.robots_loader.ROBOTS``).

    ``mimic=True`` turns the URDF's ``<mimic>`` tags into ``JointModelMimic`` joints with
    ``pin.transformJointIntoMimic`` (``ValueError`` where Pinocchio cannot: see
    ``dualkin.robots.mimic.apply_urdf_mimic``). ``geometry=False`` skips the meshes and
    returns ``None`` geometry models. Raises ``ValueError`` for an unknown name and
    ``RuntimeError`` for an SDF robot on a Pinocchio without SDFormat.
    """
    cls = _loader_class(name)
    if _needs_sdf(cls) and not getattr(pin, "WITH_SDFORMAT", False):
        raise _sdf_error(name)
    if not geometry and _fast_path_ok(cls) and not _needs_sdf(cls):
        model, source = _model_only(cls)
        visual = collision = None
    else:
        inst = cls()
        model, source = inst.robot.model, normpath(inst.df_path)
        visual, collision = inst.robot.visual_model, inst.robot.collision_model
        if not geometry:
            visual = collision = None
    if mimic and source.endswith(".urdf"):
        model = apply_urdf_mimic(model, source, robot=name)
    return ExampleModels(model, visual, collision, source)


def joint_types(model: pin.Model) -> dict[str, int]:
    """Count of each joint type of ``model`` (shortnames, universe excluded), sorted by name."""
    return dict(sorted(Counter(j.shortname() for j in model.joints[1:]).items()))


@dataclass(frozen=True)
class ExampleStatus:
    """Outcome of loading one example robot; ``error`` is ``""`` when it loaded."""

    name: str
    ok: bool
    nq: int = 0
    nv: int = 0
    njoints: int = 0
    joint_types: dict[str, int] = field(default_factory=dict)
    seconds: float = 0.0
    error: str = ""


def example_robot_status(
    names: list[str] | None = None, *, mimic: bool = False, geometry: bool = False
) -> list[ExampleStatus]:
    """Try to load each example robot and report what happened (never raises per robot).

    ``names`` defaults to every name ``example_robot_data`` knows, cassie included.
    ``geometry=False`` (default) takes well under a second for all of them;
    ``geometry=True`` uses the package loaders with meshes (about 1.5 min here).
    """
    out = []
    for name in all_example_names() if names is None else names:
        start = time.perf_counter()
        try:
            model = load_example(name, mimic=mimic, geometry=geometry).model
        except Exception as exc:  # noqa: BLE001 - a status report records any failure
            out.append(
                ExampleStatus(
                    name,
                    False,
                    seconds=time.perf_counter() - start,
                    error=f"{type(exc).__name__}: {exc}",
                )
            )
            continue
        out.append(
            ExampleStatus(
                name,
                True,
                model.nq,
                model.nv,
                model.njoints,
                joint_types(model),
                time.perf_counter() - start,
            )
        )
    return out


def status_table(rows: list[ExampleStatus]) -> str:
    """Markdown table of ``example_robot_status`` rows."""
    lines = [
        "| name | status | nq | nv | njoints | joint types | s |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        types = ", ".join(f"{k.removeprefix('JointModel')}×{v}" for k, v in r.joint_types.items())
        status = "ok" if r.ok else f"FAIL ({r.error})"
        lines.append(
            f"| {r.name} | {status} | {r.nq} | {r.nv} | {r.njoints} | {types} | {r.seconds:.2f} |"
        )
    return "\n".join(lines)


__all__ = [
    "ExampleModels",
    "ExampleStatus",
    "all_example_names",
    "example_names",
    "example_robot_status",
    "joint_types",
    "load_example",
    "status_table",
]
