"""Batched random configurations and velocities for any ``pin.Model``.

A configuration vector ``q`` (shape ``(nq,)``) is split into the joints' blocks
``q[idx_q : idx_q + nq]``; each block has one of these coordinate kinds:

===============  =============================================================
kind             joints (``JointModel.shortname()`` without ``JointModel``)
===============  =============================================================
angle            RX RY RZ RevoluteUnaligned HX HY HZ HelicalUnaligned,
                 the 3 of SphericalZYX and Ellipsoid, the 2 of Universal
linear           PX PY PZ PrismaticUnaligned, the 3 of Translation, the first
                 2 of Planar and the first 3 of FreeFlyer
circle           the (cos θ, sin θ) pair of RUBX RUBY RUBZ
                 RevoluteUnboundedUnaligned and the last 2 of Planar
quaternion       the last 4 of FreeFlyer and all 4 of Spherical, in Pinocchio's
                 ``(x, y, z, w)`` order
(none)           Mimic (nq = 0: it reads the coordinates of the joint it mimics)
===============  =============================================================

Composite joints are split into their sub-joints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

#: Half-width of the sampling range of an unbounded angle coordinate (rad).
UNBOUNDED_ANGLE = np.pi
#: Half-width of the sampling range of an unbounded linear coordinate (m).
UNBOUNDED_LINEAR = 1.0
#: A limit whose magnitude reaches this is treated as "no limit". Pinocchio's default
#: limits (``Model.addJoint`` without bounds) are ±DBL_MAX, the URDF parser's ±inf.
UNBOUNDED_THRESHOLD = 1e300
#: Fraction of the limit range added on each side when ``outside_limits=True``.
OUTSIDE_MARGIN = 0.5

_ANGLE1 = frozenset({"RX", "RY", "RZ", "RevoluteUnaligned", "HX", "HY", "HZ", "HelicalUnaligned"})
_LINEAR1 = frozenset({"PX", "PY", "PZ", "PrismaticUnaligned"})
_CIRCLE = frozenset({"RUBX", "RUBY", "RUBZ", "RevoluteUnboundedUnaligned"})

#: Coordinate kinds of each joint type's q block, in order.
JOINT_LAYOUTS: dict[str, tuple[str, ...]] = {
    **{name: ("angle",) for name in _ANGLE1},
    **{name: ("linear",) for name in _LINEAR1},
    **{name: ("circle",) for name in _CIRCLE},
    "SphericalZYX": ("angle",) * 3,
    "Ellipsoid": ("angle",) * 3,
    "Universal": ("angle",) * 2,
    "Translation": ("linear",) * 3,
    "Planar": ("linear", "linear", "circle"),
    "FreeFlyer": ("linear", "linear", "linear", "quaternion"),
    "Spherical": ("quaternion",),
    "Mimic": (),
}
_WIDTH = {"angle": 1, "linear": 1, "circle": 2, "quaternion": 4}


@dataclass(frozen=True)
class ConfigurationLayout:
    """Where each coordinate kind lives in ``q`` (index arrays into ``q``).

    ``angle`` and ``linear``: shape ``(k,)``; ``circle``: ``(k, 2)`` as (cos, sin);
    ``quaternion``: ``(k, 4)`` as (x, y, z, w).
    """

    angle: np.ndarray
    linear: np.ndarray
    circle: np.ndarray
    quaternion: np.ndarray


def _short(joint) -> str:
    name = joint.shortname()
    return name[len("JointModel") :] if name.startswith("JointModel") else name


def _collect(joint, out: dict[str, list[list[int]]]) -> None:
    kind = _short(joint)
    if kind == "Composite":
        for sub in joint.extract().joints:  # sub-joints carry absolute idx_q
            _collect(sub, out)
        return
    try:
        layout = JOINT_LAYOUTS[kind]
    except KeyError:
        raise NotImplementedError(
            f"random_configurations: joint type {joint.shortname()!r} is not supported; "
            f"known types: {sorted(JOINT_LAYOUTS)} and Composite"
        ) from None
    i = joint.idx_q
    for part in layout:
        width = _WIDTH[part]
        out[part].append(list(range(i, i + width)))
        i += width
    if i - joint.idx_q != joint.nq:
        raise AssertionError(f"layout of {joint.shortname()} covers {i - joint.idx_q} != nq")


def configuration_layout(model: pin.Model) -> ConfigurationLayout:
    """Split ``model``'s configuration vector into coordinate kinds (see module doc)."""
    out: dict[str, list[list[int]]] = {"angle": [], "linear": [], "circle": [], "quaternion": []}
    for joint in model.joints[1:]:  # joints[0] is the universe (a placeholder)
        _collect(joint, out)
    return ConfigurationLayout(
        angle=np.array([c[0] for c in out["angle"]], dtype=np.intp),
        linear=np.array([c[0] for c in out["linear"]], dtype=np.intp),
        circle=np.array(out["circle"], dtype=np.intp).reshape(-1, 2),
        quaternion=np.array(out["quaternion"], dtype=np.intp).reshape(-1, 4),
    )


