"""Issue 18: no traceback for a user's typo. Every subcommand × every kind of bad argument it
has ends with exit code 2 and exactly one line on stderr naming the argument, found before
any work starts (nothing on stdout); Ctrl-C ends any subcommand with 130 and one line.

The sweep runs the real entry point (``python -m dualkin``) in subprocesses, two at a time.
Kinds of bad input: unknown robot, unknown frame, wrong number of q (v) values, non-numeric
q (v), negative or zero counts, unwritable output path, unknown option. A subcommand without
such an argument has no row for it (``compile`` takes no option at all).
"""

from __future__ import annotations

import os
import signal
import subprocess
import uuid
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from viz_helpers import dualkin_command, env_with_src, kill_all, marked_processes, wait_no_marked

from dualkin import cli, commands

pytest.importorskip("pinocchio")

NO_DIR = "/nonexistent-dualkin-dir"
A_DIR = str(Path(__file__).resolve().parent)  # a directory given as an output file

#: (subcommand, extra argv, the argument the error must name; None: argparse's
#: "unrecognized arguments" line). ``{html}`` is a writable HTML path, so that a view that
#: wrongly got past its checks writes a file and exits instead of serving.
SWEEP = [
    # unknown robot (and a robot path that does not exist)
    ("fk", ["no_such_robot"], "robot"),
    ("fk", ["/no/such/robot.urdf"], "robot"),
    ("validate", ["no_such_robot"], "ROBOT"),
    ("validate", ["no_such_robot+mimic"], "ROBOT"),
    ("bench", ["no_such_robot"], "ROBOT"),
    ("bench", ["--jacobian-robots", "no_such_robot"], "--jacobian-robots"),
    ("view", ["no_such_robot", "--html", "{html}"], "robot"),
    # unknown frame: a name, a negative index, an index past the end
    ("fk", ["panda", "--frame", "nope"], "--frame"),
    ("fk", ["panda", "--frame", "-1"], "--frame"),
    ("fk", ["panda", "--frame", "26"], "--frame"),
    ("view", ["planar", "--frame", "nope", "--html", "{html}"], "--frame"),
    ("view", ["planar", "--frame", "-1", "--html", "{html}"], "--frame"),
    ("view", ["planar", "--frame", "999", "--html", "{html}"], "--frame"),
    # wrong number of q / v values
    ("fk", ["panda", "--q", "1", "2"], "--q"),
    ("fk", ["panda", "--v", "1"], "--v"),
    ("view", ["planar", "--q", "1", "2", "--html", "{html}"], "--q"),
    ("view", ["planar", "--v", "1", "--html", "{html}"], "--v"),
    # non-numeric (or non-finite) q / v
    ("fk", ["panda", "--q", "a", "b"], "--q"),
    ("fk", ["panda", "--q", *["inf"] * 9], "--q"),
    ("fk", ["panda", "--v", "x"], "--v"),
    ("view", ["planar", "--q", "a", "--html", "{html}"], "--q"),
    ("view", ["planar", "--v", "x", "--html", "{html}"], "--v"),
    ("view", ["--amplitude", "nan", "--html", "{html}"], "--amplitude"),
    # key frames of view: a missing file, a file of the wrong width
    ("view", ["planar", "--trajectory", "/no/such/traj.npy", "--html", "{html}"],
     "--trajectory"),
    ("view", ["planar", "--trajectory", "{traj}", "--html", "{html}"], "--trajectory"),
    # negative, zero or non-integer counts (and seeds, digits, sizes)
    ("fk", ["--n", "0"], "--n"),
    ("fk", ["--n", "-2"], "--n"),
    ("fk", ["--n", "two"], "--n"),
    ("fk", ["--precision", "-1"], "--precision"),
    ("fk", ["--seed", "-5", "--q", "random"], "--seed"),
    ("validate", ["--samples", "0"], "--samples"),
    ("validate", ["--samples", "-10"], "--samples"),
    ("validate", ["--samples", "1.5"], "--samples"),
    ("validate", ["--jacobian-samples", "0"], "--jacobian-samples"),
    ("validate", ["--chunk-size", "0"], "--chunk-size"),
    ("validate", ["--chunk-size", "-1"], "--chunk-size"),
    ("validate", ["--seed", "-1"], "--seed"),
    ("bench", ["--sizes", "0"], "--sizes"),
    ("bench", ["--sizes", "1000", "-5"], "--sizes"),
    ("bench", ["--rounds", "0"], "--rounds"),
    ("bench", ["--threads", "0"], "--threads"),
    ("bench", ["--threads", "-2"], "--threads"),
    ("bench", ["--tangent-poses", "0"], "--tangent-poses"),
    ("view", ["--n", "1", "--html", "{html}"], "--n"),
    ("view", ["--n", "-3", "--html", "{html}"], "--n"),
    ("view", ["--cayley", "0", "--html", "{html}"], "--cayley"),
    ("view", ["--substeps", "0", "--html", "{html}"], "--substeps"),
    ("view", ["--width", "0", "--png", "{png}"], "--width"),
    ("view", ["--height", "-1", "--png", "{png}"], "--height"),
    ("view", ["--port", "0"], "--port"),
    ("view", ["--port", "-1"], "--port"),
    ("view", ["--fps", "0", "--html", "{html}"], "--fps"),
    ("view", ["--fps", "nan", "--html", "{html}"], "--fps"),
    ("view", ["--seed", "-1", "--html", "{html}"], "--seed"),
    ("view", ["--camera", "1", "2", "--html", "{html}"], "--camera"),
    ("view", ["--camera", "1", "x", "2", "--html", "{html}"], "--camera"),
    ("view", ["--camera", "1", "1", "1", "1", "1", "1", "--html", "{html}"], "--camera"),
    # unwritable output paths: a missing directory, a directory, a file system that refuses
    ("validate", ["--json", f"{NO_DIR}/x.json"], "--json"),
    ("validate", ["--json", A_DIR], "--json"),
    ("validate", ["--json", "/proc/dualkin-x.json"], "--json"),
    ("bench", ["--json", f"{NO_DIR}/x.json"], "--json"),
    ("bench", ["--json", A_DIR], "--json"),
    ("view", ["--html", f"{NO_DIR}/x.html"], "--html"),
    ("view", ["--png", f"{NO_DIR}/x.png"], "--png"),
    ("view", ["--html", A_DIR], "--html"),
    ("view", ["ur5", "--ik-target", "1", "2", "3", "--html", "{html}"], "--ik-target"),
    ("view", ["ur5", "--ik-target", "x", "0", "0", "0", "0", "0", "1", "--html", "{html}"],
     "--ik-target"),
    ("view", ["ur5", "--ik-target", "0", "0", "0", "0", "0", "0", "3", "--html", "{html}"],
     "--ik-target"),
    ("view", ["ur5", "--ik-target", "0", "0", "0", "0", "0", "0", "1", "--animate", "--html",
              "{html}"], "--ik-target"),
    # inverse kinematics
    ("ik", ["no_such_robot", "--target", "0", "0", "0", "0", "0", "0", "1"], "robot"),
    ("ik", ["ur5", "--frame", "nope", "--target", "0", "0", "0", "0", "0", "0", "1"], "--frame"),
    ("ik", ["ur5", "--frame", "999", "--target", "0", "0", "0", "0", "0", "0", "1"], "--frame"),
    ("ik", ["ur5", "--target", "1", "2", "3"], "--target"),
    ("ik", ["ur5", "--target", "a", "0", "0", "0", "0", "0", "1"], "--target"),
    ("ik", ["ur5", "--target", "0", "0", "0", "0", "0", "0", "2"], "--target"),
    ("ik", ["ur5", "--target", "0", "0", "0", "0", "0", "nan", "1"], "--target"),
    ("ik", ["ur5"], "--target"),
    ("ik", ["ur5", "--targets", "/no/such/poses.npy"], "--targets"),
    ("ik", ["ur5", "--q0", "1", "2", "--target", "0", "0", "0", "0", "0", "0", "1"], "--q0"),
    ("ik", ["ur5", "--q0", "x", "--target", "0", "0", "0", "0", "0", "0", "1"], "--q0"),
    ("ik", ["ur5", "--n", "1", "--target", "0", "0", "0", "0", "0", "0", "1"], "--n"),
    ("ik", ["ur5", "--tol", "0", "--target", "0", "0", "0", "0", "0", "0", "1"], "--tol"),
    ("ik", ["ur5", "--max-iterations", "0", "--bench"], "--max-iterations"),
    ("ik", ["ur5", "--restarts", "-1", "--bench"], "--restarts"),
    ("ik", ["ur5", "--seed", "-3", "--bench"], "--seed"),
    ("ik", ["ur5", "--bench-targets", "0", "--bench"], "--bench-targets"),
    ("ik", ["ur5", "--precision", "-1", "--bench"], "--precision"),
    ("ik", ["ur5", "--out", f"{NO_DIR}/q.npy", "--bench"], "--out"),
    ("ik", ["ur5", "--out", A_DIR, "--bench"], "--out"),
    # an unknown option, in every subcommand
    *[(name, ["--no-such-option"], None) for name in ("fk", "validate", "bench", "view",
                                                      "compile", "robots", "ik")],
]


