"""Generic Parameterization tests (every member × batch shapes), the closed forms of the
paper (§7, Eq. 92–123) against the general evaluation, the n → ∞ limit, and the caym family
with a user-defined scale function.

Truths: the paper's closed forms typed literally (corrected where docs/errata.md says so),
repeated dual-quaternion products, Δ(q̂) (Eq. 24), natural invariants, exp(½**v**) and
exp(ṽ) of the foundation, and finite differences for da/dY.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import richardson_derivative
from tolerances import CAYLEY_CLOSED_FORM, CAYLEY_COORDINATE, CAYLEY_MEMBER_POSE, CAYLEY_POSE

import dualkin.cayley as dc
from dualkin.algebra import DualNumber, DualTensor, DualVector
from dualkin.algebra import functions as F
from dualkin.quaternion import DualQuaternion, natural_invariants

PARAMS = dc.standard_parameterizations(5)
IDS = [p.name for p in PARAMS]


def random_pose(rng, shape, scale=2.0):
    shape = tuple(shape)
    r = rng.normal(size=shape + (4,))
    r /= np.linalg.norm(r, axis=-1, keepdims=True)
    return DualQuaternion.from_rotation_translation(r, scale * rng.normal(size=shape + (3,)))


def pose_errors(a: DualQuaternion, b: DualQuaternion) -> np.ndarray:
    s = np.where(np.einsum("...i,...i->...", a.real, b.real) < 0, -1.0, 1.0)[..., None]
    dr = np.abs(a.real - s * b.real).max(-1)
    dd = np.abs(a.dual - s * b.dual).max(-1) / np.maximum(1.0, np.abs(b.dual).max(-1))
    return np.maximum(dr, dd)


def rel_errors(v: DualVector, ref: DualVector) -> np.ndarray:
    num = np.maximum(np.abs(v.real - ref.real).max(-1), np.abs(v.dual - ref.dual).max(-1))
    den = np.maximum(np.abs(ref.real).max(-1), np.abs(ref.dual).max(-1))
    return num / np.where(den > 0, den, 1.0)


def kappa(p, v: DualVector) -> np.ndarray:
    return np.maximum(1.0, 1.0 / np.maximum(p.singularity_margin(v), 1e-300))


def shell_of_branch(n: int, k: int) -> int:
    return 2 * k if 2 * k <= n - 1 else 2 * (n - 1 - k) + 1


def sample_domain(p, k: int, shape, rng) -> DualVector:
    """Coordinates strictly inside branch k's domain (2% away from its boundaries)."""
    shape = tuple(shape)
    d = rng.normal(size=shape + (3,))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    dual = rng.normal(size=shape + (3,))
    if isinstance(p, dc.Euler):
        x = rng.uniform(0.02, np.pi - 0.02, size=shape)
        return DualVector(x[..., None] * d, dual)
    n = p.n
    j = shell_of_branch(n, k)
    width = np.pi / (2 * n)
    phi = (j + rng.uniform(0.02, 0.98, size=shape)) * width
    w = DualVector(np.tan(phi)[..., None] * d, dual)
    return p.from_cayley(w)


# --- the generic harness -----------------------------------------------------------------------
@pytest.mark.parametrize("p", PARAMS, ids=IDS)
def test_protocol_members_and_attributes(p):
    assert isinstance(p, dc.Parameterization)
    assert isinstance(p.name, str) and p.name
    assert isinstance(p.n_branches, int) and p.n_branches >= 1
    if isinstance(p, dc.CaymParameterization):
        assert p.n_branches == p.n
        Y = DualNumber(np.array([0.0, 0.1, 0.3]), np.array([1.0, 0.5, -2.0]))
        for y0 in (0.05, 0.2, 0.5):
            fd = richardson_derivative(lambda t, y0=y0: p.a(DualNumber(np.array(y0 + t))).real, 0.0,
                                       1e-3)
            assert abs(p.da_dY(DualNumber(np.array(y0))).real - fd) < 1e-9
        # the dual part of a(Y) is da/dY · Y⁰ (a is a dual function)
        assert np.allclose(p.a(Y).dual, p.da_dY(DualNumber(Y.real)).real * Y.dual, atol=1e-14)