def _check(model, n, rng) -> np.random.Generator:
    if not isinstance(model, pin.Model):
        raise TypeError(f"model must be a pinocchio.Model, got {type(model).__name__}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n must be a non-negative int, got {n!r}")
    if isinstance(rng, np.random.Generator):
        return rng
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        return np.random.default_rng(int(rng))
    raise TypeError(f"rng must be a numpy.random.Generator or an int seed, got {rng!r}")


def _scalar_bounds(model, index, half_width, outside_limits):
    lower = np.asarray(model.lowerPositionLimit, dtype=np.float64)[index]
    upper = np.asarray(model.upperPositionLimit, dtype=np.float64)[index]
    bounded = (np.abs(lower) < UNBOUNDED_THRESHOLD) & (np.abs(upper) < UNBOUNDED_THRESHOLD)
    bounded &= np.isfinite(lower) & np.isfinite(upper)
    if np.any(bounded & (upper < lower)):
        bad = index[bounded & (upper < lower)]
        raise ValueError(f"model has lowerPositionLimit > upperPositionLimit at q indices {bad}")
    lo = np.where(bounded, lower, -half_width)
    hi = np.where(bounded, upper, half_width)
    if outside_limits:
        margin = np.where(bounded, OUTSIDE_MARGIN * (hi - lo), 0.0)
        lo, hi = lo - margin, hi + margin
    return lo, hi


def random_configurations(
    model: pin.Model,
    n: int,
    *,
    rng: np.random.Generator | int,
    outside_limits: bool = False,
) -> np.ndarray:
    """Draw ``n`` random configurations of ``model``: an ``(n, model.nq)`` float64 array.

    Per coordinate kind (see the module docstring):

    * angle / linear: uniform in ``[lowerPositionLimit, upperPositionLimit]`` where both
      limits are finite (magnitude below ``UNBOUNDED_THRESHOLD``; Pinocchio uses ±inf or
      ±DBL_MAX for "no limit"), otherwise uniform in ±π rad (angle) or ±1 m (linear);
    * circle: θ uniform in [-π, π), stored as (cos θ, sin θ) (the ±1.01 limits Pinocchio
      puts on these pairs are not joint limits and are ignored);
    * quaternion: uniform on the unit 3-sphere (normalised Gaussian 4-vector);
    * Mimic joints have no coordinates of their own.

    ``outside_limits=True`` widens every *bounded* angle/linear range by
    ``OUTSIDE_MARGIN`` (50 %) of its width on each side, so about half the samples of a
    bounded coordinate fall outside its limits; unbounded coordinates, circles and
    quaternions are sampled as above. This is ``pin.randomConfiguration`` batched in numpy
    (not bit-identical to it). ``rng`` is a ``numpy.random.Generator`` or an int seed.
    """
    gen = _check(model, n, rng)
    layout = configuration_layout(model)
    q = np.zeros((n, model.nq), dtype=np.float64)
    for index, half_width in ((layout.angle, UNBOUNDED_ANGLE), (layout.linear, UNBOUNDED_LINEAR)):
        if index.size:
            lo, hi = _scalar_bounds(model, index, half_width, outside_limits)
            q[:, index] = lo + (hi - lo) * gen.random((n, index.size))
    if layout.circle.size:
        theta = gen.uniform(-np.pi, np.pi, size=(n, layout.circle.shape[0]))
        q[:, layout.circle[:, 0]] = np.cos(theta)
        q[:, layout.circle[:, 1]] = np.sin(theta)
    if layout.quaternion.size:
        k = layout.quaternion.shape[0]
        x = gen.standard_normal((n, k, 4))
        norm = np.linalg.norm(x, axis=-1, keepdims=True)
        # A zero Gaussian 4-vector has probability 0; guard anyway.
        x = np.where(norm > 1e-12, x / np.maximum(norm, 1e-12), np.array([0.0, 0.0, 0.0, 1.0]))
        q[:, layout.quaternion.reshape(-1)] = x.reshape(n, 4 * k)
    return q


def random_velocities(model: pin.Model, n: int, *, rng: np.random.Generator | int) -> np.ndarray:
    """Draw ``n`` joint velocities of ``model``: an ``(n, model.nv)`` standard-normal array."""
    gen = _check(model, n, rng)
    return gen.standard_normal((n, model.nv))


def named_configuration(model: pin.Model, name: str = "reference") -> np.ndarray:
    """``"neutral"`` (``pin.neutral``) or ``"reference"`` (the model's first reference
    configuration, else neutral) as an (nq,) array."""
    if name not in ("neutral", "reference"):
        raise ValueError(f"configuration name must be 'neutral' or 'reference', got {name!r}")
    refs = list(model.referenceConfigurations) if name == "reference" else []
    return np.array(refs[0].data()) if refs else np.array(pin.neutral(model))