def _case_id(case) -> str:
    name, argv, _ = case
    return " ".join([name, *argv]).replace("{", "").replace("}", "")


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """{case id: CompletedProcess} of every SWEEP row, run two at a time."""
    tmp = tmp_path_factory.mktemp("usage")
    html, png, traj = str(tmp / "x.html"), str(tmp / "x.png"), tmp / "traj.txt"
    traj.write_text("0 0\n1 1\n2 2\n")  # 2 columns; planar has nq = 6

    def one(case):
        name, argv, _ = case
        argv = [a.format(html=html, png=png, traj=traj) for a in argv]
        return subprocess.run(dualkin_command() + [name, *argv],
                              capture_output=True, text=True, timeout=180, env=env_with_src(),
                              stdin=subprocess.DEVNULL)

    with ThreadPoolExecutor(max_workers=2) as pool:
        done = dict(zip(map(_case_id, SWEEP), pool.map(one, SWEEP)))
    done["written"] = [p for p in (html, png) if os.path.exists(p)]
    return done


def test_no_view_of_the_sweep_got_to_its_work(sweep):
    assert sweep["written"] == []


def test_sweep_covers_every_subcommand_and_its_options():
    """Every subcommand is swept, and every count-like and output option of each one (read
    from its argparse definition) appears in some row: a new option must join the sweep."""
    parser = cli.build_parser()
    subs = next(a for a in parser._actions if a.dest == "command").choices
    assert set(subs) == {m.NAME for m in commands.discover()}
    assert {row[0] for row in SWEEP} == set(subs)
    swept = {(name, arg) for name, _, arg in SWEEP}
    for name, sub in subs.items():
        for action in sub._actions:
            opt = action.option_strings[-1] if action.option_strings else None
            typ = getattr(action.type, "__name__", "")
            if typ in ("integer", "number", "output_file") or action.type is int:
                assert (name, opt) in swept, f"dualkin {name} {opt} is not in the sweep"
            if action.dest in ("robot", "robots", "jacobian_robots", "frame", "q", "v"):
                assert (name, opt or action.metavar or action.dest) in swept, (name, action.dest)