@pytest.mark.parametrize("p", PARAMS, ids=IDS)
def test_forward_gives_unit_quaternion_and_its_tensor(p, rng, batch_shape):
    v = sample_domain(p, 0, batch_shape, rng)
    q = p.to_dual_quaternion(v)
    R = p.to_dual_tensor(v)
    assert q.batch_shape == tuple(batch_shape) and R.batch_shape == tuple(batch_shape)
    assert np.all(q.is_unit(1e-13))
    assert np.all(R.is_orthogonal(1e-12))
    D = q.tensor()
    assert np.max(np.abs(R.real - D.real)) < 1e-13
    assert np.max(np.abs(R.dual - D.dual)) < 1e-12


@pytest.mark.parametrize("p", PARAMS, ids=IDS)
def test_inverse_after_forward_is_identity_on_each_branch(p, rng, batch_shape):
    for k in range(p.n_branches):
        v = sample_domain(p, k, batch_shape, rng)
        assert np.all(p.branch_of(v) == k)
        q, R = p.to_dual_quaternion(v), p.to_dual_tensor(v)
        kap = kappa(p, v)
        for back in (p.from_dual_quaternion(q, k), p.from_dual_tensor(R, k),
                     p.from_dual_quaternion(-q, k)):
            assert back.batch_shape == tuple(batch_shape)
            assert np.max(rel_errors(back, v) / kap) < CAYLEY_COORDINATE


@pytest.mark.parametrize("p", PARAMS, ids=IDS)
def test_forward_after_inverse_is_the_pose_for_every_branch(p, rng, batch_shape):
    q = random_pose(rng, batch_shape)
    R = q.tensor()
    for k in range(p.n_branches):
        v = p.from_dual_quaternion(q, k)
        assert v.batch_shape == tuple(batch_shape) and np.all(v.is_finite())
        if not isinstance(p, dc.Euler):
            assert np.all(p.branch_of(v) == k)
        err = pose_errors(p.to_dual_quaternion(v), q) / kappa(p, v)
        assert np.max(err) < (CAYLEY_POSE if p.name.startswith("cayley") else CAYLEY_MEMBER_POSE)
        assert np.max(rel_errors(p.from_dual_tensor(R, k), v) / kappa(p, v)) < 1e-9
        T = p.to_dual_tensor(v)
        assert np.max(np.abs(T.real - R.real)) < 1e-11 * np.max(kappa(p, v))


@pytest.mark.parametrize("p", PARAMS, ids=IDS)
def test_auto_branch_margin_and_best_branch(p, rng, batch_shape):
    q = random_pose(rng, batch_shape)
    best = p.best_branch(q)
    assert best.shape == tuple(batch_shape) and best.dtype.kind == "i"
    v = p.from_dual_quaternion(q, "auto")
    assert np.all(v.is_finite())
    m = p.singularity_margin(v)
    assert m.shape == tuple(batch_shape)
    for k in range(p.n_branches):
        mk = p.singularity_margin(p.from_dual_quaternion(q, k))
        assert np.all(mk <= m + 1e-9)  # auto has the largest margin (comparable across branches)
    assert np.all(m > 0)
    if p.n_branches > 1 and p.name.startswith("cayley"):
        assert np.all(np.linalg.norm(v.real, axis=-1) <= np.tan(np.pi / (2 * p.n)) + 1e-15)


def test_margins_are_comparable_across_members(rng):
    """The principal chart of every member measures 2π − α (π − α for order-1 charts)."""
    u = np.array([0.0, 0.6, 0.8])
    for alpha in (0.3, 1.7, 3.0):
        q = DualQuaternion.from_rotation_translation(
            np.concatenate([[np.cos(alpha / 2)], np.sin(alpha / 2) * u]), [0.3, 0.2, 0.1])
        for p in PARAMS:
            order_one = isinstance(p, dc.CaymParameterization) and p.n == 1
            expected = np.pi - alpha if order_one else 2 * np.pi - alpha
            assert abs(p.singularity_margin(p.from_dual_quaternion(q)) - expected) < 1e-12


