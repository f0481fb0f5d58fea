"""Layer 1: dual quaternions, Δ to orthogonal dual tensors, exp/log, natural invariants; §3–4."""

from . import real
from .dual_quaternion import UNIT_TOLERANCE, DualQuaternion, check_unit, sclerp
from .tensor_maps import (
    check_orthogonal,
    dual_quaternion_from_dual_tensor,
    dual_quaternion_from_matrix,
    dual_tensor_from_dual_quaternion,
    dual_tensor_from_euler_vector,
    dual_tensor_from_matrix,
    dual_tensor_from_natural_invariants,
    dual_tensor_from_rotation_translation,
    euler_vector_from_dual_tensor,
    matrix_from_dual_quaternion,
    matrix_from_dual_tensor,
    natural_invariants,
    natural_invariants_from_euler_vector,
    structural_invariants,
)

__all__ = [
    "DualQuaternion",
    "UNIT_TOLERANCE",
    "check_unit",
    "sclerp",
    "real",
    "check_orthogonal",
    "dual_quaternion_from_dual_tensor",
    "dual_quaternion_from_matrix",
    "dual_tensor_from_dual_quaternion",
    "dual_tensor_from_euler_vector",
    "dual_tensor_from_matrix",
    "dual_tensor_from_natural_invariants",
    "dual_tensor_from_rotation_translation",
    "euler_vector_from_dual_tensor",
    "matrix_from_dual_quaternion",
    "matrix_from_dual_tensor",
    "natural_invariants",
    "natural_invariants_from_euler_vector",
    "structural_invariants",
]
