"""Fast tangent operators (dualkin.kinematics.fast) against the numpy reference and the math.

Independent truths: the numpy reference (:mod:`dualkin.kinematics.dcay`, ``.dexp``),
Richardson-extrapolated central differences of poses built by repeated dual-quaternion
products (``cay_reference``) and by ``DualQuaternion.exp``, and a 50-digit mpmath evaluation
of Eq. (82), (84), (88), (89) at curated near-singular points.

Where the reference is well conditioned — principal-chart Cayley-n coordinates (rotation
angle in [0, π]) and dual Euler vectors with |Re a| < 2π − 0.1 — the fast operators agree
with it to TANGENT_FAST_REFERENCE scale-relative (per pose max|Δ| / max(1, max|ref|) over
the real and dual parts). Shadow coordinates (nφ up to nπ/2, φ = arctan|Re v|) and points
near the singular sets (q_n = 0, θ = 2kπ) are compared after dividing by the condition
number of the reference's own evaluation, κ = 1 + nφ(1 + 1/|sin nφ|) for Cayley-n (an
ulp of φ moves nφ by nφ·ε and 1/q_n by cot(nφ) times that): both codes round φ correctly
for ≈ 99.5 % of the poses, the rest differ by an ulp of φ, which such a pose amplifies by
κ. The dexp operators need no κ (their angle is the reference's to the bit); the 50-digit
comparisons use κ = 1 + θ(1 + 1/|sin(θ/2)|), the reference's own sensitivity there.
"""

from __future__ import annotations

import importlib
import subprocess
import sys

import mpmath as mp
import numpy as np
import pytest
from conftest import BATCH_SHAPES
from test_kinematics_support import cay_reference, fd_jacobian
from tolerances import FINITE_DIFFERENCE, TANGENT_FAST_REFERENCE

pytest.importorskip("numba")

from dualkin import DualQuaternion, DualVector  # noqa: E402
from dualkin.kinematics import fast, tangent_bench  # noqa: E402

ref_dcay = importlib.import_module("dualkin.kinematics.dcay")
ref_dexp = importlib.import_module("dualkin.kinematics.dexp")

TOL = TANGENT_FAST_REFERENCE
ORDERS = [1, 2, 3, 4, 5, 6, 7, 8, 50]
N = 4099  # not a multiple of the kernel's block of 64 poses

#: (fast, reference) of every Cayley-n tensor operator
CAYLEY_TENSORS = {
    "dcay": (fast.dcay_fast, ref_dcay.dcay),
    "dcay_body": (fast.dcay_body_fast, ref_dcay.dcay_body),
    "dcay_inv": (fast.dcay_inv_fast, ref_dcay.dcay_inv),
    "dcay_inv_body": (fast.dcay_inv_body_fast, ref_dcay.dcay_inv_body),
}
EXP_TENSORS = {
    "dexp": (fast.dexp_fast, ref_dexp.dexp),
    "dexp_body": (fast.dexp_body_fast, ref_dexp.dexp_body),
    "dexp_inv": (fast.dexp_inv_fast, ref_dexp.dexp_inv),
    "dexp_inv_body": (fast.dexp_inv_body_fast, ref_dexp.dexp_inv_body),
}


@pytest.fixture
def always_kernel(monkeypatch):
    """The kernel for every batch size (the public functions hand small ones to numpy)."""
    monkeypatch.setattr(fast, "MIN_BATCH", 1)


# --- error measures and condition numbers ----------------------------------------------------
def errors(got, ref) -> np.ndarray:
    """Per pose max|Δ| / max(1, max|ref|) over real and dual parts (batch flattened)."""
    k = int(np.prod(ref.batch_shape, dtype=int))
    g = np.concatenate([got.real.reshape(k, -1), got.dual.reshape(k, -1)], 1)
    r = np.concatenate([ref.real.reshape(k, -1), ref.dual.reshape(k, -1)], 1)
    return np.abs(g - r).max(1) / np.maximum(1.0, np.abs(r).max(1))


def kappa_cayley(v: DualVector, n: int) -> np.ndarray:
    nphi = n * np.arctan(np.linalg.norm(v.real, axis=-1)).reshape(-1)
    return 1.0 + nphi * (1.0 + 1.0 / np.maximum(np.abs(np.sin(nphi)), 1e-300))


