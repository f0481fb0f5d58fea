"""The cross-check engine behind ``dualkin validate`` (issue 5).

It runs on a representative subset here (the closing note of issue 5 has the table of
``dualkin validate --all``): a fixed-base arm, a mimic variant, floating bases, the
all-joints model; and it must be able to fail.

Issue 7: validation is chunked (the compiled kernel through the chunked driver, Pinocchio
chunk by chunk), so that the chunking changes nothing, every chunk is compared, the
Jacobians are checked on a mixed subset, and memory does not grow with the samples.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from tolerances import FK_BATCH, FK_PLACEMENT, FK_VELOCITY

from dualkin.bridge import validate as V
from dualkin.robots import example_names, load


@pytest.mark.parametrize(
    "label,mimic,samples",
    [
        ("panda", False, 100),
        ("ur5", False, 100),
        ("panda", True, 100),
        ("solo12", False, 100),
        ("all_joints", False, 100),
        ("talos_legs", True, 30),
        ("spherical", False, 100),
    ],
)
def test_representative_robots_pass(label, mimic, samples):
    rep = V.validate_robot(label, mimic=mimic, samples=samples)
    assert rep.status == "ok", rep.reason
    assert rep.passed
    assert rep.samples == samples
    assert rep.group_error("placement") <= FK_PLACEMENT
    assert rep.group_error("twist") <= FK_VELOCITY
    assert rep.group_error("jacobian") <= FK_VELOCITY
    assert set(rep.errors) == {k for ks in V._GROUP.values() for k in ks}
    assert rep.placement_tol == FK_PLACEMENT and rep.velocity_tol == FK_VELOCITY


def test_numpy_reference_passes_on_every_joint_kind():
    """backend="numpy" checks the numpy reference (the default checks the kernel)."""
    rep = V.validate_robot("all_joints", samples=40, backend="numpy")
    assert rep.status == "ok" and rep.backend == "numpy", rep.reason


def test_validation_can_fail(monkeypatch):
    """A 1e-9 error in the placements is caught (the comparison is not vacuous)."""
    from dualkin.bridge import result

    real = result.Placements.homogeneous

    def broken(self):
        H = real(self)
        return H + 1e-9 * (np.arange(H.size).reshape(H.shape) % 3 == 1)

    monkeypatch.setattr(result.Placements, "homogeneous", broken)
    rep = V.validate_robot("ur5", samples=5, jacobians=False)
    assert rep.status == "FAIL" and not rep.passed
    assert "oMi" in rep.reason and "exceeds tolerance" in rep.reason


def test_tight_tolerance_fails_loose_passes():
    model = load("ur5", geometry=False).model
    assert V.validate_model(model, "ur5", samples=5, velocity_tol=0.0).status == "FAIL"
    assert V.validate_model(model, "ur5", samples=5, velocity_tol=1e-3).status == "ok"


def test_cassie_is_skipped_with_the_reason():
    rep = V.validate_robot("cassie")
    assert rep.status == "skipped" and rep.passed
    assert "SDF" in rep.reason


def test_unbuildable_mimic_variant_is_skipped():
    rep = V.validate_robot("talos_full", mimic=True, samples=2)
    assert rep.status == "skipped"
    assert "mimicked joint to come first" in rep.reason


def test_unknown_robot_raises_with_close_matches():
    with pytest.raises(ValueError, match="close matches: panda"):
        V.validate_robot("pandaa")


def test_targets_cover_every_robot():
    targets = V.validation_targets()
    names = {n for n, m in targets if not m}
    assert set(example_names()) <= names and "cassie" in names
    assert {
        "planar",
        "floating",
        "continuous_chain",
        "prismatic_chain",
        "spherical",
        "mimic",
        "all_joints",
    } <= names
    mimics = {n for n, m in targets if m}
    assert {"panda", "talos", "baxter", "pr2", "mimic"} <= mimics
    assert len(targets) == len(set(targets))


def test_table_and_json(tmp_path):
    reps = [V.validate_robot("ur5", samples=3), V.validate_robot("cassie")]
    table = V.format_table(reps)
    lines = table.splitlines()
    assert lines[0].split()[:2] == ["robot", "status"]
    assert lines[1].startswith("ur5") and " ok " in lines[1]
    assert lines[2].startswith("cassie") and "skipped" in lines[2]
    assert lines[-1] == "2 models: 1 ok, 0 FAIL, 1 skipped, 0 error"
    path = tmp_path / "v.json"
    V.write_json(reps, path)
    data = json.loads(path.read_text())
    assert data[0]["name"] == "ur5" and data[0]["passed"] is True
    assert data[0]["max_errors"]["placement"] <= FK_PLACEMENT
    assert data[1]["status"] == "skipped"


def test_bad_samples():
    with pytest.raises(ValueError, match="samples"):
        V.validate_model(load("ur5", geometry=False).model, samples=0)


# --- issue 7: chunked validation ----------------------------------------------------------
@pytest.fixture(scope="module")
def panda_model():
    return load("panda", geometry=False).model


def _perturbed(model, joint: int, dx: float):
    """A copy of ``model`` whose joint ``joint`` is moved by ``dx`` along x in its parent."""
    import pinocchio as pin

    bad = pin.Model(model)
    M = bad.jointPlacements[joint]
    M.translation = M.translation + np.array([dx, 0.0, 0.0])
    bad.jointPlacements[joint] = M
    return bad


def test_samples_do_not_depend_on_the_chunking(panda_model):
    """Any split of the rows draws the same samples; up to a block, the historical draw."""
    from dualkin.robots import random_configurations, random_velocities

    n = 2 * V.SAMPLE_BLOCK + 123
    whole = V._Samples(panda_model, n, 3, True).rows(0, n)
    parts = V._Samples(panda_model, n, 3, True)
    cuts = [0, 1, 1000, V.SAMPLE_BLOCK + 1, n - 5, n]
    got = [parts.rows(a, b) for a, b in zip(cuts[:-1], cuts[1:])]
    np.testing.assert_array_equal(np.concatenate([g[0] for g in got]), whole[0])
    np.testing.assert_array_equal(np.concatenate([g[1] for g in got]), whole[1])
    # rows [0, n - n//2) inside the limits, the rest drawn in the widened ranges
    lo, hi = panda_model.lowerPositionLimit, panda_model.upperPositionLimit
    k_in = n - n // 2
    inside = np.all((whole[0] >= lo) & (whole[0] <= hi), axis=1)
    assert inside[:k_in].all() and not inside[k_in:].all() and inside[k_in:].mean() < 0.5
    # K ≤ SAMPLE_BLOCK: exactly the draw of issue 5 (inside, outside, velocities)
    rng = np.random.default_rng(7)
    Q = np.concatenate([random_configurations(panda_model, 50, rng=rng),
                        random_configurations(panda_model, 50, rng=rng, outside_limits=True)])
    Vel = random_velocities(panda_model, 100, rng=rng)
    Q2, V2 = V._Samples(panda_model, 100, 7, True).rows(0, 100)
    np.testing.assert_array_equal(Q2, Q)
    np.testing.assert_array_equal(V2, Vel)


def test_chunk_size_does_not_change_the_errors(panda_model):
    kw = dict(samples=300, jacobian_samples=20, backend="numba")
    one = V.validate_model(panda_model, "panda", **kw)
    many = V.validate_model(panda_model, "panda", chunk_size=64, **kw)
    assert one.status == many.status == "ok"
    assert (one.chunks, many.chunks) == (1, 5) and many.chunk_size == 64
    assert one.backend == "numba" and one.jacobian_samples == 20
    assert set(many.errors) == set(one.errors) == {k for ks in V._GROUP.values() for k in ks}
    for k, e in one.errors.items():
        assert abs(many.errors[k] - e) <= FK_BATCH, k


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_corrupted_model_fails_in_every_chunking(panda_model, monkeypatch, backend):
    """dualkin sees joint 4 moved by 1e-8 m, Pinocchio the true model: placements FAIL."""
    bad = _perturbed(panda_model, 4, 1e-8)
    real = V.DualModel
    monkeypatch.setattr(V, "DualModel", lambda model, name=None: real(bad, name))
    reps = [
        V.validate_model(panda_model, "panda", samples=150, chunk_size=c, backend=backend,
                         jacobian_samples=10)
        for c in (None, 32)
    ]
    for rep in reps:
        assert rep.status == "FAIL" and "oMi" in rep.reason and "oMf" in rep.reason
        assert 1e-9 < rep.errors["oMi"] <= 1.01e-8  # the offset, scaled by ≤ 1 m of lever
    assert reps[1].chunks == 5
    for k, e in reps[0].errors.items():
        np.testing.assert_allclose(reps[1].errors[k], e, rtol=1e-6, atol=FK_BATCH, err_msg=k)


def test_a_wrong_kernel_result_in_any_chunk_fails(panda_model, monkeypatch):
    """One configuration (in the last, partial chunk) wrong in the kernel only: FAIL there,
    the numpy reference still passes; so the kernel is what is checked, every chunk."""
    from dualkin.bridge import engine

    n, target = 200, 190
    q_bad = V._Samples(panda_model, n, 0, True).rows(target, target + 1)[0][0]
    real = engine._packed

    def packed(dm):  # the model's FK kernel, wrapped to corrupt one configuration's result
        fk, *rest = real(dm)

        def wrong(b0, b1, q2, v2, ints, reals, units, tol, node_dq, node_tw, *more):
            out = fk(b0, b1, q2, v2, ints, reals, units, tol, node_dq, node_tw, *more)
            hit = np.flatnonzero(np.all(q2 == q_bad, axis=1))
            node_dq[5, 6, hit] += 1e-9  # a translation component of node 5
            if v2.size:
                node_tw[3, 1, hit] += 1e-6  # an angular-velocity component of node 3
            return out

        return (wrong, *rest)

    monkeypatch.setattr(engine, "_packed", packed)
    rep = V.validate_model(panda_model, "panda", samples=n, chunk_size=64, backend="numba",
                           jacobians=False)
    assert rep.status == "FAIL" and rep.chunks == 4
    assert rep.errors["oMi"] > FK_PLACEMENT and rep.errors["v_local"] > FK_VELOCITY
    assert "oMi" in rep.reason and "v_local" in rep.reason
    ok = V.validate_model(panda_model, "panda", samples=n, chunk_size=64, backend="numpy",
                          jacobians=False)
    assert ok.status == "ok" and ok.backend == "numpy"


def test_jacobians_on_a_mixed_subset(panda_model):
    assert V._jacobian_rows(40, 20, 7) == (4, 20)
    assert V._jacobian_rows(40, 20, 40) == (20, 20)  # all rows, in order
    assert V._jacobian_rows(40, 40, 7) == (7, 0)  # every row inside the limits
    inputs = V._Samples(panda_model, 40, 0, True)
    sub = V._SubsetSamples(inputs, 7)
    Q = inputs.rows(0, 40)[0]
    np.testing.assert_array_equal(np.concatenate([sub.q(0, 3), sub.q(3, 7)]),
                                  Q[[0, 1, 2, 3, 20, 21, 22]])
    rep = V.validate_model(panda_model, "panda", samples=40, jacobian_samples=7)
    assert rep.status == "ok" and rep.jacobian_samples == 7
    assert rep.group_error("jacobian") <= FK_VELOCITY
    assert V.validate_model(panda_model, samples=5, jacobian_samples=50).jacobian_samples == 5
    none = V.validate_model(panda_model, samples=5, jacobians=False)
    assert none.jacobian_samples == 0 and not any(k.startswith("J") for k in none.errors)


def test_corrupted_jacobian_is_caught_on_the_subset(panda_model, monkeypatch):
    from dualkin.bridge import result

    real = result.KinematicsResult.frame_jacobian
    monkeypatch.setattr(result.KinematicsResult, "frame_jacobian",
                        lambda self, f, r="local", form="array": real(self, f, r, form) * 1.001)
    rep = V.validate_model(panda_model, "panda", samples=50, jacobian_samples=4, chunk_size=16)
    assert rep.status == "FAIL" and "Jf_" in rep.reason and "J_local" not in rep.reason


def test_progress_callback_and_backend_errors(panda_model):
    calls = []
    V.validate_model(panda_model, samples=100, chunk_size=30, jacobian_samples=8,
                     progress=lambda done, total: calls.append((done, total)))
    assert calls[:4] == [(30, 108), (60, 108), (90, 108), (100, 108)]
    assert calls[-1] == (108, 108)
    with pytest.raises(ValueError, match="backend must be one of"):
        V.validate_model(panda_model, samples=2, backend="cuda")
    with pytest.raises(ValueError, match="chunk_size"):
        V.validate_model(panda_model, samples=2, chunk_size=0)
    with pytest.raises(ValueError, match="jacobian_samples"):
        V.validate_model(panda_model, samples=2, jacobian_samples=0)


def test_memory_does_not_grow_with_the_samples():
    """600 samples in chunks of 48: the traced peak stays near one chunk's worth.

    In one chunk the same run peaks at ≈ 21 MB (ur5: 7 joints, 22 frames, both sides'
    values and the temporaries); in chunks of 48, ≈ 3.5 MB (measured).
    """
    import tracemalloc

    model = load("ur5", geometry=False).model
    V.validate_model(model, samples=100, chunk_size=48, jacobians=False)  # imports, compilation
    tracemalloc.start()
    try:
        rep = V.validate_model(model, samples=600, chunk_size=48, jacobians=False)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert rep.status == "ok" and rep.chunks == 13
    assert peak < 8e6, peak


def test_table_keeps_its_columns_for_large_k():
    rep = V.ValidationReport(name="panda", nq=9, nv=9, njoints=10, nframes=26, samples=100,
                             errors={"oMi": 1e-15, "v_local": 1e-15})
    widths = set()
    for k, shown in [(100, "100"), (200_000, "200k"), (1_000_000, "1M"), (12_345_678, "12.3M")]:
        rep.samples = k
        row = V.format_row(rep, 12)
        assert row.split()[6] == shown
        widths.add(len(row))
    assert widths == {len(V.format_header(12))}