@pytest.mark.parametrize("case", SWEEP, ids=_case_id)
def test_usage_error_is_one_line_naming_the_argument(sweep, case):
    name, _, argument = case
    proc = sweep[_case_id(case)]
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    if argument is None:
        assert lines[0] == f"dualkin {name}: error: unrecognized arguments: --no-such-option"
    else:
        assert lines[0].startswith(f"dualkin {name}: error: argument {argument}: "), lines[0]
    assert proc.stdout == ""  # found before any work (nothing printed, nothing written)


@pytest.mark.parametrize("case,expected", [
    # what each kind of message says: what was expected and what came
    (("fk", ["--precision", "-1"], "--precision"),
     "expected a non-negative integer, got -1"),
    (("fk", ["--seed", "-5", "--q", "random"], "--seed"),
     "expected a non-negative integer, got -5"),
    (("fk", ["--n", "two"], "--n"), "expected a positive integer, got 'two'"),
    (("fk", ["panda", "--frame", "nope"], "--frame"),
     "robot 'panda' has no frame named 'nope'; give a name or an index 0 … 25"),
    (("fk", ["panda", "--frame", "-1"], "--frame"),
     "frame index -1 is out of range for robot 'panda': expected 0 … 25 (or a frame name)"),
    (("fk", ["panda", "--frame", "26"], "--frame"),
     "frame index 26 is out of range for robot 'panda': expected 0 … 25 (or a frame name)"),
    (("fk", ["panda", "--q", "1", "2"], "--q"),
     "needs 9 numbers (nq = 9 for robot 'panda'), got 2"),
    (("validate", ["--json", f"{NO_DIR}/x.json"], "--json"),
     f"cannot write the JSON file {NO_DIR}/x.json: directory {NO_DIR} does not exist"),
    (("view", ["--html", A_DIR], "--html"), f"cannot write the HTML file {A_DIR}: it is a"
                                            " directory"),
    (("bench", ["--sizes", "1000", "-5"], "--sizes"), "expected a positive integer, got -5"),
    (("view", ["--port", "0"], "--port"), "expected an integer in 1 … 65535, got 0"),
], ids=lambda x: _case_id(x) if isinstance(x, tuple) else None)
def test_messages_say_what_was_expected_and_what_came(sweep, case, expected):
    name, _, argument = case
    line = sweep[_case_id(case)].stderr.strip()
    assert line == f"dualkin {name}: error: argument {argument}: {expected}"