def test_branch_and_domain_errors():
    v = DualVector(np.array([0.2, 0.0, 0.0]))
    q = DualQuaternion.identity()
    with pytest.raises(ValueError, match="one branch"):
        dc.Euler().from_dual_quaternion(q, 1)
    with pytest.raises(TypeError, match="branch"):
        dc.Euler().from_dual_tensor(q.tensor(), "x")
    with pytest.raises(ValueError, match="in 0 … 1"):
        dc.lambert().from_dual_quaternion(q, 2)
    with pytest.raises(ValueError, match="outside the domain"):
        dc.orthographic().to_dual_quaternion(DualVector(np.array([1.0, 0, 0])))
    with pytest.raises(ValueError, match="outside the domain"):
        dc.SinFamily(3).to_dual_tensor(DualVector(np.array([0.0, 2.0, 0])))
    assert dc.orthographic().singularity_margin(DualVector(np.array([1.0, 0, 0]))) == 0.0
    with pytest.raises(ValueError, match="integer ≥ 1"):
        dc.Cayley(0)
    with pytest.raises(TypeError, match="DualVector"):
        dc.Breusing().to_dual_quaternion(np.zeros(3))
    assert np.all(dc.Euler().to_dual_quaternion(v).is_unit())


# --- §9 closed forms, n = 1 … 5 (Eq. 95–123) --------------------------------------------------
def closed_forms(v: DualVector):
    """(q̂, **R**) for n = 1 … 5 typed from Eq. (95)/(96), (102)/(103), (109)/(110), (116)/(117),
    (122)/(123) (all correct as printed)."""
    Y = v.squared_norm()
    N = 1.0 + Y
    V = ~v
    V2 = V @ V
    I = DualTensor.identity(v.batch_shape)
    rN = F.sqrt(N)

    def quat(s, c):
        return DualQuaternion.from_parts(s, v * c)

    out = {
        1: (quat(1.0 / rN, 1.0 / rN), I + (V + V2) * (2.0 / N)),
        2: (quat((1.0 - Y) / N, 2.0 / N), I + (V * (1.0 - Y) + V2 * 2.0) * (4.0 / N**2)),
    }
    p3, q3 = 1.0 - 3.0 * Y, 3.0 - Y
    out[3] = (quat(p3 / rN**3, q3 / rN**3), I + (V * p3 + V2 * q3) * (2.0 * q3 / N**3))
    p4, q4 = 1.0 - 6.0 * Y + Y * Y, 4.0 * (1.0 - Y)
    out[4] = (quat(p4 / N**2, q4 / N**2),
              I + (V * p4 + V2 * (4.0 * (1.0 - Y))) * (8.0 * (1.0 - Y) / N**4))
    p5, q5 = 1.0 - 10.0 * Y + 5.0 * Y * Y, 5.0 - 10.0 * Y + Y * Y
    out[5] = (quat(p5 / rN**5, q5 / rN**5), I + (V * p5 + V2 * q5) * (2.0 * q5 / N**5))
    return out


def test_closed_forms_n1_to_5_equal_the_general_formula(rng):
    v = DualVector(rng.normal(size=(200, 3)) * 0.9, rng.normal(size=(200, 3)))
    v = DualVector.concatenate([v, DualVector(np.zeros((3, 3)), rng.normal(size=(3, 3)))])
    for n, (q_ref, R_ref) in closed_forms(v).items():
        q, R = dc.cayley(v, n), dc.cayley_tensor(v, n)
        for a, b in ((q.real, q_ref.real), (q.dual, q_ref.dual), (R.real, R_ref.real),
                     (R.dual, R_ref.dual)):
            assert np.max(np.abs(a - b)) < CAYLEY_CLOSED_FORM * 10
        # Eq. (92), (99), (106), (113), (120): v = tan((α + 2kπ)/2n) u for k = 0 … n − 1
        pose = q_ref
        angle, axis = natural_invariants(pose)
        for k in range(n):
            expected = axis * F.tan((angle + 2 * k * np.pi) * (1.0 / (2 * n)))
            assert np.all(pose_errors(dc.cayley(expected, n), pose) < 1e-11)


# --- §7 closed forms ------------------------------------------------------------------------------
def test_orthographic_and_lambert_closed_forms(rng):
    d = rng.normal(size=(100, 3))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    v = DualVector(rng.uniform(0, 0.95, size=(100, 1)) * d, rng.normal(size=(100, 3)))
    Y = v.squared_norm()
    a = F.sqrt(1.0 - Y)
    V = ~v
    I = DualTensor.identity((100,))
    ortho = dc.orthographic()
    q = DualQuaternion.from_parts(a, v)  # item 2
    R = I + V * (a * 2.0) + (V @ V) * 2.0
    assert np.max(pose_errors(ortho.to_dual_quaternion(v), q)) < CAYLEY_CLOSED_FORM * 10
    assert np.max(np.abs(ortho.to_dual_tensor(v).dual - R.dual)) < 1e-11
    lam = dc.lambert()
    q = DualQuaternion.from_parts(1.0 - 2.0 * Y, v * (a * 2.0))  # item 3
    R = I + V * ((1.0 - 2.0 * Y) * a * 4.0) + (V @ V) * ((1.0 - Y) * 8.0)  # corrected (1 − 2Y)
    assert np.max(np.abs(lam.to_dual_quaternion(v).real - q.real)) < CAYLEY_CLOSED_FORM * 10
    assert np.max(np.abs(lam.to_dual_quaternion(v).dual - q.dual)) < 1e-11
    assert np.max(np.abs(lam.to_dual_tensor(v).real - R.real)) < CAYLEY_CLOSED_FORM * 10
    assert np.max(np.abs(lam.to_dual_tensor(v).dual - R.dual)) < 1e-10


