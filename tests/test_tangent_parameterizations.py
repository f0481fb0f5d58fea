"""Tangent operators of every Parameterization member and the kinematic rates (Eq. 81–91).

Truth: Richardson differences of each member's own forward map ``to_dual_quaternion`` (the
Cayley engineer's code, independent of the tangent operators), Pinocchio velocities, and
exact identities (T·T⁻¹ = I, body = transpose = Δ(q̂)ᵀ·spatial, rate ∘ twist = id).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import BATCH_SHAPES
from hypothesis import given, settings
from hypothesis import strategies as st
from test_kinematics_support import dv, fd_jacobian
from tolerances import FINITE_DIFFERENCE, TANGENT_IDENTITY

from dualkin import DualNumber, DualTensor, DualVector
from dualkin.algebra import functions as F
from dualkin.cayley import (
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
from dualkin.kinematics import (
    AxialTensor,
    as_parameterization,
    rate,
    register_tangent,
    tangent,
    tangent_inverse,
    twist_from_rate,
)
from dualkin.kinematics.dcay import chart_margin_from_phi, dcay_inv_apply, dcay_inv_axial
from dualkin.quaternion import dual_tensor_from_dual_quaternion

seeds = st.integers(0, 2**32 - 1)


def _user_scale():
    """A user-defined caym member: a(Y) = 1 + Y/4 (n = 3), with its exact derivative."""

    def a(Y):
        return 1.0 + Y * 0.25

    def da(Y):
        return Y * 0.0 + 0.25

    return CaymParameterization(3, a, da, "user_scale")


MEMBERS = [*standard_parameterizations(6), NormalRodrigues(5), SinFamily(4), _user_scale()]
IDS = [repr(m) for m in MEMBERS]


def coordinates(rng, member, shape, pure_translations=True):
    """Coordinates in the member's principal domain with margin ≥ 0.6 rad, some shadows."""
    from dualkin import DualQuaternion

    shape = tuple(shape)
    theta = rng.uniform(0.0, np.pi, size=shape)
    axis = rng.normal(size=shape + (3,))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    if pure_translations:
        theta = np.where(rng.uniform(size=shape) < 0.2, 0.0, theta)
    q = DualQuaternion.from_euler_vector(dv(theta[..., None] * axis, rng.normal(size=shape + (3,))))
    branch = 0
    if member.n_branches > 1 and rng.uniform() < 0.5:
        branch = "auto"
    v = member.from_dual_quaternion(q, branch)
    margin = np.asarray(member.singularity_margin(v))
    keep = margin >= 0.6
    if not keep.all():  # replace the few near-singular samples by the identity's coordinates
        v0 = member.from_dual_quaternion(DualQuaternion.identity(shape), 0)
        m = keep[..., None]
        v = DualVector._new(np.where(m, v.real, v0.real), np.where(m, v.dual, v0.dual))
    return v


def _identity_error(T: DualTensor) -> float:
    return float(max(np.abs(T.real - np.eye(3)).max(initial=0), np.abs(T.dual).max(initial=0)))


@pytest.mark.parametrize("member", MEMBERS, ids=IDS)
@pytest.mark.parametrize("frame", ["spatial", "body"])
def test_tangent_equals_finite_differences_of_the_member(member, frame, rng):
    """Each member's T (or Tᵀ) is the derivative of v ↦ twist of to_dual_quaternion(v)."""
    worst = 0.0
    v_all = coordinates(rng, member, (4,))
    for k in range(4):
        v = v_all[k]
        J = fd_jacobian(member.to_dual_quaternion, v, h=1e-3, frame=frame)
        T = tangent(member, v, frame).block_matrix()
        worst = max(worst, np.max(np.abs(T - J)) / max(1.0, np.max(np.abs(J))))
    assert worst <= FINITE_DIFFERENCE


