"""dualkin: robot kinematics in the dual algebra of higher-order fractional Cayley transforms.

The core (``dualkin.algebra``, ``dualkin.quaternion``, ``dualkin.cayley``,
``dualkin.kinematics``) needs numpy only: ``import dualkin`` never imports Pinocchio or
meshcat. Pinocchio lives in :mod:`dualkin.bridge` and :mod:`dualkin.robots`, meshcat in
:mod:`dualkin.viz`.

Conventions: quaternions (w, x, y, z), Hamilton, active; a pose (R, p) is the unit dual
quaternion r + ε½pr and the orthogonal dual tensor (I + εp̃)Q; a twist is the dual
vector ω + εv (angular + ε·linear). See README.md and docs/conventions.md.
"""

from . import cayley  # callable package: dk.cayley(v, n) = cay_{n/2}(v), Eq. 46/50
from .algebra import DualNumber, DualTensor, DualVector, functions
from .cayley import (
    Cayley,
    Euler,
    IllConditionedBranchWarning,
    Parameterization,
    cayley_inverse,
    cayley_tensor,
)
from .kinematics import dcay, dcay_inv, dexp, dexp_inv  # Eq. 82/84/88/89, spatial convention
from .quaternion import (
    DualQuaternion,
    dual_quaternion_from_dual_tensor,
    dual_quaternion_from_matrix,
    dual_tensor_from_dual_quaternion,
    dual_tensor_from_matrix,
    euler_vector_from_dual_tensor,
    matrix_from_dual_quaternion,
    matrix_from_dual_tensor,
    natural_invariants,
    sclerp,
)

__version__ = "0.1.0"

__all__ = [
    "cayley",
    "cayley_tensor",
    "cayley_inverse",
    "IllConditionedBranchWarning",
    "Parameterization",
    "Cayley",
    "Euler",
    "dcay",
    "dcay_inv",
    "dexp",
    "dexp_inv",
    "DualNumber",
    "DualVector",
    "DualTensor",
    "DualQuaternion",
    "functions",
    "dual_quaternion_from_dual_tensor",
    "dual_quaternion_from_matrix",
    "dual_tensor_from_dual_quaternion",
    "dual_tensor_from_matrix",
    "euler_vector_from_dual_tensor",
    "matrix_from_dual_quaternion",
    "matrix_from_dual_tensor",
    "natural_invariants",
    "sclerp",
]
