"""Fast batched Cayley-n conversions (dualkin.cayley.fast) against the reference and the math."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from tolerances import CAYLEY_FAST_NEAR_UNIT, CAYLEY_FAST_REFERENCE, EXACT

pytest.importorskip("numba")

from dualkin.algebra import DualVector  # noqa: E402
from dualkin.cayley import cayley, cayley_inverse  # noqa: E402
from dualkin.cayley.fast import (  # noqa: E402
    MIN_BATCH,
    cayley_arrays,
    cayley_fast,
    cayley_inverse_arrays,
    cayley_inverse_fast,
)
from dualkin.quaternion import DualQuaternion  # noqa: E402

N = 20_000


def _poses(n, seed=0):
    rng = np.random.default_rng(seed)
    r = rng.normal(size=(n, 4))
    r[:200] = [1.0, 0.0, 0.0, 0.0]  # pure translations
    r[200:400, 1:] *= 1e-9  # near identity
    r[400:600, 0] = 1e-7  # near half-turns
    r[600:800, 0] *= -1.0  # negative scalar part (the sign rule)
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    p = rng.normal(size=(n, 3))
    p[800:1000] = 0.0  # pure rotations
    return DualQuaternion.from_rotation_translation(r, p)


def _rel(a, b):
    scale = np.maximum(1.0, np.maximum(np.abs(b.real).max(-1), np.abs(b.dual).max(-1)))
    d = np.maximum(np.abs(a.real - b.real).max(-1), np.abs(a.dual - b.dual).max(-1))
    return float(np.max(d / scale))


@pytest.fixture(scope="module")
def poses():
    return _poses(N)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6, 8])
def test_inverse_matches_reference(poses, n):
    q = poses if n > 1 else poses[np.abs(poses.real[:, 0]) > 1e-3]  # n = 1: no half-turns
    assert _rel(cayley_inverse_fast(q, n), cayley_inverse(q, n, 0)) <= CAYLEY_FAST_REFERENCE


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6, 8])
def test_forward_matches_reference(poses, n):
    q = poses if n > 1 else poses[np.abs(poses.real[:, 0]) > 1e-3]
    v = cayley_inverse(q, n, 0)
    got = cayley_fast(v, n)
    ref = cayley(v, n)
    # scale-relative to the input: near a chart's pole (n = 1, |v| ~ 10³) the dual part of
    # the pose is a difference of terms of size |v⁰|, both codes round there alike
    scale = np.maximum(1.0, np.maximum(np.abs(v.real).max(-1), np.abs(v.dual).max(-1)))
    err = np.maximum(np.abs(got.real - ref.real).max(-1), np.abs(got.dual - ref.dual).max(-1))
    assert np.max(err / scale) <= CAYLEY_FAST_REFERENCE


@pytest.mark.parametrize("n", [2, 3, 7])
def test_round_trip_and_closed_form(poses, n):
    """cay(cay⁻¹(q)) = ±q, and v = tan(α/2n) u on the rotation part (independent of the code)."""
    v = cayley_inverse_fast(poses, n)
    back = cayley_fast(v, n)
    sign = np.sign(np.sum(back.real * poses.real, axis=-1))[:, None]
    assert np.max(np.abs(back.real - sign * poses.real)) <= 10 * EXACT
    assert np.max(np.abs(back.dual - sign * poses.dual)) <= 10 * EXACT * np.abs(poses.dual).max()
    r = poses.real * np.where(poses.real[:, :1] < 0, -1.0, 1.0)
    half = np.arctan2(np.linalg.norm(r[:, 1:], axis=1), r[:, 0])  # α/2
    norm_v = np.linalg.norm(v.real, axis=1)
    assert np.allclose(norm_v, np.tan(half / n), rtol=1e-13, atol=1e-15)


def test_batch_shapes_small_batches_and_errors(monkeypatch):
    from dualkin.cayley import fast

    monkeypatch.setattr(fast, "_MIN_BLOCKS", 1)  # two threads from two blocks on
    q = _poses(2 * MIN_BATCH, seed=4)
    shaped = DualQuaternion._new(q.real.reshape(2, MIN_BATCH, 4), q.dual.reshape(2, MIN_BATCH, 4))
    v = cayley_inverse_fast(shaped, 3)
    assert v.batch_shape == (2, MIN_BATCH)
    assert _rel(v, cayley_inverse(shaped, 3, 0)) <= CAYLEY_FAST_REFERENCE
    small = cayley_inverse_fast(q[:5], 3)  # below MIN_BATCH: the reference itself
    assert _rel(small, cayley_inverse(q[:5], 3, 0)) == 0.0
    from dualkin.cayley import IllConditionedBranchWarning

    with pytest.warns(IllConditionedBranchWarning):  # near-identity poses with offsets
        assert _rel(cayley_inverse_fast(q, 3, branch=1), cayley_inverse(q, 3, 1)) == 0.0  # delegated
    bad = DualQuaternion._new(q.real * 1.01, q.dual)
    with pytest.raises(ValueError, match="unit"):
        cayley_inverse_fast(bad, 3)
    with pytest.raises(ValueError):
        cayley_fast(DualVector(np.zeros((3, 3)), np.zeros((3, 3))), 0)
    with pytest.raises(TypeError):
        cayley_fast(np.zeros((3, 3)), 3)
    # raw arrays, threads = 1 and 2 give identical bits
    r1 = cayley_inverse_arrays(q.real, q.dual, 4, threads=1)
    r2 = cayley_inverse_arrays(q.real, q.dual, 4, threads=2)
    assert all(np.array_equal(a, b) for a, b in zip(r1, r2))
    f1 = cayley_arrays(r1[0], r1[1], 4, threads=1)
    f2 = cayley_arrays(r1[0], r1[1], 4, threads=2)
    assert all(np.array_equal(a, b) for a, b in zip(f1, f2))


def test_import_dualkin_does_not_import_numba():
    out = subprocess.run(
        [sys.executable, "-c", "import sys, dualkin, dualkin.cayley.fast; print('numba' in sys.modules)"],
        capture_output=True, text=True, timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_kernels_are_cached_under_the_stamp_of_their_sources_and_announce_compiling(tmp_path):
    """The entry points close over a hash of their file and of dualkin._jit (numba keys its
    cache on it); compiling them (a fresh cache) prints the one-line notice on stderr."""
    from dualkin import _jit
    from dualkin._compiled import source_stamp
    from dualkin.cayley import _fast_kernels as K

    stamp = source_stamp(K.__file__, _jit.__file__)
    for kernel in (K.cayley_forward, K.cayley_inverse_principal):
        assert [c.cell_contents for c in kernel.py_func.__closure__] == [stamp]
    code = ("import numpy as np; from dualkin.cayley.fast import cayley_inverse_arrays as f;"
            " r = np.zeros((300, 4)); r[:, 0] = 1; f(r, np.zeros((300, 4)), 3)")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, env=env)
    assert out.returncode == 0, out.stderr
    assert "dualkin: compiling Cayley-n kernels" in out.stderr


def test_without_numba_the_reference_runs_with_one_warning(monkeypatch):
    from dualkin import _compiled

    monkeypatch.setattr(_compiled, "_FOUND", False)
    monkeypatch.setattr(_compiled, "_WARNED", False)
    q = _poses(2 * MIN_BATCH, seed=5)
    with pytest.warns(RuntimeWarning, match="dualkin.cayley.fast: numba cannot be imported"):
        v = cayley_inverse_fast(q, 3)
    assert _rel(v, cayley_inverse(q, 3, 0)) == 0.0
    assert _rel(cayley_fast(v, 3), cayley(v, 3)) == 0.0


def test_unit_check_inside_the_kernel_names_the_first_pose_off(poses):
    """The default check runs in the kernel's pass; a flagged pose is reported as the
    reference reports it, defects within the tolerance pass, check=False skips it."""
    from dualkin.quaternion.dual_quaternion import UNIT_TOLERANCE

    r, d = poses.real.copy(), poses.dual.copy()
    r[:5000] *= 1.0 + 0.3 * UNIT_TOLERANCE  # inside the tolerance: accepted as unit
    v = cayley_inverse_fast(DualQuaternion._new(r, d), 3)
    assert _rel(v, cayley_inverse(DualQuaternion._new(r, d), 3, 0)) <= CAYLEY_FAST_NEAR_UNIT
    r[7777] *= 1.0 + 1e-6  # |r| off in one pose
    with pytest.raises(ValueError, match=r"unit dual quaternion.*first at batch index \(7777,\)"):
        cayley_inverse_fast(DualQuaternion._new(r, d), 3)
    cayley_inverse_arrays(r, d, 3, check=False)  # no check: no error
    r[7777] = poses.real[7777]
    d[12345] += 1e-6 * r[12345]  # <r, s> ≠ 0 in another
    with pytest.raises(ValueError, match=r"first at batch index \(12345,\)"):
        cayley_inverse_fast(DualQuaternion._new(r, d), 3)


# --- conditioning of shadow branches (issue 18): the compiled paths warn as the reference -------
def _lateral(rng, alpha, distance, count):
    """Rotation ``alpha`` about random axes with a translation of length ``distance`` across
    the axis: the shadows of Cayley-n are ill-conditioned there (docs/maths.md §3.10)."""
    u = rng.normal(size=(count, 3))
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    p = np.cross(u, rng.normal(size=(count, 3)))
    p *= distance / np.linalg.norm(p, axis=-1, keepdims=True)
    r = np.concatenate([np.full((count, 1), np.cos(alpha / 2)), np.sin(alpha / 2) * u], -1)
    return DualQuaternion.from_rotation_translation(r, p)


def _hard_and_lateral(poses):
    """The module's first poses (pure translations, α → 0 and π, negative scalar parts) with
    the most ill-conditioned ones (α = 1e-12, 1 m across the axis) at 300 … 399."""
    rng = np.random.default_rng(18)
    r, d = poses.real[:2 * MIN_BATCH].copy(), poses.dual[:2 * MIN_BATCH].copy()
    lat = _lateral(rng, 1e-12, 1.0, 100)
    r[300:400], d[300:400] = lat.real, lat.dual
    return DualQuaternion._new(r, d)


@pytest.mark.parametrize("n", [3, 5])
def test_fast_inverse_warns_like_the_reference_on_shadows_and_never_on_auto(poses, n):
    import warnings

    from dualkin.cayley import IllConditionedBranchWarning

    q = _hard_and_lateral(poses)
    with pytest.warns(IllConditionedBranchWarning) as fast_rec:
        fast = cayley_inverse_fast(q, n, 1)
    with pytest.warns(IllConditionedBranchWarning) as ref_rec:
        ref = cayley_inverse(q, n, 1)
    (wf,), (wr,) = fast_rec, ref_rec
    assert str(wf.message) == str(wr.message) and wf.filename == __file__
    assert 300 <= wf.message.index[0] < 400 and wf.message.condition > 1e11
    assert "condition number" in str(wf.message)
    assert _rel(fast, ref) == 0.0
    with warnings.catch_warnings():  # the compiled principal kernel: nothing to report
        warnings.simplefilter("error")
        v = cayley_inverse_fast(q, n, "auto")
        back = cayley_fast(v, n)
    sign = np.sign(np.sum(back.real * q.real, axis=-1))[:, None]
    assert np.max(np.abs(back.dual - sign * q.dual)) <= 10 * EXACT * np.abs(q.dual).max()


def test_result_placements_warn_on_shadows_and_convert_auto_in_place_silently():
    """``Placements.cayley`` of a robot result: the compiled in-place kernel for "auto", the
    reference (with its warning, attributed to the caller) for a shadow."""
    import warnings

    pin = pytest.importorskip("pinocchio")
    from dualkin.bridge import DualModel
    from dualkin.cayley import IllConditionedBranchWarning

    model = pin.Model()
    model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    dm = DualModel(model)
    rng = np.random.default_rng(3)
    q = _lateral(rng, 0.8, 1.0, 2 * MIN_BATCH)  # well conditioned ...
    lat = _lateral(rng, 1e-12, 1e3, 3)  # ... but for three poses
    real, dual = q.real.copy(), q.dual.copy()
    real[[7, 300, 400]], dual[[7, 300, 400]] = lat.real, lat.dual
    q = DualQuaternion._new(real, dual)
    Q = np.concatenate([q.translation(), q.real[:, 1:], q.real[:, :1]], -1)  # XYZQUAT
    res = dm.forward_kinematics(Q, backend="numba")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        auto = res.placements.cayley(3, "auto")
    assert _rel(auto, cayley_inverse(res.placements, 3, 0)) <= CAYLEY_FAST_REFERENCE
    with pytest.warns(IllConditionedBranchWarning, match=r"at 3 of \d+ poses") as rec:
        shadow = res.placements.cayley(3, 2)
    assert rec[0].filename == __file__ and rec[0].message.index[0] in (7, 300, 400)
    assert rec[0].message.index[1] == 1  # joint 1, the free flyer
    back = cayley(shadow[:, 1], 3)
    miss = np.abs(back.translation() - res.placements[:, 1].translation()).max(-1)
    assert np.all(miss[[7, 300, 400]] > rec[0].message.position_error / 10)