@pytest.mark.parametrize("member", MEMBERS, ids=IDS)
def test_tangent_times_inverse_and_body_relation(member, rng):
    for shape in (*BATCH_SHAPES, (40,)):
        v = coordinates(rng, member, shape)
        T, Ti = tangent(member, v), tangent_inverse(member, v)
        assert T.batch_shape == shape
        assert _identity_error(T @ Ti) <= TANGENT_IDENTITY
        Tb, Tbi = tangent(member, v, "body"), tangent_inverse(member, v, "body")
        assert _identity_error(Tb @ Tbi) <= TANGENT_IDENTITY
        # ω_B = Rᵀω for every rate: the body operator is Δ(q̂)ᵀ times the spatial one
        R = dual_tensor_from_dual_quaternion(member.to_dual_quaternion(v))
        spatial_rotated = R.T @ T
        scale = max(1.0, float(np.abs(T.dual).max(initial=0)))
        assert np.abs(Tb.real - spatial_rotated.real).max(initial=0) <= TANGENT_IDENTITY * scale
        assert np.abs(Tb.dual - spatial_rotated.dual).max(initial=0) <= TANGENT_IDENTITY * scale


@pytest.mark.parametrize("shape", BATCH_SHAPES)
@settings(max_examples=20)
@given(seed=seeds, k=st.integers(0, len(MEMBERS) - 1))
def test_tangent_inverse_identity_hypothesis(shape, seed, k):
    member = MEMBERS[k]
    v = coordinates(np.random.default_rng(seed), member, shape)
    assert _identity_error(tangent(member, v) @ tangent_inverse(member, v)) <= TANGENT_IDENTITY


@pytest.mark.parametrize("member", MEMBERS, ids=IDS)
@pytest.mark.parametrize("frame", ["spatial", "body"])
def test_rate_inverts_twist_from_rate(member, frame, rng):
    v = coordinates(rng, member, (5,))
    vdot = dv(rng.normal(size=(5, 3)), rng.normal(size=(5, 3)))
    w = twist_from_rate(member, v, vdot, frame)
    back = rate(member, v, w, frame)
    assert np.abs(back.real - vdot.real).max() <= TANGENT_IDENTITY * 10
    assert np.abs(back.dual - vdot.dual).max() <= TANGENT_IDENTITY * 10
    # and the rate is the tensor form applied
    Ti = tangent_inverse(member, v, frame)
    ref = Ti @ w
    assert np.abs(back.real - ref.real).max() <= TANGENT_IDENTITY
    assert np.abs(back.dual - ref.dual).max() <= TANGENT_IDENTITY * 10


@pytest.mark.parametrize("n", range(1, 9))
def test_fused_cayley_kernel_and_margin_agree_with_the_operator(n, rng):
    v = dv(rng.normal(size=(20, 3)) * 0.3, rng.normal(size=(20, 3)))
    w = dv(rng.normal(size=(20, 3)), rng.normal(size=(20, 3)))
    for frame in ("spatial", "body"):
        A = dcay_inv_axial(v, n)
        ref = A.apply(w) if frame == "spatial" else A.apply_transpose(w)
        out = dcay_inv_apply(v, n, w, frame)
        scale = max(1.0, np.abs(ref.dual).max())
        assert np.abs(out.real - ref.real).max() <= TANGENT_IDENTITY
        assert np.abs(out.dual - ref.dual).max() <= TANGENT_IDENTITY * scale
    phi = np.arctan(np.linalg.norm(v.real, axis=-1))
    np.testing.assert_allclose(chart_margin_from_phi(phi, n), Cayley(n).singularity_margin(v))


def test_caym_shadow_coordinates_have_the_same_twists(rng):
    """Shadows of one pose: T(v_k) v̇_k is the twist of the path on every branch."""
    from dualkin import DualQuaternion

    q = DualQuaternion.from_euler_vector(dv([0.9, -0.4, 1.2], [0.3, 1.0, -0.5]))
    for member in (Cayley(4), lambert(), NormalRodrigues(3), SinFamily(3)):
        for k in range(member.n_branches):
            try:
                v = member.from_dual_quaternion(q, k)
            except ValueError:
                continue
            if member.singularity_margin(v) < 0.3:
                continue
            J = fd_jacobian(member.to_dual_quaternion, v, h=1e-3)
            T = tangent(member, v).block_matrix()
            assert np.max(np.abs(T - J)) / max(1.0, np.max(np.abs(J))) <= FINITE_DIFFERENCE