@pytest.mark.parametrize("n", [1, 2, 3, 4, 6])
def test_sin_family_is_a_power_of_the_orthographic_quaternion(rng, n):
    """(√(1 − Y) + v)ⁿ = P_n + Q_n v, P_n = aⁿ p_n(w), Q_n = aⁿ⁻¹ q_n(w) (item 5)."""
    d = rng.normal(size=(80, 3))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    v = DualVector(rng.uniform(0, 0.9, size=(80, 1)) * d, rng.normal(size=(80, 3)))
    base = DualQuaternion.from_parts(F.sqrt(1.0 - v.squared_norm()), v)
    ref = DualQuaternion.identity((80,))
    for _ in range(n):
        ref = ref * base
    q = dc.SinFamily(n).to_dual_quaternion(v)
    assert np.max(np.abs(q.real - ref.real)) < 1e-13
    assert np.max(np.abs(q.dual - ref.dual)) < 1e-11
    # P_n, Q_n from the raw polynomials of Eq. (63)–(64) in w² = Y/a²
    Y = v.squared_norm()
    a = F.sqrt(1.0 - Y)
    P, Q = dc.polynomials.pq(Y / (a * a), n)
    assert np.max(np.abs((a**n * P).real - q.real[:, 0])) < 1e-12
    assert np.max(np.abs((a ** (n - 1) * Q).real[:, None] * v.real - q.real[:, 1:])) < 1e-12


def test_breusing_closed_form_and_parameter(rng):
    """Item 4: q̂ and R as printed; v = √(sin(α/4) tan(α/4)) u (corrected)."""
    br = dc.Breusing()
    d = rng.normal(size=(100, 3))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    v = DualVector(rng.uniform(0, 3, size=(100, 1)) * d, rng.normal(size=(100, 3)))
    Y = v.squared_norm()
    a = F.sqrt((F.sqrt(4.0 + Y * Y) - Y) * 0.5)
    s = a * a + Y
    q = DualQuaternion.from_parts((a * a - Y) / s, v * (2.0 * a / s))
    assert np.max(np.abs(br.to_dual_quaternion(v).real - q.real)) < 1e-13
    assert np.max(np.abs(br.to_dual_quaternion(v).dual - q.dual)) < 1e-12
    V = ~v
    R = DualTensor.identity((100,)) + V * (4.0 * a * (a * a - Y) / (s * s)) + (V @ V) * (
        8.0 * a * a / (s * s))
    assert np.max(np.abs(br.to_dual_tensor(v).real - R.real)) < 1e-13
    assert np.max(np.abs(br.to_dual_tensor(v).dual - R.dual)) < 1e-11
    pose = random_pose(rng, (50,))
    angle, axis = natural_invariants(pose)
    quarter = angle * 0.25
    expected = axis * F.sqrt(F.sin(quarter) * F.tan(quarter))
    got = br.from_dual_quaternion(pose)
    keep = angle.real > 0.05
    assert np.max(rel_errors(got[keep], expected[keep])) < 1e-10


@pytest.mark.parametrize("n", [1, 2, 3, 7])
def test_normal_rodrigues_is_exactly_exp_and_tends_to_it(rng, n):
    """v = 2n tan(α/2n) u gives exp(½α) exactly; for fixed v, q̂ → exp(½v) and R → exp(ṽ) as
    n → ∞ with error O(1/n²) (corrected limit)."""
    p = dc.NormalRodrigues(n)
    pose = random_pose(rng, (50,))
    angle, axis = natural_invariants(pose)
    expected = axis * (F.tan(angle * (1.0 / (2 * n))) * (2.0 * n))
    keep = angle.real > 0.05
    assert np.max(rel_errors(p.from_dual_quaternion(pose)[keep], expected[keep])) < 1e-10
    alpha = axis * angle
    assert np.max(pose_errors(p.to_dual_quaternion(expected), DualQuaternion.exp(alpha * 0.5))) < 1e-12