@pytest.mark.parametrize("case", [c for c in SWEEP
                                  if any(a.startswith("no_such_robot") for a in c[1])],
                         ids=_case_id)
def test_unknown_robot_says_how_to_list_the_names(sweep, case):
    line = sweep[_case_id(case)].stderr.strip()
    assert "unknown robot name 'no_such_robot' (no close match)" in line
    assert commands.LIST_ROBOTS in line and "a .urdf/.xml/.mjcf path" in line


def test_the_listing_command_of_the_message_works():
    from dualkin.robots import available

    assert commands.LIST_ROBOTS.split()[0] == "dualkin"
    out = subprocess.run(dualkin_command() + commands.LIST_ROBOTS.split()[1:],
                         capture_output=True, text=True, timeout=60, env=env_with_src())
    assert out.returncode == 0, out.stderr
    names = out.stdout.split()
    assert names == available() and "panda" in names and "all_joints" in names


def test_robots_status_table_says_what_loads(capsys):
    assert cli.main(["robots", "--status"]) == 0
    out = capsys.readouterr().out
    rows = {line.split("|")[1].strip(): line for line in out.splitlines()[2:]}
    assert "| ok |" in rows["panda"] and "FAIL" in rows["cassie"]      # cassie is SDF


def test_close_matches_are_listed(capsys):
    for argv in (["fk", "pandaa"], ["validate", "pandaa"], ["bench", "pandaa"]):
        assert cli.main(argv) == 2
        line = capsys.readouterr().err.strip()
        assert "unknown robot name 'pandaa' (close matches: panda" in line, line


def test_frame_by_index_and_name_agree(capsys):
    """--frame takes an index as well as a name (the same frame either way)."""
    assert cli.main(["fk", "ur5", "--frame", "tool0"]) == 0
    by_name = capsys.readouterr().out
    fid = int(by_name.split(" frame ", 1)[1].split()[0])
    assert cli.main(["fk", "ur5", "--frame", str(fid)]) == 0
    assert capsys.readouterr().out == by_name
    assert cli.main(["fk", "ur5", "--frame", "+0"]) == 0  # (a sign is allowed) frame 0
    assert " frame 0 'universe'" in capsys.readouterr().out