def kappa_exp(a: DualVector) -> np.ndarray:
    th = np.linalg.norm(a.real, axis=-1).reshape(-1)
    return 1.0 + th * (1.0 + 1.0 / np.maximum(np.abs(np.sin(0.5 * th)), 1e-300))


# --- samplers ----------------------------------------------------------------------------------
def _axes(rng, k):
    u = rng.normal(size=(k, 3))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


def principal_samples(rng, k: int, n: int) -> DualVector:
    """Principal-chart Cayley-n coordinates v = tan(α/2n) u + ε v⁰ with the hard cases mixed in.

    α uniform in [0, π]; then v = 0 (also with v⁰ = 0), |Re v| = 10⁻⁹ … 10⁻³, pure
    translations (Re v = 0), α = π − 10⁻³ … 10⁻¹² and α = π exactly (n = 1: |v| → 10¹⁶).
    """
    alpha = rng.uniform(0.0, np.pi, k)
    alpha[: k // 20] = np.pi - 10.0 ** rng.uniform(-12, -3, k // 20)
    alpha[k // 20 : k // 20 + 5] = np.pi
    real = np.tan(alpha / (2 * n))[:, None] * _axes(rng, k)
    dual = rng.normal(size=(k, 3))
    j = k // 10
    real[j : 2 * j] = 0.0  # pure translations
    real[2 * j : 3 * j] *= (10.0 ** rng.uniform(-9, -3, j) / np.linalg.norm(real[2 * j : 3 * j], axis=1))[:, None]
    real[3 * j : 3 * j + 5] = 0.0
    dual[3 * j : 3 * j + 5] = 0.0  # v = 0
    return DualVector(real, dual)


def shadow_samples(rng, k: int, n: int, margin: float = 0.05) -> DualVector:
    """Coordinates over the whole line: φ = arctan|Re v| uniform in [0, π/2 − 0.05), kept
    ``margin`` away from the singular points nφ = mπ (m ≥ 1) of dcay_n⁻¹."""
    phi = rng.uniform(0.0, np.pi / 2 - 0.05, 8 * k)
    m = np.round(n * phi / np.pi)
    phi = phi[(m == 0) | (np.abs(n * phi - m * np.pi) >= margin)][:k]
    return DualVector(np.tan(phi)[:, None] * _axes(rng, k), rng.normal(size=(k, 3)))


def euler_samples(rng, k: int) -> DualVector:
    """Dual Euler vectors: |Re a| uniform in [0, 2π − 0.1], tiny (10⁻¹² … 10⁻³), 0, near π."""
    theta = rng.uniform(0.0, 2 * np.pi - 0.1, k)
    j = k // 10
    theta[:j] = 10.0 ** rng.uniform(-12, -3, j)
    theta[j : 2 * j] = 0.0
    theta[2 * j : 3 * j] = np.pi + rng.uniform(-1e-6, 1e-6, j)
    theta[3 * j : 3 * j + 2 * j] = rng.uniform(0.9, 1.1, 2 * j)  # around the series switch θ² = 1
    return DualVector(theta[:, None] * _axes(rng, k), rng.normal(size=(k, 3)))


def singular_points(n: int) -> list:
    """Curated Cayley-n coordinates near dcay_n⁻¹'s singular set: nφ = mπ + δ, 1 ≤ m < n/2
    (the shadow branches at rotation angles ≈ 0), δ = ±10⁻³, ±10⁻⁶, ±10⁻⁹."""
    rows = []
    for m in range(1, (n + 1) // 2):
        if 2 * m >= n:
            continue
        for delta in (1e-3, -1e-3, 1e-6, -1e-6, 1e-9, -1e-9):
            rows.append(np.tan((m * np.pi + delta) / n))
    return rows


def near_singular_samples(rng, n: int) -> DualVector | None:
    mags = singular_points(n)
    if not mags:
        return None
    reps = 40
    mags = np.repeat(mags, reps)
    return DualVector(mags[:, None] * _axes(rng, len(mags)), rng.normal(size=(len(mags), 3)))


# --- agreement with the reference -------------------------------------------------------------
@pytest.mark.parametrize("n", ORDERS)
def test_cayley_operators_match_the_reference_on_the_principal_chart(n, rng):
    v = principal_samples(rng, N, n)
    x = DualVector(rng.normal(size=(N, 3)), rng.normal(size=(N, 3)))
    for name, (f, ref) in CAYLEY_TENSORS.items():
        assert errors(f(v, n), ref(v, n)).max() <= TOL, name
    if n == 1:  # α = π exactly is |v| = 1.6·10¹⁶: no chart margin left, the apply form refuses
        keep = np.linalg.norm(v.real, axis=1) < 1e15
        v, x = v[keep], x[keep]
    for frame in ("spatial", "body"):
        got = fast.dcay_inv_apply_fast(v, n, x, frame)
        assert errors(got, ref_dcay.dcay_inv_apply(v, n, x, frame)).max() <= TOL, frame


@pytest.mark.parametrize("n", ORDERS)
def test_cayley_operators_match_the_reference_over_the_whole_line(n, rng):
    """Shadow coordinates (|Re v| up to tan(π/2 − 0.05)) and the curated points 10⁻³ … 10⁻⁹
    from q_n = 0, relative to the reference's condition number κ."""
    parts = [shadow_samples(rng, N, n)]
    near = near_singular_samples(rng, n)
    if near is not None:
        parts.append(near)
    v = DualVector.concatenate(parts) if len(parts) > 1 else parts[0]
    k = kappa_cayley(v, n)
    x = DualVector(rng.normal(size=v.real.shape), rng.normal(size=v.real.shape))
    for name, (f, ref) in CAYLEY_TENSORS.items():
        assert (errors(f(v, n), ref(v, n)) / k).max() <= TOL, name
    for frame in ("spatial", "body"):
        got = fast.dcay_inv_apply_fast(v, n, x, frame)
        assert (errors(got, ref_dcay.dcay_inv_apply(v, n, x, frame)) / k).max() <= TOL


def test_exp_operators_match_the_reference(rng):
    a = euler_samples(rng, N)
    x = DualVector(rng.normal(size=(N, 3)), rng.normal(size=(N, 3)))
    for name, (f, ref) in EXP_TENSORS.items():
        assert errors(f(a), ref(a)).max() <= TOL, name
    ax = ref_dexp.dexp_inv_axial(a)
    assert errors(fast.dexp_inv_apply_fast(a, x), ax.apply(x)).max() <= TOL
    assert errors(fast.dexp_inv_apply_fast(a, x, "body"), ax.apply_transpose(x)).max() <= TOL


def test_exp_operators_near_their_singular_angles(rng):
    """θ = 2π, 4π, 6π ± 10⁻³ … 10⁻⁹ (dexp⁻¹'s singular set) and large angles.

    No κ is needed: θ = √(a·a) is the reference's to the bit (the same sum, rounded the
    same way), and both codes evaluate cot(θ/2) near its pole from that same θ.
    """
    th = np.concatenate([2 * np.pi * kk + np.array([1e-3, -1e-3, 1e-6, -1e-6, 1e-9, -1e-9])
                         for kk in (1, 2, 3)] + [np.array([10.0, 30.0, 100.0])])
    th = np.repeat(th, 30)
    a = DualVector(th[:, None] * _axes(rng, len(th)), rng.normal(size=(len(th), 3)))
    for name, (f, ref) in EXP_TENSORS.items():
        assert errors(f(a), ref(a)).max() <= TOL, name


# --- independent truth at the hardest points ---------------------------------------------------
def _mp_coefficients(kind: str, n: int, Y):
    """(a, b, c) of Eq. (82)/(84)/(88)/(89) at Y = v·v (an mpmath number, Y > 0)."""
    if kind in ("dcay", "dcay_inv"):
        x = mp.sqrt(Y)
        N_ = 1 + Y
        P, Q = mp.cos(n * mp.atan(x)), mp.sin(n * mp.atan(x)) / x
        if kind == "dcay":
            return 2 * P * Q, 2 * Q * Q, 2 * (n / N_ - P * Q) / Y
        return P / (2 * Q), mp.mpf(-0.5), (N_ * Q - n * P) / Y / (2 * n * Q)
    th = mp.sqrt(Y)
    if kind == "dexp":
        return mp.sin(th) / th, (1 - mp.cos(th)) / Y, (th - mp.sin(th)) / th**3
    c3 = (1 - (th / 2) * mp.cot(th / 2)) / Y
    return 1 - c3 * Y, mp.mpf(-0.5), c3


def _mp_tensor(kind, n, real):
    Y = sum(t * t for t in real)
    a, b, c = _mp_coefficients(kind, n, Y)
    x, y, z = real
    S = [[0, -z, y], [z, 0, -x], [-y, x, 0]]
    return [[(a if i == j else 0) + b * S[i][j] + c * real[i] * real[j] for j in range(3)]
            for i in range(3)]


def mp_truth(kind: str, n: int, v: DualVector) -> tuple[np.ndarray, np.ndarray]:
    """The operator at each float pose to 50 digits; dual part by a central difference
    (step 10⁻²², error ≈ 10⁻⁴⁴) of the exact real operator along Du v."""
    mp.mp.dps = 50
    h = mp.mpf("1e-22")
    R, D = [], []
    for r, d in zip(v.real.reshape(-1, 3), v.dual.reshape(-1, 3)):
        vr = [mp.mpf(float(t)) for t in r]
        vd = [mp.mpf(float(t)) for t in d]
        T0 = _mp_tensor(kind, n, vr)
        Tp = _mp_tensor(kind, n, [p + h * q for p, q in zip(vr, vd)])
        Tm = _mp_tensor(kind, n, [p - h * q for p, q in zip(vr, vd)])
        R.append([[float(T0[i][j]) for j in range(3)] for i in range(3)])
        D.append([[float((Tp[i][j] - Tm[i][j]) / (2 * h)) for j in range(3)] for i in range(3)])
    return np.array(R), np.array(D)


@pytest.mark.parametrize("n", [3, 5, 8, 50])
def test_fast_is_as_accurate_as_the_condition_allows_near_q_n_zero(n, rng, always_kernel):
    """Against 50 digits at nφ = mπ ± 10⁻³ … 10⁻⁹: error ≤ TOL·κ (as is the reference's)."""
    mags = np.array(singular_points(n))
    v = DualVector(mags[:, None] * _axes(rng, len(mags)), rng.normal(size=(len(mags), 3)))
    k = kappa_cayley(v, n)
    for kind, f in (("dcay", fast.dcay_fast), ("dcay_inv", fast.dcay_inv_fast)):
        got = f(v, n)
        R, D = mp_truth(kind, n, v)
        err = np.maximum(np.abs(got.real - R).max((1, 2)), np.abs(got.dual - D).max((1, 2)))
        scale = np.maximum(1.0, np.maximum(np.abs(R).max((1, 2)), np.abs(D).max((1, 2))))
        assert (err / scale / k).max() <= TOL, kind


def test_fast_exp_is_accurate_near_two_pi(rng, always_kernel):
    th = 2 * np.pi + np.array([1e-3, -1e-3, 1e-6, -1e-6, 1e-9, -1e-9, 3.0, 0.5, 1e-4])
    a = DualVector(th[:, None] * _axes(rng, len(th)), rng.normal(size=(len(th), 3)))
    k = kappa_exp(a)
    for kind, f in (("dexp", fast.dexp_fast), ("dexp_inv", fast.dexp_inv_fast)):
        got = f(a)
        R, D = mp_truth(kind, 1, a)
        err = np.maximum(np.abs(got.real - R).max((1, 2)), np.abs(got.dual - D).max((1, 2)))
        scale = np.maximum(1.0, np.maximum(np.abs(R).max((1, 2)), np.abs(D).max((1, 2))))
        assert (err / scale / k).max() <= TOL, kind


# --- finite differences through the fast path ---------------------------------------------------
@pytest.mark.parametrize("n", [1, 3, 6])
@pytest.mark.parametrize("frame", ["spatial", "body"])
def test_dcay_fast_equals_finite_differences_of_the_cayley_map(n, frame, rng, always_kernel):
    """The 6×6 block of dcay_fast (body: dcay_body_fast) is the derivative of v ↦ pose."""
    mags = np.array([0.0, 1e-9, 1e-5, 1e-2, 0.3, 1.0, 3.0])
    v = DualVector(mags[:, None] * _axes(rng, len(mags)), rng.normal(size=(len(mags), 3)))
    T = fast.dcay_fast(v, n) if frame == "spatial" else fast.dcay_body_fast(v, n)
    worst = 0.0
    for i in range(len(mags)):
        if mags[i] and abs(np.sin(n * np.arctan(mags[i]))) < 0.05 and 2 * np.arctan(mags[i]) * n > 1:
            continue  # too near q_n = 0 for the difference quotient
        J = fd_jacobian(lambda w: cay_reference(w, n), v[i], h=2e-3 / n, frame=frame)
        worst = max(worst, np.max(np.abs(T[i].block_matrix() - J)) / max(1.0, np.max(np.abs(J))))
    assert worst <= FINITE_DIFFERENCE


@pytest.mark.parametrize("frame", ["spatial", "body"])
def test_dexp_fast_equals_finite_differences_of_the_exponential(frame, rng, always_kernel):
    mags = np.array([0.0, 1e-9, 1e-5, 1e-2, 0.3, 1.0, 3.0, 5.0, 6.0])
    a = DualVector(mags[:, None] * _axes(rng, len(mags)), rng.normal(size=(len(mags), 3)))
    T = fast.dexp_fast(a) if frame == "spatial" else fast.dexp_body_fast(a)
    worst = 0.0
    for i in range(len(mags)):
        J = fd_jacobian(lambda w: DualQuaternion.exp(w * 0.5), a[i], h=2e-3, frame=frame)
        worst = max(worst, np.max(np.abs(T[i].block_matrix() - J)) / max(1.0, np.max(np.abs(J))))
    assert worst <= FINITE_DIFFERENCE


@pytest.mark.parametrize("frame", ["spatial", "body"])
def test_dcay_inv_apply_fast_is_the_rate_that_reproduces_the_twist(frame, rng, always_kernel):
    """v̇ = dcay_inv_apply_fast(v, n, ω): moving the pose cay(v) along v̇ has twist ω (by FD)."""
    n = 4
    mags = np.array([0.0, 1e-6, 0.2, 0.4, 1.5])
    v = DualVector(mags[:, None] * _axes(rng, len(mags)), rng.normal(size=(len(mags), 3)))
    w = DualVector(rng.normal(size=(len(mags), 3)), rng.normal(size=(len(mags), 3)))
    vdot = fast.dcay_inv_apply_fast(v, n, w, frame)
    worst = 0.0
    for i in range(len(mags)):
        J = fd_jacobian(lambda u: cay_reference(u, n), v[i], h=5e-4, frame=frame)
        twist = J @ np.concatenate([vdot.dual[i], vdot.real[i]])
        want = np.concatenate([w.dual[i], w.real[i]])
        worst = max(worst, np.max(np.abs(twist - want)) / max(1.0, np.max(np.abs(want))))
    assert worst <= FINITE_DIFFERENCE


# --- shapes, block boundaries, threads -----------------------------------------------------------
@pytest.mark.parametrize("shape", BATCH_SHAPES)
def test_batch_shapes(shape, rng, always_kernel):
    k = int(np.prod(shape, dtype=int))
    v = DualVector(0.3 * rng.normal(size=shape + (3,)), rng.normal(size=shape + (3,)))
    for name, (f, ref) in CAYLEY_TENSORS.items():
        got = f(v, 3)
        assert got.batch_shape == shape and got.real.shape == shape + (3, 3), name
        assert errors(got, ref(v, 3)).max() <= TOL, name
    for name, (f, ref) in EXP_TENSORS.items():
        got = f(v)
        assert got.batch_shape == shape, name
        assert errors(got, ref(v)).max() <= TOL, name
    # the apply forms broadcast v against the twist like the reference
    w = DualVector(rng.normal(size=(2, 3)), rng.normal(size=(2, 3)))
    got = fast.dcay_inv_apply_fast(v, 3, w)
    ref = ref_dcay.dcay_inv_apply(v, 3, w)
    assert got.batch_shape == ref.batch_shape == np.broadcast_shapes(shape, (2,))
    assert errors(got, ref).max() <= TOL
    assert k >= 1


@pytest.mark.parametrize("k", [1, 2, 63, 64, 65, 127, 129, 1000])
def test_sizes_around_the_block_and_threads_agree_bitwise(k, rng, always_kernel, monkeypatch):
    monkeypatch.setattr(fast, "_MIN_BLOCKS", 1)  # two threads from two blocks on
    v = principal_samples(rng, max(k, 40), 3)[:k]
    a = euler_samples(rng, max(k, 40))[:k]
    for threads in (1, 2):
        assert errors(fast.dcay_fast(v, 3, threads=threads), ref_dcay.dcay(v, 3)).max() <= TOL
        assert errors(fast.dexp_inv_fast(a, threads=threads), ref_dexp.dexp_inv(a)).max() <= TOL
    one = fast.dcay_inv_fast(v, 5, threads=1)
    two = fast.dcay_inv_fast(v, 5, threads=2)
    assert np.array_equal(one.real, two.real) and np.array_equal(one.dual, two.dual)


def test_without_numba_the_reference_runs_with_one_warning(rng, monkeypatch):
    from dualkin import _compiled

    monkeypatch.setattr(_compiled, "_FOUND", False)
    monkeypatch.setattr(_compiled, "_WARNED", False)
    v = principal_samples(rng, 2 * fast.MIN_BATCH, 3)
    with pytest.warns(RuntimeWarning, match="dualkin.kinematics.fast: numba cannot be imported"):
        got = fast.dcay_inv_fast(v, 3)
    assert errors(got, ref_dcay.dcay_inv(v, 3)).max() == 0.0


def test_small_batches_use_the_reference_itself(rng):
    v = principal_samples(rng, fast.MIN_BATCH, 3)[: fast.MIN_BATCH - 1]
    assert errors(fast.dcay_fast(v, 3), ref_dcay.dcay(v, 3)).max() == 0.0


def test_orders_whose_polynomials_overflow_behave_like_the_reference(rng):
    """n ≥ 516: r_n, s_n have coefficients beyond a float; the reference works for
    |v|² ≥ 1/n (quotients) and raises OverflowError below, and so does the fast path."""
    n = 520
    big = DualVector(np.full((300, 3), 2.0) * _axes(rng, 300), rng.normal(size=(300, 3)))
    assert errors(fast.dcay_fast(big, n), ref_dcay.dcay(big, n)).max() == 0.0
    small = DualVector(1e-4 * _axes(rng, 300), rng.normal(size=(300, 3)))
    assert _message(fast.dcay_inv_fast, small, n) == _message(ref_dcay.dcay_inv, small, n)


def test_raw_array_apply(rng):
    v = principal_samples(rng, 1000, 7)
    x = DualVector(rng.normal(size=(1000, 3)), rng.normal(size=(1000, 3)))
    real, dual = fast.dcay_inv_apply_arrays(v.real, v.dual, x.real, x.dual, 7, body=True)
    ref = ref_dcay.dcay_inv_apply(v, 7, x, "body")
    assert errors(DualVector(real, dual), ref).max() <= TOL


# --- bad input ---------------------------------------------------------------------------------
def _message(fn, *args, **kw):
    with pytest.raises(Exception) as info:
        fn(*args, **kw)
    return type(info.value), str(info.value)


@pytest.mark.parametrize("n", [3, 4, 7])
def test_singular_dcay_inv_raises_the_reference_error(n, rng):
    """q_n = 0 at |v| = tan(π/n) (n ≥ 3): the fast path raises the reference's ValueError."""
    v = principal_samples(rng, 2000, n)
    real = v.real.copy()
    real[1234] = [np.tan(np.pi / n), 0.0, 0.0]
    bad = DualVector(real, v.dual)
    for f, ref in ((fast.dcay_inv_fast, ref_dcay.dcay_inv),
                   (fast.dcay_inv_body_fast, ref_dcay.dcay_inv_body)):
        got = _message(f, bad, n)
        assert got[0] is ValueError and "singular" in got[1]
        assert got == _message(ref, bad, n)
    x = DualVector(np.ones((2000, 3)), np.ones((2000, 3)))
    got = _message(fast.dcay_inv_apply_fast, bad, n, x)
    assert got == _message(ref_dcay.dcay_inv_apply, bad, n, x)
    # check=False: no error; every other pose as the reference
    out = fast.dcay_inv_fast(bad, n, check=False)
    keep = np.arange(2000) != 1234
    assert errors(out[keep], ref_dcay.dcay_inv(v[keep], n)).max() <= TOL


def test_singular_dexp_inv_and_margin_errors(rng):
    a = euler_samples(rng, 2000)
    real = a.real.copy()
    real[77] = [2 * np.pi, 0.0, 0.0]
    bad = DualVector(real, a.dual)
    got = _message(fast.dexp_inv_fast, bad)
    assert got[0] is ValueError and got == _message(ref_dexp.dexp_inv, bad)
    assert np.isfinite(fast.dexp_inv_fast(bad, check=False)[np.arange(2000) != 77].real).all()
    # the apply form of dcay⁻¹ also refuses a vanishing chart margin (|v| → ∞), like the reference
    v = principal_samples(rng, 2000, 2)
    real = v.real.copy()
    real[5] = [1e14, 0.0, 0.0]
    far = DualVector(real, v.dual)
    x = DualVector(np.ones((2000, 3)), np.ones((2000, 3)))
    got = _message(fast.dcay_inv_apply_fast, far, 2, x)
    assert got[0] is ValueError and got == _message(ref_dcay.dcay_inv_apply, far, 2, x)


def test_nan_rows_behave_like_the_reference(rng):
    v = principal_samples(rng, 1000, 3)
    real = v.real.copy()
    real[3] = np.nan
    nanv = DualVector._new(real, v.dual)
    got, ref = fast.dcay_inv_fast(nanv, 3), ref_dcay.dcay_inv(nanv, 3)
    assert np.array_equal(np.isnan(got.real), np.isnan(ref.real))
    x = DualVector(np.ones((1000, 3)), np.ones((1000, 3)))
    assert _message(fast.dcay_inv_apply_fast, nanv, 3, x) == _message(
        ref_dcay.dcay_inv_apply, nanv, 3, x)


def test_argument_errors_are_the_reference_errors():
    v = DualVector(np.zeros((300, 3)), np.zeros((300, 3)))
    x = DualVector(np.zeros((300, 3)), np.zeros((300, 3)))
    cases = [
        ((fast.dcay_fast, np.zeros((300, 3)), 3), (ref_dcay.dcay, np.zeros((300, 3)), 3)),
        ((fast.dcay_inv_fast, v, 0), (ref_dcay.dcay_inv, v, 0)),
        ((fast.dcay_body_fast, v, True), (ref_dcay.dcay_body, v, True)),
        ((fast.dcay_inv_body_fast, v, 2.0), (ref_dcay.dcay_inv_body, v, 2.0)),
        ((fast.dexp_fast, "a"), (ref_dexp.dexp, "a")),
        ((fast.dexp_inv_body_fast, None), (ref_dexp.dexp_inv_body, None)),
        ((fast.dcay_inv_apply_fast, v, 3, np.zeros(3)), (ref_dcay.dcay_inv_apply, v, 3, np.zeros(3))),
        ((fast.dcay_inv_apply_fast, v, 3, x, "world"), (ref_dcay.dcay_inv_apply, v, 3, x, "world")),
    ]
    for (f, *fa), (r, *ra) in cases:
        got = _message(f, *fa)
        assert got == _message(r, *ra), (f.__name__, got)
    assert _message(fast.dexp_inv_apply_fast, v, x, "LOCAL")[0] is ValueError


# --- layering and the measurement helper ---------------------------------------------------------
def test_importing_the_module_does_not_import_numba():
    code = ("import sys, dualkin, dualkin.kinematics.fast as f; "
            "print('numba' in sys.modules, f.MIN_BATCH > 0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "True"]


def test_tangent_rows_returns_one_row_per_operator():
    calls = []
    peer = {"name": "loop", "fn": lambda: calls.append(1), "calls": 10, "operators": ("dexp",)}
    rows = tangent_bench.tangent_rows(n_poses=2000, rounds=1, operators=("dcay", "dexp", "dcay_inv_apply"),
                             peers=[peer])
    assert [r["operator"] for r in rows] == ["dcay", "dexp", "dcay_inv_apply"]
    for r in rows:
        assert r["fast_ns"] > 0 and r["reference_ns"] > 0 and r["max_difference"] <= TOL
    assert rows[1]["peer"] == "loop" and "peer_ns" not in rows[0] and calls == [1]
