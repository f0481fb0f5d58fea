"""Issue 18: shadow branches near α = 0 are ill-conditioned, and say so.

A pose with a small rotation α and a translation p⊥ across its axis has its screw axis
‖p⊥‖/(2 sin(α/2)) from the origin. Every shadow branch k ≥ 1 carries that distance in its
dual part, and a float64 copy of the coordinates pins the rotation angle 2n arctan‖v‖ only to
absolute rounding, which the distance turns into a position error ε n|sin 2β_k|·distance
(docs/maths.md §3.10). The truths here are independent of that analysis: the observed error
is the round trip cayley(cayley_inverse(q)) against the input q, and the 50-digit evaluation
of the forward map at the returned float64 coordinates.
"""

from __future__ import annotations

import warnings

import mpmath as mp
import numpy as np
import pytest
from tolerances import CAYLEY_POSE, CONDITION_ESTIMATE_FACTOR, CONDITION_FORMULA, EXACT

import dualkin.cayley as dc
from dualkin.quaternion import DualQuaternion

EPS = np.finfo(float).eps


def lateral_poses(rng, alpha, distance, count):
    """``count`` poses: rotation ``alpha`` about random axes u, translation of length
    ``distance`` perpendicular to u (the screw axis is distance/(2 sin(α/2)) from the origin)."""
    u = rng.normal(size=(count, 3))
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    p = rng.normal(size=(count, 3))
    p -= u * np.einsum("...i,...i->...", u, p)[..., None]
    p *= distance / np.linalg.norm(p, axis=-1, keepdims=True)
    r = np.concatenate([np.full((count, 1), np.cos(alpha / 2)), np.sin(alpha / 2) * u], -1)
    return DualQuaternion.from_rotation_translation(r, p)


def miss(q: DualQuaternion, v, n: int) -> np.ndarray:
    """max |Δp| of the round trip cayley(v, n) against the pose q (the translation is the same
    for ±q̂), batch-shaped; and the rotation part's error."""
    back = dc.cayley(v, n)
    sign = np.where(np.einsum("...i,...i->...", back.real, q.real) < 0, -1.0, 1.0)[..., None]
    dp = np.abs(back.translation() - q.translation()).max(-1)
    dr = np.abs(sign * back.real - q.real).max(-1)
    return dp, dr


def shadow_branches(n):
    """The shadows of order n that are finite near α = 0 (k = n/2 is singular there)."""
    return [k for k in range(1, n) if 2 * k != n]


def mp_translation_miss(q: DualQuaternion, v, n: int) -> float:
    """|Δp| of cay_{n/2}(v) evaluated at 50 digits (dual numbers as pairs) against q: what the
    float64 coordinates v themselves pin down, with no rounding in the forward map."""
    mp.mp.dps = 50
    vr = [mp.mpf(float(x)) for x in v.real]
    vd = [mp.mpf(float(x)) for x in v.dual]
    Yr = sum(a * a for a in vr)
    Yd = 2 * sum(a * b for a, b in zip(vr, vd))
    phi = mp.atan(mp.sqrt(Yr))
    mag = mp.sqrt(Yr)
    # cay_{n/2}(v) = cos(nφ) + sin(nφ) v/|v| with φ = arctan|v| (dual), |v|' = Y'/(2|v|)
    mag_d = Yd / (2 * mag)
    phi_d = mag_d / (1 + Yr)
    c, s = mp.cos(n * phi), mp.sin(n * phi)
    w_r, w_d = c, -s * n * phi_d
    f_r, f_d = s / mag, (c * n * phi_d * mag - s * mag_d) / (mag * mag)
    r = [w_r] + [f_r * a for a in vr]
    d = [w_d] + [f_r * b + f_d * a for a, b in zip(vr, vd)]
    # p = 2 vec(s r*)
    rw, rx, ry, rz = r[0], -r[1], -r[2], -r[3]
    sw, sx, sy, sz = d
    p = [2 * (sw * rx + sx * rw + sy * rz - sz * ry), 2 * (sw * ry - sx * rz + sy * rw + sz * rx),
         2 * (sw * rz + sx * ry - sy * rx + sz * rw)]
    return max(abs(float(p[i]) - float(q.translation()[i])) for i in range(3))


