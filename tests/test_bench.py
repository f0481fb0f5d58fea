"""dualkin.bridge.bench and ``dualkin bench`` on tiny inputs: shapes of what they return.

No timing is asserted (benchmarks/README.md: the machine is shared and noisy).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("numba")
from dualkin.bridge import bench  # noqa: E402
from dualkin.cli import main  # noqa: E402

N = 64
SUMMARY = ("ratio", "ratio_min", "ratio_max", "ratio_best")


def _positive(row, keys):
    for k in keys:
        assert isinstance(row[k], float) and math.isfinite(row[k]) and row[k] > 0, (k, row[k])


def test_alternated_times_each_pair_once_per_round():
    calls = []
    out = bench.alternated({"x": (lambda: calls.append("a"), lambda: calls.append("b"))},
                           rounds=3, min_time=0.0)
    ta, tb, number = out["x"]
    assert ta.shape == tb.shape == (3,) and number == 1
    assert calls == ["a", "b"] * 6  # warm-up twice, calibration once, then a, b alternated


def test_fk_rows():
    rows = bench.fk_rows(("panda",), (N,), rounds=1)
    assert len(rows) == 1
    r = rows[0]
    assert (r["robot"], r["N"], r["njoints"]) == ("panda", N, 9)
    assert r["threads"] >= 1
    _positive(r, ["pin_q_ns", "pin_qv_ns"])
    for case in bench.FK_CASES:
        _positive(r, [f"{case}_pin_ns", f"{case}_dual_ns"] + [f"{case}_{k}" for k in SUMMARY])
        assert r[f"{case}_rounds"] == 1 and r[f"{case}_number"] >= 1


def test_latency_rows():
    rows = bench.latency_rows("panda", sizes=(1, 8), rounds=1, min_time=0.001)
    assert [(r["N"], r["v"]) for r in rows] == [(1, False), (1, True), (8, False), (8, True)]
    for r in rows:
        _positive(r, ["pin_us", "dual_us", *SUMMARY])


def test_jacobian_rows():
    rows = bench.jacobian_rows(("panda",), n=N, rounds=1)
    assert [r["what"] for r in rows] == ["joint_jacobians", "frame LOCAL", "frame WORLD",
                                         "frame LOCAL_WORLD_ALIGNED"]
    for r in rows:
        assert (r["robot"], r["N"], r["frame"]) == ("panda", N, "panda_hand_tcp")
        _positive(r, ["pin_ns", "dual_ns", *SUMMARY])


def test_cayley_rows():
    (r,) = bench.cayley_rows("panda", n=N, rounds=1)
    assert (r["robot"], r["N"], r["order"], r["joints"]) == ("panda", N, 3, 10)
    _positive(r, ["fk_ns", "cayley_ns", "multiple", "multiple_min", "multiple_max",
                  "multiple_best"])


def test_agreement_rows():
    rows = bench.agreement_rows([("panda", False), ("all_joints", False), ("no such", False)],
                                samples=8)
    assert [r["status"] for r in rows] == ["ok", "ok", "skipped"]
    for r in rows[:2]:
        assert set(r) >= {"model", "nq", "nodes", "placements", "twists", "max"}
        assert 0.0 <= r["max"] < 1e-9  # the two backends agree (not a timing)
    assert rows[2]["reason"]


def test_tangent_rows():
    rows = bench.tangent_rows(N, rounds=1, operators=("dcay", "dexp"))
    assert [r["operator"] for r in rows] == ["dcay", "dexp"]
    assert rows[1]["peer"] == "pin.Jexp6" and "peer" not in rows[0]
    for r in rows:
        _positive(r, ["fast_ns", "reference_ns"])


@pytest.mark.slow
def test_compile_seconds():
    r = bench.compile_seconds(n=N)
    assert r["robot"] == "panda" and r["N"] == N
    _positive(r, ["compile_s", "cache_load_s", "second_call_s", "import_and_setup_s"])


def test_cli_bench_runs(capsys, tmp_path):
    out = tmp_path / "bench.json"
    assert main(["bench", "panda", "--sizes", str(N), "--rounds", "1", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    for title in ("FK of every joint", "latency", "Jacobians", "Cayley-3"):
        assert title in text
    report = json.loads(out.read_text())
    assert {"fk", "latency", "jacobians", "cayley", "machine", "warm_up_seconds"} <= set(report)
    assert [r["robot"] for r in report["jacobians"]] == ["panda"] * 4 + ["talos_full"] * 4
    assert np.isfinite(report["fk"][0]["data_q_ratio"])


@pytest.mark.parametrize("argv", [["nobody"], ["panda", "--sizes", "0"],
                                  ["panda", "--rounds", "0"]])
def test_cli_bench_usage_errors(argv, capsys):
    assert main(["bench", *argv]) == 2
    assert "error" in capsys.readouterr().err
