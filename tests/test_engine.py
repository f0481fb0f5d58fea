"""The kinematics engine: one harness over every path, against Pinocchio and across backends.

Every path — backend (numba, numpy) × joint kind (the all-joints model and every model of
``dualkin validate --all``) × batch shape × with/without v × joints/frames × 1 and 2
threads × with/without a DualData — is compared with Pinocchio (the independent truth) or,
for the whole set of models, the compiled backend with the numpy judge. Then the engine's
own promises: DualData views, input checks done by the kernels, the numeric defects of
the previous engine, threads and fork, the cache stamps and the first-call notice.
Timings are never asserted (benchmarks/).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import threading
import warnings

import numpy as np
import pytest
from tolerances import FK_PLACEMENT, FK_VELOCITY, KERNEL_REFERENCE, KERNEL_REFERENCE_DERIVED

pin = pytest.importorskip("pinocchio")

from dualkin import _compiled, _threads  # noqa: E402
from dualkin.bridge import DualModel, engine, warmup  # noqa: E402
from dualkin.bridge.data import BLOCK  # noqa: E402
from dualkin.bridge.model import (  # noqa: E402
    NonUnitConfigurationError,
    NonUnitConfigurationWarning,
)
from dualkin.robots import load, random_configurations, random_velocities  # noqa: E402

REFERENCES = ("local", "world", "local_world_aligned")
PIN_REF = {"local": pin.LOCAL, "world": pin.WORLD, "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}


@pytest.fixture(scope="module", autouse=True)
def compiled():
    """Compile (or load from numba's cache) once for the module."""
    return warmup.warm_up()


_MODELS: dict = {}


def _model(name, mimic=False):
    key = (name, mimic)
    if key not in _MODELS:
        robot = load(name, mimic=mimic, geometry=False)
        _MODELS[key] = (robot.model, DualModel(robot.model, robot.name + ("+mimic" * mimic)))
    return _MODELS[key]


def _inputs(model, n, seed=0):
    """n configurations, half of them outside the joint limits, and velocities."""
    rng = np.random.default_rng(seed)
    half = n // 2
    Q = np.concatenate([random_configurations(model, n - half, rng=rng),
                        random_configurations(model, half, rng=rng, outside_limits=True)])
    return Q, random_velocities(model, n, rng=rng)


def _rel(a, b) -> float:
    """max |a − b| / max(1, |b|) per object (axis 1 of (k, c, n) buffers)."""
    err = np.max(np.abs(a - b), axis=1)
    return float(np.max(err / np.maximum(1.0, np.max(np.abs(b), axis=1)), initial=0.0))


def _close(a, b, tol) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b), initial=0.0)) <= tol * max(1.0, float(np.max(np.abs(b), initial=0.0)))


def _pinocchio(model, Q, V):
    """Pinocchio's oMi, v, oMf, frame velocities and frame Jacobians (last frame) per sample."""
    data = model.createData()
    out = {"oMi": [], "v": [], "oMf": [], "vf": [], "J": [], "Jf": []}
    f = model.nframes - 1
    for k in range(Q.shape[0]):
        pin.forwardKinematics(model, data, Q[k], V[k])
        pin.computeJointJacobians(model, data, Q[k])
        pin.updateFramePlacements(model, data)
        out["oMi"].append([m.homogeneous for m in data.oMi])
        out["v"].append([x.vector.copy() for x in data.v])  # (.vector is a view of data)
        out["oMf"].append([m.homogeneous for m in data.oMf])
        out["vf"].append({r: [pin.getFrameVelocity(model, data, i, PIN_REF[r]).vector.copy()
                              for i in range(model.nframes)] for r in REFERENCES})
        out["J"].append(np.array(data.J))
        out["Jf"].append({r: pin.getFrameJacobian(model, data, f, PIN_REF[r]) for r in REFERENCES})
    return out


