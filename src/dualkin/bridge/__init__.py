"""Layer 4: the Pinocchio bridge (the only package besides ``dualkin.robots`` that imports
``pinocchio``): conversions of SE3/Motion/Force/XYZQUAT/actions to dual objects, and
dual kinematics of any ``pin.Model``.
"""

from .conversions import (
    action_from_dual_tensor,
    dual_action_from_dual_tensor,
    dual_quaternion_from_se3,
    dual_quaternion_from_xyzquat,
    dual_tensor_from_action,
    dual_tensor_from_se3,
    dual_vector_from_force,
    dual_vector_from_motion,
    force_from_dual_vector,
    motion_from_dual_vector,
    se3_from_dual_quaternion,
    se3_from_dual_tensor,
    xyzquat_from_dual_quaternion,
)
from .fk import KinematicsResult, Placements, Twists, forward_kinematics
from .jacobians import cayley_jacobian, frame_jacobian, joint_jacobian, joint_jacobians
from .model import DualModel, JointKind, NonUnitConfigurationWarning

__all__ = [
    "action_from_dual_tensor",
    "dual_action_from_dual_tensor",
    "dual_quaternion_from_se3",
    "dual_quaternion_from_xyzquat",
    "dual_tensor_from_action",
    "dual_tensor_from_se3",
    "dual_vector_from_force",
    "dual_vector_from_motion",
    "force_from_dual_vector",
    "motion_from_dual_vector",
    "se3_from_dual_quaternion",
    "se3_from_dual_tensor",
    "xyzquat_from_dual_quaternion",
]
# robot kinematics in dual form (issue 5)
__all__ += [
    "DualModel",
    "JointKind",
    "NonUnitConfigurationWarning",
    "forward_kinematics",
    "KinematicsResult",
    "Placements",
    "Twists",
    "joint_jacobians",
    "joint_jacobian",
    "frame_jacobian",
    "cayley_jacobian",
]

# Optional parts written in their own modules; imported when present.
try:  # noqa: SIM105
    from .cayley import cayley_from_se3, se3_from_cayley  # noqa: F401

    __all__ += ["cayley_from_se3", "se3_from_cayley"]
except ImportError:  # pragma: no cover - during development only
    pass
