"""Layer 2: every parameterization of a pose as one protocol (paper §5–§7, §9).

* Cayley-n for every n ≥ 1 with all n branches: :func:`cayley` (Eq. 46/50),
  :func:`cayley_tensor` (Eq. 57), :func:`cayley_inverse` (Eq. 47/49), :func:`shadow`,
  :func:`branch_of`, :func:`cayley_margin`; cay_{1/2} (Eq. 42) and the first-order tensor
  Cayley map (Eq. 27/31).
* The caym family (Theorems 15–17, corrected): :class:`CaymParameterization` and the named
  members :class:`Cayley`, :class:`NormalRodrigues`, :class:`SinFamily` (:func:`orthographic`,
  :func:`lambert`), :class:`Breusing`; the exponential coordinates :class:`Euler`.
* Composition in coordinates: :func:`rodrigues_compose` (Eq. 45),
  :func:`modified_rodrigues_compose` (Eq. 41), :func:`cayley_compose` (Eq. 58).
* :class:`Parameterization`, the protocol all members implement.

numpy only. The module object is callable: ``dualkin.cayley(v, n)`` is :func:`cayley`, so the
public name ``dk.cayley(v, n)`` (docs/design.md) and the package ``dualkin.cayley`` are one object
(``import dualkin.cayley as dc; dc.Cayley(3)`` and ``dk.cayley(v, 3)`` both work).
"""

import sys as _sys
import types as _types

from .composition import cayley_compose, compose, modified_rodrigues_compose, rodrigues_compose
from .family import (
    Breusing,
    Cayley,
    CaymParameterization,
    Euler,
    NormalRodrigues,
    SinFamily,
    lambert,
    orthographic,
    standard_parameterizations,
)
from .protocol import Parameterization
from .transforms import (
    SHADOW_CONDITION_LIMIT,
    IllConditionedBranchWarning,
    SingularBranchError,
    branch_of,
    cayley,
    cayley_best_branch,
    cayley_branch_margins,
    cayley_branches,
    cayley_condition,
    cayley_half,
    cayley_inverse,
    cayley_margin,
    cayley_tensor,
    cayley_tensor_first_order,
    pose_quaternion,
    shadow,
)

__all__ = [
    "Parameterization",
    "CaymParameterization",
    "Cayley",
    "NormalRodrigues",
    "SinFamily",
    "orthographic",
    "lambert",
    "Breusing",
    "Euler",
    "standard_parameterizations",
    "SingularBranchError",
    "IllConditionedBranchWarning",
    "SHADOW_CONDITION_LIMIT",
    "cayley_condition",
    "cayley",
    "cayley_tensor",
    "cayley_half",
    "cayley_tensor_first_order",
    "cayley_inverse",
    "cayley_branches",
    "cayley_margin",
    "cayley_branch_margins",
    "cayley_best_branch",
    "branch_of",
    "shadow",
    "pose_quaternion",
    "cayley_compose",
    "rodrigues_compose",
    "modified_rodrigues_compose",
    "compose",
]


class _CallableModule(_types.ModuleType):
    """The ``dualkin.cayley`` package, callable as :func:`cayley`."""

    def __call__(self, v, n):
        """cay_{n/2}(v): see :func:`dualkin.cayley.cayley`."""
        return cayley(v, n)


_sys.modules[__name__].__class__ = _CallableModule