def _check_against_pinocchio(model, dm, res, Q, V, samples):
    """Compare a result with Pinocchio on the rows ``samples`` of the flattened batch."""
    Qn = dm.check_configuration(Q.reshape(-1, dm.nq))[samples]  # Pinocchio wants unit blocks
    Vn = None if V is None else V.reshape(-1, dm.nv)[samples]
    ref = _pinocchio(model, Qn, np.zeros((len(samples), dm.nv)) if Vn is None else Vn)
    n = int(np.prod(res.batch_shape, dtype=int))
    flat = lambda x: x.reshape((n,) + x.shape[len(res.batch_shape):])[samples]  # noqa: E731
    assert _close(flat(res.placements.homogeneous()), ref["oMi"], FK_PLACEMENT)
    assert _close(flat(res.frame_placements.homogeneous()), ref["oMf"], FK_PLACEMENT)
    J = flat(res.joint_jacobians(extended=dm.nv_extended != dm.nv))
    assert _close(J, ref["J"], FK_VELOCITY)
    for r in REFERENCES:
        Jf = flat(res.frame_jacobian(dm.nframes - 1, r))
        assert _close(Jf, [x[r] for x in ref["Jf"]], FK_VELOCITY)
    if V is None:
        with pytest.raises(ValueError, match="twists need velocities"):
            res.twists  # noqa: B018
        return
    assert _close(flat(res.twists.vector6()), ref["v"], FK_VELOCITY)
    for r in REFERENCES:
        assert _close(flat(res.frame_twists(r).vector6()), [x[r] for x in ref["vf"]], FK_VELOCITY)


# --- the harness ---------------------------------------------------------------------------
@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("batch", [(), (1,), (3, 1, 2), (2 * BLOCK + 37,)], ids=str)
@pytest.mark.parametrize("with_v", [True, False], ids=["v", "no-v"])
@pytest.mark.parametrize("with_data", [True, False], ids=["data", "fresh"])
def test_every_path_matches_pinocchio(backend, batch, with_v, with_data):
    """all_joints has every joint kind (mimic, composite, unbounded, every multi-dof kind)."""
    model, dm = _model("all_joints")
    n = int(np.prod(batch, dtype=int))
    Q, V = _inputs(model, n, seed=n)
    Q, V = Q.reshape(batch + (dm.nq,)), V.reshape(batch + (dm.nv,))
    data = dm.create_data(n + 5) if with_data else None  # a DualData larger than the batch
    res = dm.forward_kinematics(Q, V if with_v else None, data=data, backend=backend)
    assert res.backend == backend and res.batch_shape == batch
    assert res.placements.batch_shape == batch + (dm.njoints,)
    samples = np.unique(np.linspace(0, n - 1, min(n, 12)).astype(int))
    _check_against_pinocchio(model, dm, res, Q, V if with_v else None, samples)