def test_output_path_is_checked_before_any_work(tmp_path, monkeypatch, capsys):
    """The issue's case: ``validate --json /nonexistent/dir/x.json`` used to validate first
    and die at the end with a traceback; now nothing runs."""
    from dualkin.bridge import validate

    ran = []
    monkeypatch.setattr(validate, "validate_many", lambda *a, **k: ran.append(1) or [])
    assert cli.main(["validate", "--json", f"{NO_DIR}/dir/x.json"]) == 2 and ran == []
    assert capsys.readouterr().err.count("\n") == 1
    # a writable path is probed without leaving anything behind
    target = tmp_path / "report.json"
    assert commands.check_output_path(target, "JSON") == target
    assert not target.exists()
    target.write_text("kept")
    commands.check_output_path(target, "JSON")
    assert target.read_text() == "kept"


# --- Ctrl-C ---------------------------------------------------------------------------------
@pytest.mark.parametrize("name", [m.NAME for m in commands.discover()])
def test_keyboard_interrupt_exits_130_in_every_subcommand(name, monkeypatch, capsys):
    module = next(m for m in commands.discover() if m.NAME == name)

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(module, "run", interrupted)
    assert cli.main([name]) == 130
    out, err = capsys.readouterr()
    assert err == f"dualkin {name}: interrupted\n" and out == ""


def _sigint_default():
    # a child of a shell's background job inherits SIGINT ignored; the test wants it delivered
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_sigint_during_validate_exits_130_without_traceback():
    """A subprocess in the middle of a long validation, interrupted as by Ctrl-C."""
    proc = subprocess.Popen(
        dualkin_command() + ["validate", "ur5", "--samples", "100000000", "--backend", "numpy",
                             "--no-jacobians", "--no-progress", "--chunk-size", "2000"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env_with_src(),
        preexec_fn=_sigint_default)
    try:
        header = proc.stdout.readline()  # printed (flushed) when the validation starts
        assert header.startswith("robot"), header + proc.stderr.read()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, err
    assert err.splitlines()[-1:] == ["dualkin validate: interrupted"] and "Traceback" not in err


def test_sigterm_ends_the_live_viewer_with_143():
    """SIGTERM (as from ``kill``) ends ``dualkin view`` serving live with 128 + 15; SIGINT
    gives 130 (tests/test_viz_cli.py); both stop the meshcat server."""
    pytest.importorskip("meshcat")
    marker = uuid.uuid4().hex
    proc = subprocess.Popen(dualkin_command() + ["view", "planar", "--no-ghost"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env_with_src(DUALKIN_TEST_MARKER=marker))
    try:
        lines = []
        for line in proc.stdout:
            lines.append(line)
            if line.startswith("serving until interrupted"):
                break
        assert lines and lines[-1].startswith("serving"), "".join(lines) + proc.stderr.read()
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=30)
        assert proc.returncode == 143, err
        assert "stopped" in out and "Traceback" not in err
        assert wait_no_marked(marker) == []
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        kill_all(marked_processes(marker))


def test_a_closed_pipe_ends_quietly():
    """`dualkin robots | head -1`: the reader went away; no BrokenPipeError traceback, and
    the shell's code for SIGPIPE (141). The pipe's read end is closed before the command
    starts, so its first write fails."""
    r, w = os.pipe()
    os.close(r)
    try:
        out = subprocess.run(dualkin_command() + ["robots"], stdout=w, stderr=subprocess.PIPE,
                             env=env_with_src(), timeout=60, text=True)
    finally:
        os.close(w)
    assert out.returncode == 141, out.stderr
    assert "Traceback" not in out.stderr and "BrokenPipe" not in out.stderr, out.stderr