def test_names_and_registry():
    assert isinstance(as_parameterization("cayley4"), Cayley) and as_parameterization("cayley4").n == 4
    assert isinstance(as_parameterization("euler"), Euler)
    assert as_parameterization("lambert").name == "lambert"
    assert as_parameterization("orthographic").name == orthographic().name
    assert isinstance(as_parameterization("breusing"), Breusing)
    assert as_parameterization("normal_rodrigues3").n == 3 and as_parameterization("sin2").n == 2
    for bad in ("cayley0", "cayley", "quaternionic", "sin-1"):
        with pytest.raises(ValueError, match="unknown parameterization"):
            as_parameterization(bad)
    with pytest.raises(TypeError, match="Parameterization"):
        as_parameterization(3)

    class Scaled:
        """A third-party chart: v = 2 α (half-speed exponential coordinates)."""

        name = "scaled_euler"
        n_branches = 1

        def to_dual_quaternion(self, v):
            return Euler().to_dual_quaternion(v * 0.5)

        def to_dual_tensor(self, v):
            return Euler().to_dual_tensor(v * 0.5)

        def from_dual_quaternion(self, q, branch=0):
            return Euler().from_dual_quaternion(q) * 2.0

        def from_dual_tensor(self, R, branch=0):
            return Euler().from_dual_tensor(R) * 2.0

        def singularity_margin(self, v):
            return Euler().singularity_margin(v * 0.5)

        def best_branch(self, q):
            return Euler().best_branch(q)

    v = dv([0.4, 0.2, -0.1], [1.0, 0.0, 0.5])
    with pytest.raises(TypeError, match="no tangent operator is known"):
        tangent(Scaled(), v)

    def op(param, v):
        from dualkin.kinematics.dexp import dexp_axial

        A = dexp_axial(v * 0.5)
        return AxialTensor(A.a * 0.5, A.b * 0.25, A.c * 0.125, v)

    def op_inv(param, v):
        return op(param, v).inverse()

    register_tangent(Scaled, op, op_inv)
    J = fd_jacobian(Scaled().to_dual_quaternion, v, h=1e-3)
    assert np.max(np.abs(tangent(Scaled(), v).block_matrix() - J)) <= FINITE_DIFFERENCE
    assert _identity_error(tangent(Scaled(), v) @ tangent_inverse(Scaled(), v)) <= TANGENT_IDENTITY
    with pytest.raises(TypeError, match="must be a class"):
        register_tangent(Scaled(), op, op_inv)


def test_axial_tensor_algebra(rng):
    """AxialTensor: tensor(), transpose, inverse, product and rescaling against DualTensor."""
    v = dv(rng.normal(size=(6, 3)), rng.normal(size=(6, 3)))
    mk = lambda: DualNumber(rng.normal(size=6), rng.normal(size=6))  # noqa: E731
    A, B = AxialTensor(mk(), mk(), mk(), v), AxialTensor(mk(), mk(), mk(), v)
    x = dv(rng.normal(size=(6, 3)), rng.normal(size=(6, 3)))
    close = lambda P, Q: max(np.abs(P.real - Q.real).max(), np.abs(P.dual - Q.dual).max())  # noqa: E731
    assert close(A.apply(x), A.tensor() @ x) <= 1e-12
    assert close(A.apply_transpose(x), A.tensor().T @ x) <= 1e-12
    assert close((A @ B).tensor(), A.tensor() @ B.tensor()) <= 1e-12
    assert close(A.tensor() @ A.inverse().tensor(), DualTensor.identity((6,))) <= 1e-10
    s = F.exp(DualNumber(rng.normal(size=6), rng.normal(size=6)))
    w = v / s
    Aw = AxialTensor(A.a, A.b, A.c, w)
    assert close(Aw.rescaled(s, v).tensor(), Aw.tensor()) <= 1e-12


def test_bad_input():
    v = dv([0.1, 0.2, 0.3], [0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="frame must be 'spatial' or 'body'"):
        tangent("cayley2", v, "world")
    with pytest.raises(TypeError, match="twist must be a DualVector"):
        rate("cayley2", v, np.zeros(6))
    with pytest.raises(TypeError, match="v must be a DualVector"):
        tangent("euler", np.zeros(3))
    with pytest.raises(ValueError, match="outside the domain"):
        tangent(orthographic(), dv([1.5, 0.0, 0.0], [0.0, 0.0, 0.0]))
