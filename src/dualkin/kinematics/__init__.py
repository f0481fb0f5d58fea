"""Layer 3: tangent operators, dual twists and the kinematic equation in every form (§8–§9).

* :mod:`.twists`: spatial **ω** = vect(Ṙ**R**ᵀ) and body **ω**_B = **R**ᵀ**ω** twists of a pose
  and its rate (Eq. 66–76);
* :mod:`.dexp`: dexp, dexp⁻¹ of the dual Euler vector (Eq. 81–85);
* :mod:`.dcay`: dcay_n, dcay_n⁻¹ for any n (Theorem 20, Eq. 86–89), in the polynomial form
  of :mod:`.polynomials` (exact at pure translations, stable at 0);
* :mod:`.invariants`: rates of the natural invariants (Eq. 77–80);
* :mod:`.steppers`: RK4 and Dormand–Prince 5(4).

Conventions: twists are dual vectors ω + εv (angular + ε·linear); the spatial operator
maps coordinate rates to the spatial twist (Pinocchio WORLD), its transpose to the body
twist (Pinocchio LOCAL).
"""

from .axial import AxialTensor
from .dcay import check_dcay_invertible, dcay, dcay_body, dcay_inv, dcay_inv_body
from .dexp import check_dexp_invertible, dexp, dexp_body, dexp_inv, dexp_inv_body
from .frames import FRAMES, check_frame
from .invariants import natural_invariant_rates, twist_from_natural_invariant_rates
from .polynomials import poly_over_power, tangent_coefficients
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
    "FRAMES",
    "body_from_spatial",
    "body_twist",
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
    "natural_invariant_rates",
    "poly_over_power",
    "pose_rate",
    "spatial_from_body",
    "spatial_twist",
    "tangent_coefficients",
    "twist",
    "twist_from_natural_invariant_rates",
]
