"""The joint-kind table: one entry per elementary Pinocchio joint kind, the single truth.

For every kind this module says how many entries of q and v a joint reads (:data:`NQ_NV`),
which entries of q form a unit-norm block (:func:`unit_block`), how q maps to the joint's
local motion M_j(q) (:func:`coefficients` on the constant :func:`basis`) and what its motion
subspace S(q) does to a velocity (:func:`subspace_velocity`). The numpy reference
(:mod:`dualkin.bridge.reference`) calls these functions on arrays, the compiled kernels
(:mod:`dualkin.bridge.kernels`) compile the very same functions and call them on scalars:
they are written in the arithmetic that both understand (elementwise operators, ``np.sin``,
``np.cos``, ``np.arctan2``, ``np.sqrt``, tuples; no branch on a value).

Local motion. M_j(q) = Σ_m c_m(q) E_m with constant dual quaternions E_m (rows of
:func:`basis`, components [r_w, r_x, r_y, r_z, s_w, s_x, s_y, s_z]) and coefficients c_m
(:func:`coefficients`, eight of them, zero beyond the basis). A one-dof joint is linear in
(cos θ/2, sin θ/2) (revolute, on [1, u]) or in (1, x) (prismatic, on [1, ε½u]); the
kernels evaluate the half-angle sine and cosine themselves (vectorised) and pass them in.

Conventions (docs/design.md): quaternions (w, x, y, z), Pinocchio's (x, y, z, w) only when
reading q of free-flyer and spherical joints; a pose (R, p) is r + ε½pr; twists (ω; v),
angular first (Pinocchio's ``Motion.vector`` is [v, ω]). Every kind was checked against
Pinocchio 4.1's ``data.joints[i].M``, ``.S`` and ``.v`` (tests/test_fk.py):

* ``FIXED``: no motion (an empty composite). nq = nv = 0.
* ``REVOLUTE``: RX/RY/RZ, RevoluteUnaligned and the unbounded RUBX/RUBY/RUBZ and
  RevoluteUnboundedUnaligned (nq = 2, q = (cos θ, sin θ)). Rotation by θ about u, S = (u; 0).
* ``PRISMATIC``: PX/PY/PZ, PrismaticUnaligned: translation x u, S = (0; u).
* ``HELICAL``: HX/HY/HZ, HelicalUnaligned with pitch h: the dual angle θ + εhθ, S = (u; hu).
* ``TRANSLATION``: q = (x, y, z), translation q, S = (0; I).
* ``SPHERICAL``: q = (qx, qy, qz, qw), the rotation of that quaternion, S = (I; 0).
* ``FREEFLYER``: q = (x, y, z, qx, qy, qz, qw), (R(quat), p); v = [v, ω] is the LOCAL twist.
* ``PLANAR``: q = (x, y, cos θ, sin θ), (R_z(θ), (x, y, 0)); v = (vx, vy, ω) LOCAL.
* ``SPHERICAL_ZYX``: q = (a, b, c), R = R_z(a) R_y(b) R_x(c); ω columns (R_y R_x)ᵀe_z,
  R_xᵀe_y, e_x.
* ``UNIVERSAL``: axes a₁, a₂, q = (θ₁, θ₂), R = R(a₁, θ₁) R(a₂, θ₂); ω columns
  R(a₂, θ₂)ᵀa₁ and a₂.
* ``ELLIPSOID``: radii r, q = (a, b, c), R = R_x(a) R_y(b) R_z(c), p = diag(r) R e_z (it
  depends on a, b only); ω columns (R_y R_z)ᵀe_x, R_zᵀe_y, e_z; v columns Rᵀ ∂p/∂q_k.

A composite joint is a chain of these nodes; a mimic joint (Pinocchio ≥ 3.4) is a one-dof
node that reads the mimicked joint's q and v, θ = scaling·q + offset, S = scaling·screw.

Node parameters ``prm`` (a float row, :data:`PARAMETERS`): axis u (a₁), axis a₂, pitch h,
radii r, mimic scaling and offset.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

__all__ = [
    "JointKind",
    "NQ_NV",
    "ONE_DOF",
    "PARAMETERS",
    "basis",
    "coefficients",
    "joint_angle",
    "one_dof_coefficients",
    "one_dof_subspace",
    "qmul",
    "unbounded_half_angles",
    "subspace_velocity",
    "unit_block",
]


class JointKind(IntEnum):
    """Elementary joint kinds of a :class:`~dualkin.bridge.DualModel` node (module docstring)."""

    FIXED = 0
    REVOLUTE = 1
    PRISMATIC = 2
    HELICAL = 3
    TRANSLATION = 4
    SPHERICAL = 5
    FREEFLYER = 6
    PLANAR = 7
    SPHERICAL_ZYX = 8
    UNIVERSAL = 9
    ELLIPSOID = 10


# the same codes as plain ints, so that numba sees compile-time constants
(FIXED, REVOLUTE, PRISMATIC, HELICAL, TRANSLATION, SPHERICAL, FREEFLYER, PLANAR, SPHERICAL_ZYX,
 UNIVERSAL, ELLIPSOID) = (int(k) for k in JointKind)

#: (nq, nv) of each kind (an unbounded revolute joint reads nq = 2)
NQ_NV = {
    JointKind.FIXED: (0, 0),
    JointKind.REVOLUTE: (1, 1),
    JointKind.PRISMATIC: (1, 1),
    JointKind.HELICAL: (1, 1),
    JointKind.TRANSLATION: (3, 3),
    JointKind.SPHERICAL: (4, 3),
    JointKind.FREEFLYER: (7, 6),
    JointKind.PLANAR: (4, 3),
    JointKind.SPHERICAL_ZYX: (3, 3),
    JointKind.UNIVERSAL: (2, 2),
    JointKind.ELLIPSOID: (3, 3),
}

#: a unit-norm block of q (quaternion of a free-flyer/spherical joint, (cos, sin) of an
#: unbounded revolute or planar joint) whose norm differs from 1 by more than this is
#: reported (warning or error, :meth:`DualModel.check_configuration`)
UNIT_BLOCK_TOLERANCE = 1e-10

#: kinds whose motion is one screw: their coefficients come from one angle θ
ONE_DOF = (JointKind.REVOLUTE, JointKind.PRISMATIC, JointKind.HELICAL)

#: layout of a node's parameter row
PARAMETERS = {"axis": slice(0, 3), "axis2": slice(3, 6), "pitch": 6, "radii": slice(7, 10),
              "scaling": 10, "offset": 11}
N_PARAMETERS = 12

#: how a one-dof node reads θ: bit 0 an unbounded (cos θ, sin θ) pair, bit 1 mimic
UNBOUNDED, MIMIC = 1, 2


def unit_block(kind: int, unbounded: bool):
    """(offset in the joint's q, length, label) of its unit-norm block, or None."""
    if kind in (FREEFLYER, SPHERICAL):
        return (3 if kind == FREEFLYER else 0), 4, "quaternion (qx, qy, qz, qw)"
    if kind == PLANAR:
        return 2, 2, "(cos θ, sin θ)"
    if kind == REVOLUTE and unbounded:
        return 0, 2, "(cos θ, sin θ)"
    return None


def qmul(a0, a1, a2, a3, b0, b1, b2, b3):
    """Hamilton product of quaternions given by components: a 4-tuple (w, x, y, z)."""
    return (
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    )


def _pose(r0, r1, r2, r3, p0, p1, p2):
    """The eight components of r + ε½(0, p) r."""
    s = qmul(0.0 * r0, p0, p1, p2, r0, r1, r2, r3)
    return r0, r1, r2, r3, 0.5 * s[0], 0.5 * s[1], 0.5 * s[2], 0.5 * s[3]


def _half(x):
    return np.cos(0.5 * x), np.sin(0.5 * x)


def unbounded_half_angles(c, s):
    """(cos θ/2, sin θ/2) of θ = atan2(s, c) ∈ (−π, π] from a unit pair (c, s), without atan2.

    Two stable branches, selected arithmetically (both are evaluated): c ≥ 0 from
    √((1 + c)/2), c < 0 from √((1 − c)/2); the half-angle sine takes the sign of s. The
    denominators are at least 1/√2 in the branch that is selected.
    """
    hp = np.sqrt(0.5 * (1.0 + c))
    hm = np.sqrt(0.5 * (1.0 - c))
    w = 1.0 * (c >= 0.0)
    ch = w * hp + (1.0 - w) * np.abs(s) / (2.0 * np.maximum(hm, 0.5))
    sh = w * s / (2.0 * np.maximum(hp, 0.5)) + (1.0 - w) * np.copysign(hm, s)
    return ch, sh


def joint_angle(mode, scaling, offset, q0, q1):
    """θ of a one-dof node: q₀, atan2(q₁, q₀) when unbounded, then scaling·θ + offset if mimic."""
    theta = np.arctan2(q1, q0) if mode & UNBOUNDED else q0
    return scaling * theta + offset if mode & MIMIC else theta


def basis(kind: int, prm) -> np.ndarray:
    """Constant dual quaternions E_m ``(k, 8)`` with M_j(q) = Σ_m c_m(q) E_m.

    Revolute [1, u]; prismatic [1, ε½u]; helical [1, u, εu, ε]; translation
    [1, ε½i, ε½j, ε½k]; spherical and spherical-ZYX [1, i, j, k]; planar [1, k, ε½i, ε½j];
    universal [1, a₂, a₁, a₁a₂]; free-flyer and ellipsoid the unit basis of all eight
    components; fixed [1].
    """
    E = np.eye(8)
    u = np.asarray(prm[PARAMETERS["axis"]], dtype=np.float64)

    def pure(w, dual=False):
        out = np.zeros(8)
        if dual:
            out[5:8] = w
        else:
            out[1:4] = w
        return out

    if kind == FIXED:
        return E[:1].copy()
    if kind == REVOLUTE:
        return np.stack([E[0], pure(u)])
    if kind == PRISMATIC:
        return np.stack([E[0], pure(0.5 * u, dual=True)])
    if kind == HELICAL:
        return np.stack([E[0], pure(u), pure(u, dual=True), E[4]])
    if kind == TRANSLATION:
        return np.stack([E[0], 0.5 * E[5], 0.5 * E[6], 0.5 * E[7]])
    if kind in (SPHERICAL, SPHERICAL_ZYX):
        return E[:4].copy()
    if kind == PLANAR:
        return np.stack([E[0], E[3], 0.5 * E[5], 0.5 * E[6]])
    if kind == UNIVERSAL:
        a2 = np.asarray(prm[PARAMETERS["axis2"]], dtype=np.float64)
        a1a2 = qmul(0.0, u[0], u[1], u[2], 0.0, a2[0], a2[1], a2[2])
        return np.stack([E[0], pure(a2), pure(u), np.concatenate([a1a2, np.zeros(4)])])
    if kind in (FREEFLYER, ELLIPSOID):
        return E.copy()
    raise ValueError(f"unknown joint kind {kind}")


def one_dof_coefficients(kind, ch, sh, theta, pitch):
    """The first four coefficients of a one-dof node: (cos θ/2, sin θ/2, 0, 0) revolute,
    (1, x, 0, 0) prismatic, (c, s, τc, −τs) with τ = ½hθ helical (``ch, sh``: cos, sin θ/2)."""
    if kind == PRISMATIC:
        return 1.0 + 0.0 * theta, theta, 0.0 * theta, 0.0 * theta
    if kind == HELICAL:
        tau = 0.5 * pitch * theta
        return ch, sh, tau * ch, -tau * sh
    return ch, sh, 0.0 * ch, 0.0 * ch


def one_dof_subspace(kind, prm, rate):
    """S q̇ (ω; v) of a one-dof node: k(u; 0), k(0; u), k(u; hu) with k = scaling · rate."""
    k = prm[10] * rate
    if kind == PRISMATIC:
        return 0.0 * k, 0.0 * k, 0.0 * k, k * prm[0], k * prm[1], k * prm[2]
    h = prm[6] if kind == HELICAL else 0.0
    return k * prm[0], k * prm[1], k * prm[2], h * k * prm[0], h * k * prm[1], h * k * prm[2]


def coefficients(kind, prm, ch, sh, theta, q0, q1, q2, q3, q4, q5, q6):
    """The eight coefficients c_m of M_j(q) on :func:`basis` (zero beyond the basis).

    ``ch, sh, theta``: cos θ/2, sin θ/2 and θ of a one-dof node (:func:`joint_angle`;
    unused otherwise); ``q0 … q6`` the node's entries of q (unit blocks normalised; unused
    ones are ignored). Scalars in the kernels, arrays in the numpy reference.
    """
    z = 0.0 * q0
    if kind == REVOLUTE or kind == PRISMATIC or kind == HELICAL:
        c = one_dof_coefficients(kind, ch, sh, theta, prm[6])
        return c[0], c[1], c[2], c[3], z, z, z, z
    if kind == TRANSLATION:
        return 1.0 + z, q0, q1, q2, z, z, z, z
    if kind == SPHERICAL:
        return q3, q0, q1, q2, z, z, z, z
    if kind == FREEFLYER:
        return _pose(q6, q3, q4, q5, q0, q1, q2)
    if kind == PLANAR:
        c, s = _half(np.arctan2(q3, q2))
        return c, s, q0 * c + q1 * s, q1 * c - q0 * s, z, z, z, z
    if kind == SPHERICAL_ZYX:
        ca, sa = _half(q0)
        cb, sb = _half(q1)
        cg, sg = _half(q2)
        r = qmul(ca * cb, -sa * sb, ca * sb, sa * cb, cg, sg, z, z)
        return r[0], r[1], r[2], r[3], z, z, z, z
    if kind == UNIVERSAL:
        c1, s1 = _half(q0)
        c2, s2 = _half(q1)
        return c1 * c2, c1 * s2, s1 * c2, s1 * s2, z, z, z, z
    if kind == ELLIPSOID:
        ca, sa = _half(q0)
        cb, sb = _half(q1)
        cg, sg = _half(q2)
        r = qmul(ca * cb, sa * cb, ca * sb, sa * sb, cg, z, z, sg)
        cos_b = np.cos(q1)
        return _pose(r[0], r[1], r[2], r[3], prm[7] * np.sin(q1), -prm[8] * np.sin(q0) * cos_b,
                     prm[9] * np.cos(q0) * cos_b)
    return 1.0 + z, z, z, z, z, z, z, z  # FIXED


def subspace_velocity(kind, prm, rate, q0, q1, q2, v0, v1, v2, v3, v4, v5):
    """S(q) q̇ of a node in its own frame: the six components (ω; v), angular first.

    ``rate``: q̇ of a one-dof node (the mimicked joint's for a mimic node, which the
    scaling in ``prm`` multiplies); ``q0 … q2`` its first entries of q; ``v0 … v5`` its
    entries of v in Pinocchio's order. A Jacobian column is this with one unit entry.
    """
    z = 0.0 * v0
    if kind == REVOLUTE or kind == PRISMATIC or kind == HELICAL:
        return one_dof_subspace(kind, prm, rate)
    if kind == TRANSLATION:
        return z, z, z, v0, v1, v2
    if kind == SPHERICAL:
        return v0, v1, v2, z, z, z
    if kind == FREEFLYER:
        return v3, v4, v5, v0, v1, v2
    if kind == PLANAR:
        return z, z, v2, v0, v1, z
    if kind == SPHERICAL_ZYX:
        cb, sb, cg, sg = np.cos(q1), np.sin(q1), np.cos(q2), np.sin(q2)
        return -sb * v0 + v2, cb * sg * v0 + cg * v1, cb * cg * v0 - sg * v1, z, z, z
    if kind == UNIVERSAL:
        # R(a₂, θ₂)ᵀ a₁ = c a₁ − s (a₂ × a₁) + (1 − c)(a₂·a₁) a₂
        c, s = np.cos(q1), np.sin(q1)
        a, b = prm[0:3], prm[3:6]
        d = (1.0 - c) * (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
        w0 = c * a[0] - s * (b[1] * a[2] - b[2] * a[1]) + d * b[0]
        w1 = c * a[1] - s * (b[2] * a[0] - b[0] * a[2]) + d * b[1]
        w2 = c * a[2] - s * (b[0] * a[1] - b[1] * a[0]) + d * b[2]
        return w0 * v0 + b[0] * v1, w1 * v0 + b[1] * v1, w2 * v0 + b[2] * v1, z, z, z
    if kind == ELLIPSOID:
        ca, sa, cb, sb = np.cos(q0), np.sin(q0), np.cos(q1), np.sin(q1)
        cg, sg = np.cos(q2), np.sin(q2)
        w0 = cb * cg * v0 + sg * v1
        w1 = -cb * sg * v0 + cg * v1
        w2 = sb * v0 + v2
        # ṗ = diag(r)(∂p/∂a a' + ∂p/∂b b'), in the joint frame: Rᵀ ṗ
        d0 = prm[7] * cb * v1
        d1 = prm[8] * (-ca * cb * v0 + sa * sb * v1)
        d2 = prm[9] * (-sa * cb * v0 - ca * sb * v1)
        # R = R_x(a) R_y(b) R_z(c); rows of Rᵀ are the columns of R
        R00, R01, R02 = cb * cg, -cb * sg, sb
        R10, R11, R12 = ca * sg + sa * sb * cg, ca * cg - sa * sb * sg, -sa * cb
        R20, R21, R22 = sa * sg - ca * sb * cg, sa * cg + ca * sb * sg, ca * cb
        return (w0, w1, w2, R00 * d0 + R10 * d1 + R20 * d2, R01 * d0 + R11 * d1 + R21 * d2,
                R02 * d0 + R12 * d1 + R22 * d2)
    return z, z, z, z, z, z  # FIXED