# --- (a) the misses of issue 18, now announced ---------------------------------------------------
@pytest.mark.parametrize("distance, reported", [(1.0, 4.22e-4), (1e6, 422.0)])
def test_issue_18_misses_now_warn_with_their_condition_number(distance, reported):
    """n = 3, branch 1, rotation 1e-12 about z, translation ``distance`` along x: cayley(v)
    missed the pose by 4.2e-4·distance without a word."""
    q = DualQuaternion.from_rotation_translation([np.cos(5e-13), 0.0, 0.0, np.sin(5e-13)],
                                                 [distance, 0.0, 0.0])
    with pytest.warns(RuntimeWarning, match=r"condition number \d\.\de\+12") as rec:
        v = dc.cayley_inverse(q, 3, 1)
    dp, _ = miss(q, v, 3)
    assert reported / 3 < dp < 3 * reported  # the miss is real (this code reproduces it)
    (w,) = [w for w in rec if issubclass(w.category, dc.IllConditionedBranchWarning)]
    assert w.filename == __file__  # attributed to the caller, not to dualkin
    info = w.message
    kappa = 3 * np.sin(2 * np.pi / 3) / 1e-12  # n|sin 2β₁|/(2 sin(α/2)): the axis is distance/α away
    assert abs(info.condition / kappa - 1) < 1e-3
    assert f"{info.condition:.2g}" in str(info) and f"{info.position_error:.2g}" in str(info)
    assert "branch 1 of the order-3" in str(info) and "'auto'" in str(info)
    assert 1 / CONDITION_ESTIMATE_FACTOR < dp / info.position_error < CONDITION_ESTIMATE_FACTOR
    # the coordinates are right (the 50-digit forward map at them misses as much): the chart
    # is ill-conditioned there, not the evaluation
    assert 1 / CONDITION_ESTIMATE_FACTOR < mp_translation_miss(q, v, 3) / dp < CONDITION_ESTIMATE_FACTOR


def test_warning_names_the_worst_batch_index_and_counts(rng):
    q = DualQuaternion.concatenate([lateral_poses(rng, 0.7, 1.0, 3), lateral_poses(rng, 1e-9, 2.0, 2),
                                    lateral_poses(rng, 0.4, 1.0, 2)])
    with pytest.warns(dc.IllConditionedBranchWarning,
                      match=r"at 2 of 7 poses \(worst at batch index \((3|4),\)\)") as rec:
        dc.cayley_inverse(q, 5, 2)
    assert rec[0].message.index in ((3,), (4,))
    assert rec[0].message.branch == 2 and rec[0].message.n == 5
    # one warning per call, and branch arrays report the branch of the worst pose
    k = np.array([0, 0, 0, 1, 0, 0, 0])
    with pytest.warns(dc.IllConditionedBranchWarning, match=r"branch 1 .* at 1 of 7 poses") as rec:
        dc.cayley_inverse(q, 5, k)
    assert len(rec) == 1 and rec[0].message.index == (3,)


# --- (b) the estimate against the observed round-trip error, over a sweep of distances ---------
@pytest.mark.parametrize("n", [3, 4, 5, 8])
@pytest.mark.parametrize("alpha", [1e-12, 1e-8])
def test_estimated_error_is_within_an_order_of_magnitude_of_the_round_trip(rng, n, alpha):
    for distance in np.logspace(-3, 6, 10):
        q = lateral_poses(rng, alpha, distance, 48)
        for k in shadow_branches(n):
            with warnings.catch_warnings(record=True) as rec:
                warnings.simplefilter("always")
                v = dc.cayley_inverse(q, n, k)
            (w,) = [w.message for w in rec if issubclass(w.category, dc.IllConditionedBranchWarning)]
            dp, dr = miss(q, v, n)
            assert np.max(dr) < EXACT  # the rotation is fine: only the translation suffers
            # the closed form: κ = n|sin 2β_k|·axis distance/max(1, ‖p‖), the axis distance
            # being ‖p⊥‖/(2 sin(α/2)); |Δp| ≈ ε κ max(1, ‖p‖)
            axis_distance = distance / (2 * np.sin(alpha / 2))
            sin2b = abs(np.sin(2 * (alpha / 2 + k * np.pi) / n))
            kappa_ref = n * sin2b * axis_distance / max(1.0, distance)
            err_ref = EPS * n * sin2b * axis_distance
            assert w.condition == pytest.approx(kappa_ref, rel=CONDITION_FORMULA)
            assert w.position_error == pytest.approx(err_ref, rel=CONDITION_FORMULA)
            kappa, err = dc.cayley_condition(v, n)  # per pose, from the coordinates alone
            np.testing.assert_allclose(kappa, kappa_ref, rtol=CONDITION_FORMULA)
            np.testing.assert_allclose(err, err_ref, rtol=CONDITION_FORMULA)
            ratio = dp.max() / w.position_error
            assert 1 / CONDITION_ESTIMATE_FACTOR < ratio < CONDITION_ESTIMATE_FACTOR, (distance, k)
            # and no pose misses by more than the factor times its own estimate
            assert np.all(dp < CONDITION_ESTIMATE_FACTOR * err), (distance, k)


