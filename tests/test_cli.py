"""The ``dualkin`` command: ``fk`` and ``validate`` (issue 5), subcommand discovery."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import types

import numpy as np
import pytest
from tolerances import FK_PLACEMENT, FK_VELOCITY

from dualkin import cli, commands


def run(capsys, *argv):
    """(exit code, stdout, stderr) of ``dualkin *argv`` in this process (argparse's errors
    too are returned, not raised)."""
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def differences(out: str) -> dict[str, float]:
    block = out.split("Difference to Pinocchio (max abs)")[1].strip().splitlines()
    vals = {}
    for line in block:
        m = re.match(r"\s*(.+?)\s+([0-9.]+e[-+][0-9]+)$", line)
        if not m:
            break
        vals[m.group(1)] = float(m.group(2))
    return vals


def test_fk_default_is_panda_end_effector(capsys):
    code, out, err = run(capsys, "fk")
    assert code == 0, err
    assert "robot 'panda'" in out and "'panda_hand_tcp'" in out
    for section in (
        "Unit dual quaternion",
        "Orthogonal dual tensor",
        "Mozzi–Chasles",
        "Cayley-3 coordinates",
    ):
        assert section in out
    assert "branch='auto'" in out
    d = differences(out)
    assert len(d) == 4 and max(d.values()) <= FK_PLACEMENT


def test_fk_options(capsys):
    code, out, err = run(
        capsys, "fk", "solo12", "--q", "random", "--v", "random", "--n", "4", "--frame", "FL_FOOT"
    )
    assert code == 0, err
    assert "'FL_FOOT'" in out and "k = 3:" in out and "Cayley-4 rates" in out
    assert max(differences(out).values()) <= FK_PLACEMENT
    diffs = [float(x) for x in re.findall(r"diff ([0-9.]+e[-+][0-9]+)", out)]
    assert len(diffs) == 3 and max(diffs) <= FK_VELOCITY
    code, out, err = run(capsys, "fk", "ur5", "--q", "0", "0.1", "0.2", "0.3", "0.4", "0.5")
    assert code == 0 and "command line" in out
    code, out, err = run(capsys, "fk", "ur5", "--q", "0,0.1,0.2,0.3,0.4,0.5", "--frame", "3")
    assert code == 0 and "frame 3 " in out


def test_fk_non_unit_quaternion_warns(capsys):
    q = ["0", "0", "0.3", "0", "0", "0", "2"] + ["0.1"] * 12
    code, out, err = run(capsys, "fk", "solo12", "--q", *q)
    assert code == 0
    assert "warning:" in out and "normalised" in out
    assert max(differences(out).values()) <= FK_PLACEMENT


@pytest.mark.parametrize(
    "argv,message",
    [
        (["fk", "pandaa"], "^argument robot: unknown robot name 'pandaa' .*close matches: panda"),
        (["fk", "panda", "--frame", "panda_hand_tpc"],
         "^argument --frame: robot 'panda' has no frame named 'panda_hand_tpc'; close matches:"
         " panda_hand_tcp"),
        (["fk", "panda", "--q", "1", "2"],
         r"^argument --q: needs 9 numbers \(nq = 9 for robot 'panda'\), got 2$"),
        (["fk", "panda", "--q", "a", "b"], "^argument --q: expected 9 numbers"),
        (["fk", "panda", "--q", "nan", "0", "0", "0", "0", "0", "0", "0", "0"],
         "^argument --q: must be finite"),
        (["fk", "panda", "--v", "1"], r"^argument --v: needs 9 numbers \(nv = 9"),
        (["fk", "panda", "--n", "0"], "^argument --n: expected a positive integer, got 0$"),
        (["validate", "pandaa"], "^argument ROBOT: unknown robot name 'pandaa' .*panda"),
        (["validate", "--all", "panda"], "^argument --all: not allowed with argument ROBOT"),
        (["validate", "--samples", "0"], "^argument --samples: expected a positive integer"),
        (["validate", "--jacobian-samples", "0"], "^argument --jacobian-samples: expected a"),
        (["validate", "--chunk-size", "0"], "^argument --chunk-size: expected a positive"),
    ],
)
def test_bad_input_exit_code_2(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2
    prefix = f"dualkin {argv[0]}: error: "
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(prefix), err  # one line, no usage block
    assert re.search(message, lines[0][len(prefix):]), err


def test_validate_rows_and_json(capsys, tmp_path):
    path = tmp_path / "out.json"
    code, out, err = run(
        capsys, "validate", "ur5", "mimic+mimic", "cassie", "--samples", "10", "--json", str(path)
    )
    assert code == 0, out + err
    lines = out.splitlines()
    assert lines[0].startswith("robot")
    assert lines[1].startswith("ur5 ") and " ok " in lines[1]
    assert lines[2].startswith("mimic+mimic ") and " ok " in lines[2]
    assert lines[3].startswith("cassie ") and "skipped" in lines[3]
    assert "3 models: 2 ok, 0 FAIL, 1 skipped, 0 error" in out
    data = json.loads(path.read_text())
    assert [d["name"] for d in data] == ["ur5", "mimic+mimic", "cassie"]


def test_validate_exit_code_1_on_failure(capsys, monkeypatch):
    from dualkin.bridge import result

    real = result.Twists.vector6
    monkeypatch.setattr(result.Twists, "vector6", lambda self: real(self) * (1 + 1e-6))
    code, out, err = run(capsys, "validate", "ur5", "--samples", "3", "--no-jacobians")
    assert code == 1
    assert "FAIL" in out


def test_validate_progress_bar_only_when_asked(capsys):
    """stderr is not a terminal under pytest: no bar unless --progress; the table is unchanged."""
    argv = ["validate", "ur5", "--samples", "300", "--chunk-size", "100",
            "--jacobian-samples", "5"]
    code, out, err = run(capsys, *argv, "--progress")
    assert code == 0, out + err
    assert "ur5" in err and "cfg" in err and "%|" in err  # tqdm's bar, on stderr
    assert "%|" not in out and out.splitlines()[1].startswith("ur5 ")
    assert "in chunks of ≤ 100 configurations" in out
    assert "Jacobians on the first min(K, 5) samples" in out
    for extra in ([], ["--no-progress"]):
        code, out2, err = run(capsys, *argv, *extra)
        assert code == 0 and "%|" not in err and "cfg" not in err
        assert out2.splitlines()[0] == out.splitlines()[0]


def test_validate_backend_option(capsys):
    code, out, err = run(capsys, "validate", "ur5", "--samples", "20", "--backend", "numpy",
                         "--no-jacobians")
    assert code == 0, out + err
    assert "dual side: numpy reference" in out and "Jacobians not checked" in out
    code, out, err = run(capsys, "validate", "ur5", "--samples", "20", "--backend", "numba")
    assert code == 0 and "dual side: numba kernel" in out
    code, out, err = run(capsys, "validate", "--backend", "cuda")
    assert code == 2 and "argument --backend: invalid choice: 'cuda'" in err


def test_no_command_prints_help(capsys):
    code, out, err = run(capsys)
    assert code == 2 and "fk" in out and "validate" in out
    code, out, err = run(capsys, "fk", "--help")  # returned, not raised as SystemExit
    assert code == 0 and "--precision" in out and err == ""


def test_subcommands_are_discovered(monkeypatch):
    names = [m.NAME for m in commands.discover()]
    assert names[:2] == ["fk", "validate"]
    fake = types.ModuleType("dualkin.commands.fake")
    fake.NAME, fake.HELP, fake.ORDER = "fake", "a plugged-in subcommand", 5
    fake.add_arguments = lambda p: p.add_argument("--x", type=int, default=1)
    fake.run = lambda args: args.x + 40
    real = commands.discover
    monkeypatch.setattr(commands, "discover", lambda: [fake] + real())
    assert cli.main(["fake", "--x", "2"]) == 42
    assert "a plugged-in subcommand" in cli.build_parser().format_help()


def test_python_dash_m_entry_point():
    proc = subprocess.run(
        [sys.executable, "-m", "dualkin", "fk", "ur5", "--q", "neutral"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "robot 'ur5'" in proc.stdout and "(neutral)" in proc.stdout
    assert np.isfinite(max(differences(proc.stdout).values()))


def test_fk_shows_ill_conditioned_branches_in_its_table(capsys, monkeypatch):
    """A shadow branch that warns (IllConditionedBranchWarning) is marked in the table with
    its κ and expected miss, left out of the Pinocchio comparison, and nothing goes to
    stderr; panda's default pose prints no warning at all."""
    import warnings

    import dualkin.cayley as cay

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code, out, err = run(capsys, "fk", "panda")
    assert code == 0 and err == "", err

    real = cay.cayley_inverse

    def flagged(q, n, branch=0, **kw):
        v = real(q, n, branch, **kw)
        if branch == 2:
            warnings.warn(cay.IllConditionedBranchWarning("test", 3.0e9, 7.0e-7, (), 2, n),
                          stacklevel=2)
        return v

    monkeypatch.setattr(cay, "cayley_inverse", flagged)
    code, out, err = run(capsys, "fk", "ur5", "--n", "3")
    assert code == 0 and err == "", err
    assert re.search(r"k = 2: .*\n\s+ill-conditioned: κ = 3\.0e\+09, cay\(v_2\) misses the pose"
                     r" by ≈ 7\.0e-07 m", out), out
    assert "well-conditioned branches" in out


