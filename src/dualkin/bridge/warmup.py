"""``warm_up``: compile (or load from numba's cache) every kernel of the engine.

Kept apart from :mod:`dualkin.bridge.engine`, which never imports the model module (it
sits at the bottom of the bridge), because it builds a model of its own.
"""

from __future__ import annotations

import numpy as np

from .model import DualModel

__all__ = ["warm_up"]


def warm_up() -> dict:
    """Compile (or load from numba's cache) every compiled kernel; ``{what: seconds}``.

    Runs each batched entry point once on a small model with every joint kind: FK with and
    without velocities, frames, twists in every reference frame, Jacobians, Cayley-n
    coordinates and their rates. ``dualkin compile`` calls it, e.g. when building an image.
    """
    import time

    from ..robots.all_joints import all_joints_model

    dm = DualModel(all_joints_model())
    n = 512  # enough poses for the compiled Cayley and tangent paths
    q = np.tile(dm.neutral(), (n, 1))
    v = np.ones((n, dm.nv))
    out = {}

    def step(what, fn):
        t = time.perf_counter()
        value = fn()
        out[what] = time.perf_counter() - t
        return value

    step("forward kinematics", lambda: dm.forward_kinematics(q, backend="numba"))
    res = step("forward kinematics with twists", lambda: dm.forward_kinematics(q, v, backend="numba"))
    step("frames and twists", lambda: [res.frame_twists(r) for r in ("local", "world", "lwa")])
    step("Jacobians", lambda: (res.joint_jacobians(), res.frame_jacobian(1, "local"),
                               res.frame_jacobian(1, "local_world_aligned")))
    step("Cayley-n coordinates and rates", lambda: res.cayley_rates(3, joint=1))
    return out