@pytest.mark.parametrize("n", [3, 5, 7])
@pytest.mark.parametrize("deficit", [1e-12, 1e-8])
def test_singular_shadow_near_a_half_turn_with_a_pitch(rng, n, deficit):
    """Branch (n − 1)/2 of odd n near α = π: ‖v‖ ≈ 2n/δ and the dual part's along-axis
    component ≈ sec²β·d/2n swamps the axis moment; κ ≈ 2|d|/(δ max(1, ‖p‖)), δ = π − α."""
    k = (n - 1) // 2
    for pitch in np.logspace(-3, 6, 10):
        u = rng.normal(size=(48, 3))
        u /= np.linalg.norm(u, axis=-1, keepdims=True)
        p = pitch * u + np.cross(u, rng.normal(size=(48, 3)))  # pitch along the axis, offset across
        r = np.concatenate([np.full((48, 1), np.sin(deficit / 2)), np.cos(deficit / 2) * u], -1)
        q = DualQuaternion.from_rotation_translation(r, p)
        with pytest.warns(dc.IllConditionedBranchWarning, match="singular angle π") as rec:
            v = dc.cayley_inverse(q, n, k)
        w = rec[0].message
        dp, dr = miss(q, v, n)
        assert np.max(dr) < EXACT
        ratio = dp.max() / w.position_error
        assert 1 / CONDITION_ESTIMATE_FACTOR < ratio < CONDITION_ESTIMATE_FACTOR, pitch
        _, err = dc.cayley_condition(v, n)
        assert np.all(dp < CONDITION_ESTIMATE_FACTOR * err), pitch
        kappa_ref = 2 * pitch / (deficit * np.maximum(1.0, np.linalg.norm(p, axis=-1)))
        assert 1 / CONDITION_ESTIMATE_FACTOR < w.condition / kappa_ref.max() < CONDITION_ESTIMATE_FACTOR


# --- (c) well-conditioned shadows stay silent ---------------------------------------------------
@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 8, 12])
def test_well_conditioned_shadows_do_not_warn(rng, n):
    """Moderate angles near the origin; small angles whose axis passes near the origin (the
    error is ε n|sin 2β|·distance, so a pure rotation about an axis through 0 is exact); screws
    along their axis."""
    r = rng.normal(size=(400, 4))
    r /= np.linalg.norm(r, axis=-1, keepdims=True)
    angle = 2 * np.arccos(np.minimum(np.abs(r[:, 0]), 1.0))
    r = r[(angle > 0.05) & (angle < np.pi - 0.05)]
    moderate = DualQuaternion.from_rotation_translation(r, 2.0 * rng.normal(size=(len(r), 3)))
    u = np.array([0.3, -0.2, 0.9]) / np.linalg.norm([0.3, -0.2, 0.9])
    small = []
    for alpha in (1e-12, 1e-6, 1e-3):
        rot = np.concatenate([[np.cos(alpha / 2)], np.sin(alpha / 2) * u])
        for p in (np.zeros(3), 2.5 * u, -1e6 * u):
            small.append(DualQuaternion.from_rotation_translation(rot, p))
    # small angle, axis 1 m from the origin: p = (I − Q)c, ‖p‖ ≈ α
    c = np.cross(u, [1.0, 0, 0])
    c /= np.linalg.norm(c)
    for alpha in (1e-12, 1e-6):
        s = np.sin(alpha)
        p = -(s * np.cross(u, c) + (1 - np.cos(alpha)) * np.cross(u, np.cross(u, c)))
        small.append(DualQuaternion.from_rotation_translation(
            np.concatenate([[np.cos(alpha / 2)], np.sin(alpha / 2) * u]), p))
    q = DualQuaternion.concatenate([moderate] + [x[None] for x in small])
    with warnings.catch_warnings():
        warnings.simplefilter("error", dc.IllConditionedBranchWarning)
        for k in shadow_branches(n):
            v = dc.cayley_inverse(q, n, k)
            kappa, _ = dc.cayley_condition(v, n)
            assert np.all(kappa <= dc.SHADOW_CONDITION_LIMIT)
            dp, dr = miss(q, v, n)  # and the round trip is as accurate as the principal branch
            scale = np.maximum(1.0, np.linalg.norm(q.translation(), axis=-1))
            assert np.max(dp / scale) < CAYLEY_POSE and np.max(dr) < CAYLEY_POSE
        dc.cayley_branches(q, n)  # every branch at once: silent too


