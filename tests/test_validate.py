"""The cross-check engine behind ``dualkin validate`` (issue 5).

It runs on a representative subset here (the closing note of issue 5 has the table of
``dualkin validate --all``): a fixed-base arm, a mimic variant, floating bases, the
all-joints model; and it must be able to fail.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from tolerances import FK_PLACEMENT, FK_VELOCITY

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


def test_validation_can_fail(monkeypatch):
    """A 1e-9 error in the placements is caught (the comparison is not vacuous)."""
    from dualkin.bridge import fk

    real = fk.Placements.homogeneous

    def broken(self):
        H = real(self)
        return H + 1e-9 * (np.arange(H.size).reshape(H.shape) % 3 == 1)

    monkeypatch.setattr(fk.Placements, "homogeneous", broken)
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
