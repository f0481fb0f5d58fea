"""Shared fixtures and hypothesis profiles."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("dev", max_examples=25, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

#: the batch shapes every generic test runs over (docs/design.md)
BATCH_SHAPES = [(), (1,), (3, 1, 2)]


@pytest.fixture(autouse=True)
def _seed_pinocchio():
    """Pinocchio's own RNG (SE3.Random, Motion.Random, randomConfiguration) is seeded per test."""
    try:
        import pinocchio
    except ImportError:  # the core tests need no Pinocchio
        return
    pinocchio.seed(20261214)


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


@pytest.fixture(params=BATCH_SHAPES, ids=lambda s: f"batch{s}")
def batch_shape(request):
    return request.param


#: marker -> variable: with the variable = 1 (set by .ci/run) a skipped test of that marker fails
REQUIRED_MARKERS = {"browser": "DUALKIN_REQUIRE_BROWSER", "notebook": "DUALKIN_REQUIRE_NOTEBOOK"}


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """With DUALKIN_REQUIRE_BROWSER=1 a skipped browser test is a failure, with
    DUALKIN_REQUIRE_NOTEBOOK=1 a skipped notebook test (both set by .ci/run)."""
    outcome = yield
    report = outcome.get_result()
    if not report.skipped:
        return
    for marker, variable in REQUIRED_MARKERS.items():
        if os.environ.get(variable) == "1" and item.get_closest_marker(marker) is not None:
            report.outcome = "failed"
            report.longrepr = f"{marker} test skipped but {variable}=1: {report.longrepr}"
            return