# --- (d) the automatic branch never warns, and is accurate, on the hard cases -------------------
def hard_poses(rng):
    u = rng.normal(size=(6, 3))
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    rows, trans = [], []
    for axis in u:
        halves = [(np.cos(a / 2), np.sin(a / 2)) for a in (0.0, 1e-15, 1e-12, 1e-9, 1e-6)]
        halves += [(np.sin(d / 2), np.cos(d / 2)) for d in (0.0, 1e-12, 1e-9, 1e-6)]  # α → π
        for c, s in halves:
            for p in (np.zeros(3), np.cross(axis, [1.0, 0, 0]), 1e6 * np.cross(axis, [0, 1.0, 0]),
                      [0.4, -1.2, 0.7]):
                rows.append(np.concatenate([[c], s * axis]))
                trans.append(np.asarray(p, float))
    q = DualQuaternion.from_rotation_translation(np.array(rows), np.array(trans))
    # pure translations: real part 1 (the rotation is the identity), dual part pure
    t = DualQuaternion.from_rotation_translation(np.tile([1.0, 0, 0, 0], (5, 1)),
                                                 rng.normal(size=(5, 3)) * [[1], [1e-9], [1e3], [1e6], [0]])
    # products whose real scalar part is negative, and the negated representatives
    a = lateral_poses(rng, 2.9, 1.5, 20)
    prod = a * lateral_poses(rng, 2.8, 0.5, 20)
    assert np.any(prod.real[:, 0] < 0)
    return DualQuaternion.concatenate([q, t, prod, -q, -prod])


@pytest.mark.parametrize("n", range(1, 13))
def test_auto_and_principal_branches_never_warn_on_hard_cases(rng, n):
    q = hard_poses(rng)
    if n == 1:  # the Gibbs vector has no finite coordinates at half-turns
        w = np.abs(q.canonical().real[:, 0])
        q = q[w > 1e-7]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for branch in ("auto", 0):
            v = dc.cayley_inverse(q, n, branch)
            if n > 1:  # κ₀ ≤ 1 + π/2 (docs/maths.md §3.10); the Gibbs vector has no bound
                kappa, _ = dc.cayley_condition(v, n)
                assert np.all(kappa <= (1 + np.pi / 2) * (1 + 1e-12))
            back = dc.cayley(v, n)
            sign = np.where(np.einsum("...i,...i->...", back.real, q.real) < 0, -1.0, 1.0)[..., None]
            dr = np.abs(sign * back.real - q.real).max(-1)
            dd = np.abs(sign * back.dual - q.dual).max(-1) / np.maximum(1.0, np.abs(q.dual).max(-1))
            if n == 1:  # the Gibbs chart itself is ill-conditioned near half-turns
                dd = dd * np.minimum(1.0, dc.cayley_margin(v, 1))
                dr = dr * np.minimum(1.0, dc.cayley_margin(v, 1))
            assert np.max(np.maximum(dr, dd)) < CAYLEY_POSE


# --- the other ways to shadow coordinates -----------------------------------------------------------
def test_shadow_relation_and_all_branches_warn_alike(rng):
    q = lateral_poses(rng, 1e-10, 3.0, 4)
    v0 = dc.cayley_inverse(q, 3, 0)
    with pytest.warns(dc.IllConditionedBranchWarning, match=r"shadow: .*condition number") as rec:
        s = dc.shadow(v0, 3, 1)
    assert rec[0].filename == __file__
    kappa, _ = dc.cayley_condition(s, 3)
    assert rec[0].message.condition == pytest.approx(kappa.max(), rel=CONDITION_FORMULA)
    with pytest.warns(dc.IllConditionedBranchWarning, match=r"cayley_branches: branch [12]"):
        dc.cayley_branches(q, 3)
    with pytest.warns(dc.IllConditionedBranchWarning, match="cayley_inverse"):
        dc.Cayley(3).from_dual_quaternion(q, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("error", dc.IllConditionedBranchWarning)
        dc.shadow(v0, 4, 2)  # S_{n/2}: the quarter-period map, well conditioned at α → 0
        dc.Cayley(3).from_dual_quaternion(q, "auto")


def test_condition_of_coordinates_checks_its_arguments():
    with pytest.raises(TypeError, match="DualVector"):
        dc.cayley_condition(np.zeros(3), 3)
    with pytest.raises(ValueError, match="integer ≥ 1"):
        dc.cayley_condition(dc.cayley_inverse(DualQuaternion.identity(), 2), 0)