def test_normal_rodrigues_limit_is_the_exponential(rng):
    v = DualVector(rng.normal(size=(20, 3)), rng.normal(size=(20, 3)))
    ref_q = DualQuaternion.exp(v * 0.5)
    ref_R = DualTensor.exp(v)
    errs_q, errs_R = [], []
    for n in (8, 16, 32, 64, 128):
        p = dc.NormalRodrigues(n)
        errs_q.append(np.max(pose_errors(p.to_dual_quaternion(v), ref_q)))
        R = p.to_dual_tensor(v)
        errs_R.append(max(np.max(np.abs(R.real - ref_R.real)), np.max(np.abs(R.dual - ref_R.dual))))
    for errs in (errs_q, errs_R):
        ratios = np.array(errs[:-1]) / np.array(errs[1:])
        assert np.all(np.abs(ratios - 4.0) < 0.3)  # halving 1/n quarters the error: O(1/n²)
        assert errs[-1] < 1e-3


def test_theorem16_scale_of_the_named_members():
    """a = |v| cot((φ⁻¹(|v|) + 2kπ)/2n) (Theorem 16, k = 0) for v = φ(α)u."""
    alpha = np.linspace(0.1, 3.0, 12)
    for p, phi in ((dc.SinFamily(3), lambda a: np.sin(a / 6)), (dc.lambert(), lambda a: np.sin(a / 4)),
                   (dc.Breusing(), lambda a: np.sqrt(np.sin(a / 4) * np.tan(a / 4))),
                   (dc.NormalRodrigues(4), lambda a: 8 * np.tan(a / 8))):
        x = phi(alpha)
        scale = x / np.tan(alpha / (2 * p.n))
        assert np.allclose(p.a(DualNumber(x * x)).real, scale, rtol=1e-12)


# --- a user-defined member: the general radial solver -----------------------------------------
def test_user_defined_scale_without_closed_inverse(rng):
    """a(Y) = 2n√(1 − Y/(4n²)): the scaled sin family v = 2n sin(α/2n) u (→ α u as n → ∞),
    inverted by the Newton solver, against the closed inverse of SinFamily scaled by 2n."""
    n = 3
    c = 2.0 * n

    def a(Y):
        return F.sqrt(1.0 - Y * (1.0 / c**2)) * c

    def da(Y):
        return -0.5 / (F.sqrt(1.0 - Y * (1.0 / c**2)) * c)

    p = dc.CaymParameterization(n, a, da, "scaled_sin3", radius=c)
    ref = dc.SinFamily(n)
    pose = random_pose(rng, (3, 1, 2))
    for k in range(n):
        v = p.from_dual_quaternion(pose, k)
        assert v.batch_shape == (3, 1, 2)
        assert np.max(rel_errors(v, ref.from_dual_quaternion(pose, k) * c)) < 1e-10
        assert np.max(pose_errors(p.to_dual_quaternion(v), pose) / kappa(p, v)) < CAYLEY_MEMBER_POSE
    assert isinstance(p, dc.Parameterization)
    # a = 1 + Y: Y/a² rises to 1/4 and falls, so |w|² > 1/4 has no solution
    bad = dc.CaymParameterization(2, lambda Y: 1.0 + Y, lambda Y: 0.0 * Y + 1.0, "not_monotone")
    with pytest.raises(ValueError, match="scale_from_W"):
        bad.from_dual_quaternion(DualQuaternion.from_rotation_translation(
            [np.cos(1.2), np.sin(1.2), 0, 0], [0.0, 0, 0]))


def test_euler_member_matches_the_foundation(rng):
    e = dc.Euler()
    q = random_pose(rng, (40,))
    v = e.from_dual_quaternion(q)
    assert v.allclose(q.euler_vector(), 0, 0)
    assert np.all(np.linalg.norm(v.real, axis=-1) <= np.pi + 1e-12)
    assert np.max(pose_errors(e.to_dual_quaternion(v), q)) < CAYLEY_POSE
    assert e.n_branches == 1 and e.name == "euler"
    assert np.all(e.best_branch(q) == 0)
