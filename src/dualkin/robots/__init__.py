"""Robot models for dualkin: the project's own files, ``all_joints``, example robots.

This package imports Pinocchio (and ``example_robot_data``) at import time; it is the
only place besides ``dualkin.bridge`` allowed to. ``import dualkin`` never imports it.

Public API::

    load(name, *, mimic=False, geometry=True) -> Robot
    available() -> list[str]
    Robot(name, model, visual_model, collision_model, source, end_effector)
    all_joints_model() -> pin.Model            # every Pinocchio 4.1 joint type
    ALL_JOINT_TYPES                            # their JointModel.shortname() strings
    random_configurations(model, n, *, rng, outside_limits=False) -> (n, nq) array
    random_velocities(model, n, *, rng) -> (n, nv) array
    named_configuration(model, "reference" | "neutral") -> (nq,) array
    example_names(), example_robot_status(...), status_table(rows)
    data_dir() -> Path                         # folder of the project's robot files
"""

from ._files import PROJECT_FILES, data_dir, project_file
from .all_joints import ALL_JOINT_TYPES, all_joints_geometry, all_joints_model
from .example import (
    ExampleStatus,
    all_example_names,
    example_names,
    example_robot_status,
    joint_types,
    status_table,
)
from .loading import ALL_JOINTS, Robot, available, default_end_effector, load
from .mimic import MimicTag, apply_urdf_mimic, urdf_mimic_tags
from .sampling import (
    configuration_layout,
    named_configuration,
    random_configurations,
    random_velocities,
)

__all__ = [
    "ALL_JOINTS",
    "ALL_JOINT_TYPES",
    "PROJECT_FILES",
    "ExampleStatus",
    "MimicTag",
    "Robot",
    "all_example_names",
    "all_joints_geometry",
    "all_joints_model",
    "apply_urdf_mimic",
    "available",
    "configuration_layout",
    "data_dir",
    "default_end_effector",
    "example_names",
    "example_robot_status",
    "joint_types",
    "named_configuration",
    "load",
    "project_file",
    "random_configurations",
    "random_velocities",
    "status_table",
    "urdf_mimic_tags",
]
