"""The kernels' vectorised sincos and atan2 (dualkin._jit) against 80-bit libm."""

from __future__ import annotations

import numpy as np
import pytest
from tolerances import FAST_ATAN2_ULP, FAST_SINCOS_ULP

pytest.importorskip("numba")

jit = pytest.importorskip("dualkin._jit")
from numba import njit  # noqa: E402


@njit(cache=True, fastmath=jit._FM, error_model="numpy")
def sincos_array(x, s, c):
    """The vectorised loop the kernels run: s[i], c[i] = sincos(x[i])."""
    jit.prefer_wide_vectors()
    for i in range(x.size):
        s[i], c[i] = jit.sincos(x[i])


@njit(cache=True, fastmath=jit._FM, error_model="numpy")
def atan2_nonneg_array(y, x, out):
    """The vectorised loop of atan2_nonneg over 1-d arrays."""
    jit.prefer_wide_vectors()
    for i in range(y.size):
        out[i] = jit.atan2_nonneg(y[i], x[i])


def _ulp(x: np.ndarray, ref: np.ndarray) -> float:
    ref64 = ref.astype(np.float64)
    spacing = np.spacing(np.abs(ref64)).astype(np.longdouble)
    return float(np.max(np.abs((x.astype(np.longdouble) - ref) / spacing)))


@pytest.mark.skipif(np.finfo(np.longdouble).eps >= np.finfo(np.float64).eps,
                    reason="needs an extended-precision long double as the truth")
@pytest.mark.parametrize("half_range", [np.pi / 4, 4.0, 50.0, 1e4, 1e-6, 2.0**30, 1e12])
def test_sincos_within_two_ulp(half_range):
    x = np.random.default_rng(7).uniform(-half_range, half_range, 200_000)
    s = np.empty_like(x)
    c = np.empty_like(x)
    sincos_array(x, s, c)
    xl = x.astype(np.longdouble)
    assert _ulp(s, np.sin(xl)) <= FAST_SINCOS_ULP
    assert _ulp(c, np.cos(xl)) <= FAST_SINCOS_ULP


def test_sincos_near_multiples_of_half_pi_and_special_values():
    k = np.arange(-5000, 5000)
    base = k * (np.pi / 2)
    x = np.concatenate([base, np.nextafter(base, np.inf), np.nextafter(base, -np.inf),
                        [0.0, -0.0, 1e-300, 5e-324]])
    s = np.empty_like(x)
    c = np.empty_like(x)
    sincos_array(x, s, c)
    xl = x.astype(np.longdouble)
    for got, ref in ((s, np.sin(xl)), (c, np.cos(xl))):
        err = np.abs(got.astype(np.longdouble) - ref)
        tiny = np.abs(ref) < 1e-10  # at the zeros the reduction must keep the tiny result
        assert float(np.max(err)) <= FAST_SINCOS_ULP * 2.0**-53
        assert float(np.max(err[tiny] / np.abs(ref[tiny]).clip(1e-300))) < 1e-12
    assert s[-4] == 0.0 and s[-3] == 0.0  # sin(±0) = 0 (the sign of zero is not kept)
    assert c[-4] == 1.0


@pytest.mark.skipif(np.finfo(np.longdouble).eps >= np.finfo(np.float64).eps,
                    reason="needs an extended-precision long double as the truth")
@pytest.mark.parametrize("scale", [1.0, 1e-8, 1e8])
def test_atan2_first_quadrant_within_three_ulp(scale):
    rng = np.random.default_rng(3)
    y = np.abs(rng.normal(size=200_000)) * scale
    x = np.abs(rng.normal(size=200_000))
    out = np.empty_like(y)
    atan2_nonneg_array(y, x, out)
    ref = np.arctan2(y.astype(np.longdouble), x.astype(np.longdouble))
    assert _ulp(out, ref) <= FAST_ATAN2_ULP


def test_atan2_axes():
    out = np.empty(4)
    atan2_nonneg_array(np.array([0.0, 1.0, 0.0, 2.0]), np.array([0.0, 0.0, 3.0, 2.0]), out)
    assert out[0] == 0.0 and out[2] == 0.0
    assert out[1] == pytest.approx(np.pi / 2, abs=1e-16)
    assert out[3] == pytest.approx(np.pi / 4, abs=1e-16)