@pytest.mark.parametrize("nthreads", [1, 2])
@pytest.mark.parametrize("name", ["talos_full", "tiago_dual"])
def test_threads_give_identical_results(name, nthreads):
    """A batch large enough for the thread pool: the same bits on 1 and 2 threads, and
    Pinocchio on a sample of it."""
    model, dm = _model(name)
    Q, V = _inputs(model, engine.PARALLEL_MIN + 3 * BLOCK + 11, seed=4)
    _threads.set_threads(1)
    try:
        one = dm.forward_kinematics(Q, V, backend="numba")
        J1 = one.joint_jacobians()
        _threads.set_threads(nthreads)
        other = dm.forward_kinematics(Q, V, data=dm.create_data(len(Q)), backend="numba")
        assert np.array_equal(one._node_dq, other._node_dq)
        assert np.array_equal(one._node_tw, other._node_tw)
        assert np.array_equal(J1, other.joint_jacobians())
        samples = np.array([0, engine.PARALLEL_MIN // 2 + 1, len(Q) - 1])
        _check_against_pinocchio(model, dm, other, Q, V, samples)
    finally:
        _threads.set_threads(None)


def _targets():
    from dualkin.bridge.validate import validation_targets

    return validation_targets()


@pytest.mark.parametrize("name,mimic", _targets(), ids=lambda x: str(x))
def test_backends_agree_on_every_validate_model(name, mimic):
    try:
        model, dm = _model(name, mimic)
    except (RuntimeError, ValueError) as exc:
        pytest.skip(f"not loadable here: {exc}")
    Q, V = _inputs(model, 2 * BLOCK + 88)  # two full blocks and a partial one
    fast = dm.forward_kinematics(Q, V, backend="numba")
    ref = dm.forward_kinematics(Q, V, backend="numpy")
    assert _rel(fast._node_dq, ref._node_dq) <= KERNEL_REFERENCE
    assert _rel(fast._node_tw, ref._node_tw) <= KERNEL_REFERENCE
    for a, b in zip(fast._frame_rows(True), ref._frame_rows(True)):
        assert _rel(a, b) <= KERNEL_REFERENCE
    for r in REFERENCES:
        a, b = fast.frame_twists(r), ref.frame_twists(r)
        assert _close(a.vector6(), b.vector6(), KERNEL_REFERENCE_DERIVED)
        a, b = fast.joint_twists(r), ref.joint_twists(r)
        assert _close(a.vector6(), b.vector6(), KERNEL_REFERENCE_DERIVED)
        f = dm.nframes - 1
        assert _close(fast.frame_jacobian(f, r), ref.frame_jacobian(f, r), KERNEL_REFERENCE_DERIVED)
        j = dm.njoints - 1
        assert _close(fast.joint_jacobian(j, r), ref.joint_jacobian(j, r), KERNEL_REFERENCE_DERIVED)
    assert _close(fast.joint_jacobians(True), ref.joint_jacobians(True), KERNEL_REFERENCE_DERIVED)
    assert _close(fast.parent_placements.real, ref.parent_placements.real, KERNEL_REFERENCE_DERIVED)


@pytest.mark.parametrize("n", [1, 2, 3, 7])
def test_cayley_coordinates_of_results_in_place(n):
    """The compiled conversion of a result's rows against the reference of the same poses."""
    from dualkin.cayley import cayley, cayley_inverse

    model, dm = _model("all_joints")
    Q, V = _inputs(model, 3 * (BLOCK // 3 + 5), seed=n)  # more than a block, in 3 rows
    res = dm.forward_kinematics(Q.reshape(3, -1, dm.nq), data=dm.create_data(len(Q) + 4))
    got = res.placements.cayley(n, "auto")
    ref = cayley_inverse(res.placements, n, 0)
    assert got.batch_shape == res.placements.batch_shape
    assert _close(got.real, ref.real, KERNEL_REFERENCE_DERIVED)
    assert _close(got.dual, ref.dual, KERNEL_REFERENCE_DERIVED)
    back = cayley(got, n)
    assert np.all(np.abs(np.abs(np.sum(back.real * res.placements.real, -1)) - 1) < 1e-12)
    frames = res.frame_placements.cayley(n)
    assert _close(frames.real, cayley_inverse(res.frame_placements, n, 0).real,
                  KERNEL_REFERENCE_DERIVED)


# --- DualData ------------------------------------------------------------------------------
def test_data_results_are_views_overwritten_by_the_next_call():
    model, dm = _model("panda")
    Q, V = _inputs(model, 40, seed=1)
    data = dm.create_data(40)
    first = dm.forward_kinematics(Q, V, data=data)
    kept = first.placements.real.copy()
    assert np.shares_memory(first.placements.real, data.node_placements)
    assert np.shares_memory(first.twists.dual, data.node_twists)
    second = dm.forward_kinematics(Q[::-1].copy(), V, data=data)
    assert np.array_equal(first.placements.real, second.placements.real)  # the same buffers
    assert not np.array_equal(first.placements.real, kept)
    assert np.array_equal(second.placements.real[::-1], kept)
    fresh = dm.forward_kinematics(Q, V)
    assert not np.shares_memory(fresh.placements.real, data.node_placements)


def test_block_size_is_the_kernels():
    """data.BLOCK (numba-free, for the buffers' flags) is the kernels' block size."""
    assert engine.kernels().B == BLOCK


def test_data_checks():
    model, dm = _model("panda")
    _, other = _model("ur5")
    Q, V = _inputs(model, 10)
    with pytest.raises(ValueError, match="create it with dm.create_data\\(10\\)"):
        dm.forward_kinematics(Q, data=dm.create_data(9))
    with pytest.raises(ValueError, match="not for this DualModel"):
        dm.forward_kinematics(Q, data=other.create_data(10))
    with pytest.raises(ValueError, match="velocities=False"):
        dm.forward_kinematics(Q, V, data=dm.create_data(10, velocities=False))
    for bad in (0, -3, True, 2.5, "4"):
        with pytest.raises(ValueError, match="n must be an int >= 1"):
            dm.create_data(bad)
    res = dm.forward_kinematics(Q, data=dm.create_data(10, velocities=False))
    assert res.placements.batch_shape == (10, dm.njoints)
    assert "capacity=10" in repr(dm.create_data(10))


def test_backend_argument():
    model, dm = _model("panda")
    q = np.zeros(dm.nq)
    assert dm.forward_kinematics(q).backend == "numba"  # numba is a dependency
    assert dm.forward_kinematics(q, backend="numpy").backend == "numpy"
    with pytest.raises(ValueError, match="backend must be one of auto, numba, numpy"):
        dm.forward_kinematics(q, backend="fast")
    with pytest.raises(ValueError, match="non_unit must be 'warn' or 'raise'"):
        dm.forward_kinematics(q, non_unit="ignore")


# --- inputs checked by the kernels ---------------------------------------------------------
@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_nan_and_inf_name_the_entry_and_joint(backend):
    model, dm = _model("talos")
    n = 2 * BLOCK + 100
    Q, V = _inputs(model, n, seed=5)
    Qb = Q.reshape(2, n // 2, -1).copy()
    Qb[1, 17, 9] = np.nan
    with pytest.raises(ValueError, match=r"q must be finite, but q\[1, 17, 9\] = nan \(joint"):
        dm.forward_kinematics(Qb, backend=backend)
    Vb = V.copy()
    Vb[n - 50, 2] = -np.inf
    with pytest.raises(ValueError, match=rf"v must be finite, but v\[{n - 50}, 2\] = -inf"):
        dm.forward_kinematics(Q, Vb, backend=backend)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_unit_blocks_are_normalised_with_a_warning_or_rejected(backend):
    model, dm = _model("all_joints")  # free-flyer, spherical, unbounded and planar blocks
    Q, V = _inputs(model, BLOCK + 40, seed=31)
    truth = dm.forward_kinematics(Q, V, backend="numpy")
    rng = np.random.default_rng(31)
    Q_small = Q.copy()
    for start, length, _, _ in dm.unit_blocks:  # within the tolerance: silent
        Q_small[:, start : start + length] *= 1.0 + rng.uniform(-3e-11, 3e-11, (len(Q), 1))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = dm.forward_kinematics(Q_small, V, backend=backend)
    assert _rel(res._node_dq, truth._node_dq) <= 1e-10
    assert np.allclose(res.q, dm.check_configuration(Q_small), rtol=0, atol=1e-15)
    Q_big = Q.copy()
    start, length, _, _ = dm.unit_blocks[0]
    Q_big[BLOCK + 7, start : start + length] *= 1.001  # the second block only
    with pytest.warns(NonUnitConfigurationWarning, match=f"first at batch index \\({BLOCK + 7},\\)"):
        res = dm.forward_kinematics(Q_big, V, backend=backend)
    assert _rel(res._node_dq, truth._node_dq) <= KERNEL_REFERENCE
    with pytest.raises(NonUnitConfigurationError, match="non_unit='raise'"):
        dm.forward_kinematics(Q_big, V, non_unit="raise", backend=backend)
    Q_big[3, start : start + length] = 0.0
    with pytest.raises(ValueError, match="is zero and cannot be normalised"):
        dm.forward_kinematics(Q_big, V, backend=backend)


@pytest.mark.parametrize("scale", [1e200, 1e-200, 1e154, 1e-154])
@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_huge_and_tiny_quaternion_blocks_are_normalised_without_overflow(backend, scale):
    """Regression: the numpy backend gave an all-zero dual quaternion (translation lost) and
    the kernel a private error naming no joint."""
    model, dm = _model("talos")  # a free-flyer root
    Q, V = _inputs(model, 5, seed=8)
    truth = dm.forward_kinematics(Q, V, backend="numpy")
    Qs = Q.copy()
    Qs[:, 3:7] *= scale
    with pytest.warns(NonUnitConfigurationWarning, match="joint 1 'root_joint'"):
        res = dm.forward_kinematics(Qs, V, backend=backend)
    assert _rel(res._node_dq, truth._node_dq) <= KERNEL_REFERENCE
    with pytest.raises(NonUnitConfigurationError, match="joint 1 'root_joint'"):
        dm.forward_kinematics(Qs, V, backend=backend, non_unit="raise")


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_huge_prismatic_translations_are_finite(backend):
    """Regression: the numpy backend gave NaN (0·inf) where the kernel and Pinocchio are finite."""
    model, dm = _model("prismatic_chain")
    q = np.full((3, dm.nq), 3e155)
    q[1] = -1e300 / dm.nq
    res = dm.forward_kinematics(q, np.ones((3, dm.nv)), backend=backend)
    data = model.createData()
    for k in range(3):
        pin.forwardKinematics(model, data, q[k])
        H = res.placements.homogeneous()[k]
        assert np.all(np.isfinite(H))
        for i in range(dm.njoints):
            assert _close(H[i], data.oMi[i].homogeneous, FK_PLACEMENT)


def test_finite_check_does_not_overflow_on_legal_values():
    """Regression: q of 1e308 warned 'overflow encountered in reduce'."""
    _, dm = _model("prismatic_chain")
    q = np.full((4, dm.nq), 1.7e308)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.array_equal(dm.check_configuration(q), q)
        dm.forward_kinematics(q, backend="numpy")
        dm.forward_kinematics(q, backend="numba")


def test_huge_angles_are_recomputed_by_the_reference():
    """Angles beyond the kernel's trusted sincos range (2⁴⁰ rad) come from the reference."""
    model, dm = _model("panda")
    Q, V = _inputs(model, BLOCK + 100, seed=2)
    Q[70, 0] = 3e13
    Q[BLOCK + 1, 3] = -1e15
    fast = dm.forward_kinematics(Q, V, backend="numba")
    ref = dm.forward_kinematics(Q, V, backend="numpy")
    assert _rel(fast._node_dq, ref._node_dq) <= KERNEL_REFERENCE
    assert _rel(fast._node_tw, ref._node_tw) <= KERNEL_REFERENCE


# --- threads, fork, import, cache ---------------------------------------------------------
def test_set_threads_leaves_no_thread_behind():
    model, dm = _model("panda")
    Q, _ = _inputs(model, engine.PARALLEL_MIN + BLOCK)
    _threads.set_threads(2)
    dm.forward_kinematics(Q)
    assert any(t.name.startswith("dualkin") for t in threading.enumerate())
    _threads.set_threads(None)
    assert not any(t.name.startswith("dualkin") for t in threading.enumerate())
    assert _threads.threads() == _threads.default_threads()
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="set_threads"):
            _threads.set_threads(bad)


def test_calls_from_several_python_threads():
    model, dm = _model("panda")
    Q, V = _inputs(model, engine.PARALLEL_MIN + 77, seed=12)
    truth = dm.forward_kinematics(Q, V, backend="numpy")
    errors = []

    def work():
        for _ in range(3):
            res = dm.forward_kinematics(Q, V)
            errors.append(_rel(res._node_dq, truth._node_dq))

    workers = [threading.Thread(target=work) for _ in range(3)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    assert len(errors) == 9 and max(errors) <= KERNEL_REFERENCE


def _run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=300)


def test_a_forked_child_computes():
    out = _run("""
        import os, numpy as np
        from dualkin.robots import load, random_configurations
        from dualkin.bridge import DualModel, engine
        from dualkin import _threads
        robot = load("panda", geometry=False)
        dm = DualModel(robot.model)
        q = random_configurations(robot.model, engine.PARALLEL_MIN + 500, rng=0)
        _threads.set_threads(2)
        parent = dm.forward_kinematics(q).placements.real.copy()  # starts the pool
        pid = os.fork()
        if pid == 0:
            child = dm.forward_kinematics(q).placements.real
            os._exit(0 if np.array_equal(child, parent) else 3)
        _, status = os.waitpid(pid, 0)
        print("child", os.waitstatus_to_exitcode(status))
    """)
    assert out.returncode == 0, out.stderr
    assert "child 0" in out.stdout


def test_the_model_module_is_at_the_bottom_of_the_bridge():
    """Nothing dualkin.bridge.model imports, at any level of any file, imports it back."""
    import ast
    from pathlib import Path

    import dualkin.bridge

    root = Path(dualkin.bridge.__file__).parent

    def imports(name):
        tree = ast.parse((root / f"{name}.py").read_text())
        out = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                if node.module:
                    out.add(node.module.split(".")[0])
                else:
                    out.update(a.name for a in node.names)
        return {m for m in out if (root / f"{m}.py").exists()}

    seen, todo = set(), list(imports("model"))
    while todo:
        m = todo.pop()
        if m not in seen:
            seen.add(m)
            todo.extend(imports(m))
    assert "model" not in seen, f"model.py is imported back through {sorted(seen)}"
    assert {"engine", "joints", "data", "result", "kernels", "reference"} <= seen


def test_import_dualkin_bridge_does_not_import_numba():
    out = _run("""
        import sys, dualkin, dualkin.bridge, dualkin.robots
        print("numba" in sys.modules)
    """)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_kernels_are_keyed_on_the_sources_they_compile(tmp_path):
    from dualkin.bridge import kernels

    stamp = kernels.fk_blocks.py_func.__closure__[0].cell_contents
    assert stamp == _compiled.source_stamp(kernels.__file__, kernels.joints.__file__,
                                           kernels._jit.__file__, kernels.cayley_kernels.__file__)
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("x = 1\n")
    b.write_text("y = 2\n")
    before = _compiled.source_stamp(a, b)
    b.write_text("y = 3\n")
    assert _compiled.source_stamp(a, b) != before


def test_first_call_notice(monkeypatch, capsys):
    import time

    monkeypatch.setattr(_compiled, "NOTICE_AFTER", 0.01)
    monkeypatch.setattr(_compiled, "_NOTICE_GIVEN", False)
    with _compiled.compiling("the test kernels"):
        time.sleep(0.2)
    with _compiled.compiling("the test kernels"):
        time.sleep(0.2)
    err = capsys.readouterr().err
    assert err.count("dualkin: compiling the test kernels for this CPU") == 1
    monkeypatch.setattr(_compiled, "_NOTICE_GIVEN", False)
    with _compiled.compiling("quick kernels"):
        pass
    time.sleep(0.05)
    assert "quick kernels" not in capsys.readouterr().err


def test_compile_command(capsys):
    from dualkin.cli import main

    assert main(["compile"]) == 0
    out = capsys.readouterr().out
    assert "forward kinematics" in out and "Jacobians" in out and "total" in out
    assert "inverse kinematics step" in out
    from dualkin.ik._kernels import bounded_steps

    assert bounded_steps.signatures            # the IK step kernel is built (or loaded)


def test_run_blocks_covers_every_block_once_and_reraises():
    """The thread pool's contract, with a plain Python kernel: every block in exactly one
    piece, one scratch per thread, a piece's exception re-raised, nothing left running."""
    seen, owners = [], set()

    def kernel(b0, b1, tag, scratch):
        seen.extend(range(b0, b1))
        owners.add((threading.get_ident(), id(scratch)))
        return b1 - b0

    scratches = {}
    out = _threads.run_blocks(kernel, 37, "x", nthreads=2,
                              per_thread=lambda k: (scratches.setdefault(k, object()),))
    assert sorted(seen) == list(range(37)) and sum(out) == 37
    by_thread = {}
    for ident, sid in owners:
        by_thread.setdefault(ident, set()).add(sid)
    assert all(len(s) == 1 for s in by_thread.values())  # a thread keeps its own scratch

    def failing(b0, b1):
        if b0 > 0:
            raise RuntimeError(f"block {b0}")
        return 0

    with pytest.raises(RuntimeError, match="block"):
        _threads.run_blocks(failing, 16, nthreads=2)
    assert _threads.run_blocks(lambda b0, b1: (b0, b1), 5, nthreads=1) == [(0, 5)]
    _threads.set_threads(None)
