"""``warm_up``: compile (or load from numba's cache) the kernels of inverse kinematics."""

from __future__ import annotations

import time

__all__ = ["warm_up"]


def warm_up() -> dict:
    """One small solve on the all-joints model, so that the compiled step kernel
    (:mod:`dualkin.ik._kernels`) is built; ``{what: seconds}`` (``dualkin compile``)."""
    from ..bridge import DualModel
    from ..robots import all_joints_model, random_configurations
    from .solver import solve

    model = all_joints_model()
    dm = DualModel(model)
    q = random_configurations(model, 8, rng=12345)  # (not the seeds: those use seed=0)
    targets = dm.forward_kinematics(q).frame_placement(dm.nframes - 1)
    t = time.perf_counter()
    solve(dm, dm.nframes - 1, targets, max_iterations=2, restarts=0, backend="numba")
    return {"inverse kinematics step": time.perf_counter() - t}
