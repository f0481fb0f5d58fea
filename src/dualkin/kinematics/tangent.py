"""Tangent operators of every :class:`~dualkin.cayley.Parameterization` member, and rates.

For coordinates **v** of a chart φ: **v** ↦ **R**, the spatial tangent operator T(**v**) maps the
coordinate rate to the spatial twist, **ω** = T **v̇**, and its transpose to the body twist,
**ω**_B = Tᵀ **v̇** (Eq. 81, 85, 86). Members:

* :class:`~dualkin.cayley.Euler`: T = dexp_**v** (Eq. 82), T⁻¹ = dexp⁻¹ (Eq. 84);
* :class:`~dualkin.cayley.Cayley` (n): T = dcay_n(**v**) (Eq. 88), T⁻¹ = dcay_n⁻¹ (Eq. 89);
* every :class:`~dualkin.cayley.CaymParameterization` (normal Rodrigues, orthographic,
  Lambert, Breusing, the sin family, any user scale a(Y)): caym_{n/2}(**v**) = cay_{n/2}(**w**)
  with **w** = **v**/a(Y), Y = **v**·**v**, so by the chain rule

      T(**v**) = dcay_n(**w**) J,   J = ∂**w**/∂**v** = I/a − (2a′/a²) **v**⊗**v**,
      T⁻¹(**v**) = J⁻¹ dcay_n⁻¹(**w**),   J⁻¹ = a I + (2a a′/(a − 2a′Y)) **v**⊗**v**,

  all with dual a = a(Y), a′ = da/dY(Y) (Theorems 15–17). Since **w** ∥ **v**, every operator is
  an :class:`~dualkin.kinematics.axial.AxialTensor` a I + b ṽ + c **v**⊗**v** on **v**.

Other implementations of the protocol can add theirs with :func:`register_tangent`.
:func:`rate` is the kinematic equation **v̇** = T⁻¹**ω** = T^{−T}**ω**_B (Eq. 83, 85, 87, 90,
91) and :func:`twist_from_rate` its inverse.
"""

from __future__ import annotations

from collections.abc import Callable

from ..algebra import DualTensor, DualVector
from ..cayley import (
    Breusing,
    Cayley,
    CaymParameterization,
    Euler,
    NormalRodrigues,
    Parameterization,
    SinFamily,
    lambert,
    orthographic,
)
from .axial import AxialTensor
from .dcay import dcay_axial, dcay_inv_axial
from .dexp import dexp_axial, dexp_inv_axial
from .frames import check_frame

__all__ = [
    "tangent_operator",
    "tangent_operator_inverse",
    "tangent",
    "tangent_inverse",
    "rate",
    "twist_from_rate",
    "register_tangent",
    "as_parameterization",
    "operator_functions",
]

_REGISTRY: dict[type, tuple[Callable, Callable]] = {}


def register_tangent(cls: type, operator: Callable, inverse: Callable) -> None:
    """Register the tangent operator of a Parameterization class.

    Args:
        cls: the class; instances (and subclass instances) use these functions.
        operator: ``operator(param, v) -> AxialTensor | DualTensor``, spatial, **ω** = T **v̇**.
        inverse: ``inverse(param, v) -> AxialTensor | DualTensor`` = T⁻¹.
    """
    if not isinstance(cls, type):
        raise TypeError(f"cls must be a class, got {cls!r}")
    if not callable(operator) or not callable(inverse):
        raise TypeError("operator and inverse must be callables (param, v) -> tensor")
    _REGISTRY[cls] = (operator, inverse)


def operator_functions(param) -> tuple[Callable, Callable]:
    """(operator, inverse) registered for ``param``'s class: ``f(param, v) -> AxialTensor``."""
    return _lookup(as_parameterization(param))


def _lookup(param):
    for cls in type(param).__mro__:
        if cls in _REGISTRY:
            return _REGISTRY[cls]
    raise TypeError(
        f"no tangent operator is known for {type(param).__name__} ({param!r}); register one"
        " with dualkin.kinematics.register_tangent(cls, operator, inverse)"
    )


def _require_vector(v) -> DualVector:
    if not isinstance(v, DualVector):
        raise TypeError(f"v must be a DualVector (coordinates), got {type(v).__name__}")
    return v


# --- the built-in members ------------------------------------------------------------------
def _euler(param, v):
    return dexp_axial(v)


def _euler_inv(param, v):
    return dexp_inv_axial(v)


def _caym_parts(param: CaymParameterization, v: DualVector):
    a = param.scale(v)  # checks the domain and Re a ≠ 0
    da = param.da_dY(v.squared_norm())
    return a, da, v / a


def _caym(param: CaymParameterization, v: DualVector) -> AxialTensor:
    if type(param) is Cayley:
        return dcay_axial(v, param.n)
    a, da, w = _caym_parts(param, v)
    inv_a = 1.0 / a
    J = AxialTensor(inv_a, da * 0.0, da * inv_a * inv_a * -2.0, v)
    return dcay_axial(w, param.n).rescaled(a, v) @ J


def _caym_inv(param: CaymParameterization, v: DualVector) -> AxialTensor:
    if type(param) is Cayley:
        return dcay_inv_axial(v, param.n)
    a, da, w = _caym_parts(param, v)
    Y = v.squared_norm()
    radial = a - da * Y * 2.0
    if (radial.real == 0).any():
        raise ValueError(
            f"{param.name}: the map v ↦ v/a(v·v) is singular here (a − 2a′Y = 0): the tangent"
            " operator has no inverse"
        )
    J_inv = AxialTensor(a, da * 0.0, a * da * 2.0 / radial, v)
    return J_inv @ dcay_inv_axial(w, param.n).rescaled(a, v)


