"""Layer 3: tangent operators, dual twists and the kinematic equation in every form (§8–§9).

* :mod:`.twists`: spatial **ω** = vect(Ṙ**R**ᵀ) and body **ω**_B = **R**ᵀ**ω** twists of a pose
  and its rate (Eq. 66–76);
* :mod:`.dexp`: dexp, dexp⁻¹ of the dual Euler vector (Eq. 81–85);
* :mod:`.dcay`: dcay_n, dcay_n⁻¹ for any n (Theorem 20, Eq. 86–89), in the polynomial form
  of :mod:`.polynomials` (exact at pure translations, stable at 0);
* :mod:`.invariants`: rates of the natural invariants (Eq. 77–80);
* :mod:`.tangent`: the tangent operator of every Parameterization member (Euler, Cayley-n,
  the caym family) and :func:`rate`, the kinematic equation **v̇** = T⁻¹**ω** / T^{−T}**ω**_B;
* :mod:`.integrate`: :func:`integrate`, initial value problems (Eq. 70, 74–76, 83, 85, 90,
  91) in every form with RK4 or Dormand–Prince 5(4), chart switching (:mod:`.charts`) and
  constraint projection (:mod:`.forms`); :mod:`.steppers` holds the Runge–Kutta steps.

Conventions: twists are dual vectors ω + εv (angular + ε·linear); the spatial operator
maps coordinate rates to the spatial twist (Pinocchio WORLD), its transpose to the body
twist (Pinocchio LOCAL).
"""

from .axial import AxialTensor
from .charts import SWITCHING_MODES, Chart
from .dcay import check_dcay_invertible, dcay, dcay_body, dcay_inv, dcay_inv_body
from .dexp import check_dexp_invertible, dexp, dexp_body, dexp_inv, dexp_inv_body
from .frames import FRAMES, check_frame
from .integrate import METHODS, NON_MINIMAL_FORMS, TwistFunctionError, integrate
from .invariants import natural_invariant_rates, twist_from_natural_invariant_rates
from .polynomials import cayley_scalars, tangent_coefficients
from .result import IntegrationResult, SwitchEvent
from .tangent import (
    as_parameterization,
    rate,
    register_tangent,
    tangent,
    tangent_inverse,
    tangent_operator,
    tangent_operator_inverse,
    twist_from_rate,
)
from .twists import (
    body_from_spatial,
    body_twist,
    pose_rate,
    spatial_from_body,
    spatial_twist,
    twist,
)

__all__ = [
    "AxialTensor",
    "Chart",
    "FRAMES",
    "IntegrationResult",
    "METHODS",
    "NON_MINIMAL_FORMS",
    "SWITCHING_MODES",
    "SwitchEvent",
    "TwistFunctionError",
    "as_parameterization",
    "body_from_spatial",
    "body_twist",
    "cayley_scalars",
    "check_dcay_invertible",
    "check_dexp_invertible",
    "check_frame",
    "dcay",
    "dcay_body",
    "dcay_inv",
    "dcay_inv_body",
    "dexp",
    "dexp_body",
    "dexp_inv",
    "dexp_inv_body",
    "integrate",
    "natural_invariant_rates",
    "pose_rate",
    "rate",
    "register_tangent",
    "spatial_from_body",
    "spatial_twist",
    "tangent",
    "tangent_coefficients",
    "tangent_inverse",
    "tangent_operator",
    "tangent_operator_inverse",
    "twist",
    "twist_from_natural_invariant_rates",
    "twist_from_rate",
]
