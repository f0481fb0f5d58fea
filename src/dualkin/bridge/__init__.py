"""Layer 4: the Pinocchio bridge (with ``dualkin.robots`` the only importer of
``pinocchio``): conversions of SE3/Motion/Force/XYZQUAT/actions and of WORLD/LOCAL/
LOCAL_WORLD_ALIGNED velocities to dual objects, Cayley-n coordinates of placements, and
dual kinematics (FK, twist propagation, Jacobians) of any ``pin.Model``.
"""

from .._threads import set_threads, threads
from .cayley import cayley_from_se3, se3_from_cayley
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
from .data import DualData
from .engine import forward_kinematics
from .model import DualModel, JointKind, NonUnitConfigurationError, NonUnitConfigurationWarning
from .result import KinematicsResult, Placements, Twists, array_from_dual, dual_from_array
from .twists import (
    body_twist_from_motion,
    motion_from_body_twist,
    motion_from_spatial_twist,
    motion_from_twist,
    reference_frame,
    spatial_twist_from_motion,
    twist_from_motion,
)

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
    "DualData",
    "set_threads",
    "threads",
    "JointKind",
    "NonUnitConfigurationError",
    "NonUnitConfigurationWarning",
    "forward_kinematics",
    "KinematicsResult",
    "Placements",
    "Twists",
    "joint_jacobians",
    "joint_jacobian",
    "frame_jacobian",
    "cayley_jacobian",
    "array_from_dual",
    "dual_from_array",
]


def joint_jacobians(res: KinematicsResult, extended: bool = False, form: str = "array"):
    """``res.joint_jacobians(extended, form)`` (``pin.computeJointJacobians``)."""
    return res.joint_jacobians(extended, form)


def joint_jacobian(res: KinematicsResult, joint, reference="local", form: str = "array"):
    """``res.joint_jacobian(joint, reference, form)`` (``pin.getJointJacobian``)."""
    return res.joint_jacobian(joint, reference, form)


def frame_jacobian(res: KinematicsResult, frame, reference="local", form: str = "array"):
    """``res.frame_jacobian(frame, reference, form)`` (``pin.getFrameJacobian``)."""
    return res.frame_jacobian(frame, reference, form)


def cayley_jacobian(res: KinematicsResult, frame, n: int, branch="auto", form: str = "dual"):
    """``res.cayley_jacobian(frame, n, branch, form)``: (coords, ∂v/∂q) through dcay_n⁻¹."""
    return res.cayley_jacobian(frame, n, branch, form)
__all__ += ["cayley_from_se3", "se3_from_cayley"]
__all__ += [
    "spatial_twist_from_motion",
    "body_twist_from_motion",
    "twist_from_motion",
    "motion_from_spatial_twist",
    "motion_from_body_twist",
    "motion_from_twist",
    "reference_frame",
]