register_tangent(Euler, _euler, _euler_inv)
register_tangent(CaymParameterization, _caym, _caym_inv)


# --- public API ------------------------------------------------------------------------------
_NAMED = {
    "euler": Euler,
    "orthographic": orthographic,
    "lambert": lambert,
    "breusing": Breusing,
}
_NUMBERED = {
    "cayley": Cayley,
    "normal_rodrigues": NormalRodrigues,
    "sin": SinFamily,
}


def as_parameterization(param) -> Parameterization:
    """A Parameterization from itself or from a name: ``"euler"``, ``"cayley3"``,
    ``"normal_rodrigues2"``, ``"sin3"``, ``"orthographic"``, ``"lambert"``, ``"breusing"``."""
    if isinstance(param, str):
        name = param.lower()
        if name in _NAMED:
            return _NAMED[name]()
        for prefix, cls in _NUMBERED.items():
            digits = name[len(prefix):]
            if name.startswith(prefix) and digits.isdigit() and int(digits) >= 1:
                return cls(int(digits))
        raise ValueError(
            f"unknown parameterization {param!r}: expected 'euler', 'cayley<n>',"
            " 'normal_rodrigues<n>', 'sin<n>', 'orthographic', 'lambert' or 'breusing'"
        )
    if isinstance(param, (CaymParameterization, Euler)) or isinstance(param, Parameterization):
        return param
    raise TypeError(
        f"param must be a dualkin.cayley.Parameterization or its name, got {type(param).__name__}"
    )


def tangent_operator(param, v: DualVector) -> AxialTensor:
    """The spatial tangent operator of ``param`` at ``v`` in axial form (see module docstring).

    Returns an :class:`AxialTensor` (or the DualTensor a registered third-party member gives).
    """
    param = as_parameterization(param)
    return _lookup(param)[0](param, _require_vector(v))


def tangent_operator_inverse(param, v: DualVector) -> AxialTensor:
    """T(**v**)⁻¹ of ``param`` in axial form; ``ValueError`` on the chart's singular set."""
    param = as_parameterization(param)
    return _lookup(param)[1](param, _require_vector(v))


def _tensor(T, transpose: bool) -> DualTensor:
    if isinstance(T, AxialTensor):
        T = T.tensor()
    return T.T if transpose else T


def tangent(param, v: DualVector, frame: str = "spatial") -> DualTensor:
    """T(**v**) (``frame="spatial"``: **ω** = T**v̇**) or Tᵀ (``"body"``: **ω**_B = Tᵀ**v̇**).

    Args:
        param: a :class:`~dualkin.cayley.Parameterization` member or its name.
        v: coordinates, DualVector of batch shape ``B``.
        frame: ``"spatial"`` or ``"body"``.

    Returns:
        DualTensor, batch shape ``B``. Its 6×6 block maps [v̇⁰; v̇] to the Pinocchio WORLD
        (spatial) or LOCAL (body) velocity [v; ω].
    """
    return _tensor(tangent_operator(param, v), check_frame(frame) == "body")


def tangent_inverse(param, v: DualVector, frame: str = "spatial") -> DualTensor:
    """T(**v**)⁻¹ (spatial: **v̇** = T⁻¹**ω**) or T^{−T} (body: **v̇** = T^{−T}**ω**_B)."""
    return _tensor(tangent_operator_inverse(param, v), check_frame(frame) == "body")


def apply_operator(T, x: DualVector, transpose: bool) -> DualVector:
    """T **x** or Tᵀ **x** for an AxialTensor or a DualTensor T."""
    return _apply(T, x, transpose)


def _apply(T, x: DualVector, transpose: bool) -> DualVector:
    if isinstance(T, AxialTensor):
        return T.apply_transpose(x) if transpose else T.apply(x)
    return (T.T if transpose else T) @ x


def rate(param, v: DualVector, twist: DualVector, frame: str = "spatial") -> DualVector:
    """The kinematic equation: **v̇** = T⁻¹(**v**) **ω** (spatial) or T^{−T}(**v**) **ω**_B (body).

    Eq. (83)/(85) for Euler, (87)/(90)/(91) for Cayley-n, and the chain rule through
    **w** = **v**/a for the caym family.

    Args:
        param: a Parameterization member or its name (see :func:`as_parameterization`).
        v: coordinates, DualVector of batch shape ``B``.
        twist: DualVector ω + εv (angular + ε·linear) broadcasting with ``B``, in ``frame``.
        frame: ``"spatial"`` (Pinocchio WORLD) or ``"body"`` (Pinocchio LOCAL).

    Returns:
        DualVector **v̇**, batch shape of ``v`` broadcast with ``twist``.
    """
    frame = check_frame(frame)
    if not isinstance(twist, DualVector):
        raise TypeError(f"twist must be a DualVector ω + εv, got {type(twist).__name__}")
    return _apply(tangent_operator_inverse(param, v), twist, frame == "body")


def twist_from_rate(param, v: DualVector, v_rate: DualVector, frame: str = "spatial") -> DualVector:
    """**ω** = T(**v**) **v̇** (spatial) or **ω**_B = T(**v**)ᵀ **v̇** (body), Eq. (81), (86)."""
    frame = check_frame(frame)
    if not isinstance(v_rate, DualVector):
        raise TypeError(f"v_rate must be a DualVector, got {type(v_rate).__name__}")
    return _apply(tangent_operator(param, v), v_rate, frame == "body")