def test_ik_solves_a_target_judged_by_pinocchio(capsys, tmp_path):
    """dualkin ik: one XYZQUAT target (the FK of a random configuration by Pinocchio), and a
    file of N targets with --out; the returned q are judged by Pinocchio's FK."""
    import pinocchio as pin

    from dualkin.robots import load

    model = load("ur5", geometry=False).model
    data = model.createData()
    fid = model.getFrameId("tool0")
    rng = np.random.default_rng(4)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    Q = lo + rng.random((12, model.nq)) * (hi - lo)
    poses = []
    for q in Q:
        pin.framesForwardKinematics(model, data, q)
        poses.append(data.oMf[fid].copy())
    target = [f"{x:.17g}" for x in pin.SE3ToXYZQUAT(poses[0])]
    code, out, err = run(capsys, "ik", "ur5", "--frame", "tool0", "--target", *target,
                         "--precision", "16")
    assert code == 0, err
    q = np.array([float(x) for x in re.search(r"q = \[(.*)\]", out).group(1).split(",")])
    pin.framesForwardKinematics(model, data, q)
    assert np.linalg.norm(data.oMf[fid].translation - poses[0].translation) < 1e-8
    assert "solved in" in out and "pose error by Pinocchio's FK" in out

    np.save(tmp_path / "poses.npy", np.array([M.homogeneous for M in poses]))
    code, out, err = run(capsys, "ik", "ur5", "--frame", "tool0", "--targets",
                         str(tmp_path / "poses.npy"), "--out", str(tmp_path / "q.npy"))
    assert code == 0, err
    assert "solved 12 of 12" in out
    sol = np.load(tmp_path / "q.npy")
    assert sol.shape == (12, model.nq) and np.all(sol >= lo) and np.all(sol <= hi)
    for q, M in zip(sol, poses):
        pin.framesForwardKinematics(model, data, q)
        assert np.linalg.norm(pin.log6(M.actInv(data.oMf[fid])).vector) < 1e-8


def test_ik_unreachable_target_exits_1(capsys):
    code, out, err = run(capsys, "ik", "ur5", "--frame", "tool0", "--target", "5", "0", "0",
                         "0", "0", "0", "1", "--restarts", "0", "--max-iterations", "20")
    assert code == 1 and "NOT solved" in out


def test_ik_bench_prints_both_solvers(capsys):
    code, out, err = run(capsys, "ik", "ur5", "--bench", "--bench-targets", "20",
                         "--max-iterations", "50")
    assert code == 0, err
    assert re.search(r"dualkin\.ik, restarts ≤ 5 +\d+\.\d\d%", out), out
    assert re.search(r"Pinocchio recipe, restarts ≤ 39 +\d+\.\d\d%", out), out
    assert "throughput ratio" in out
