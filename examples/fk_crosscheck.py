"""Batched dual forward kinematics, cross-checked against Pinocchio.

For each robot, N random configurations go through ``DualModel.forward_kinematics`` in one
call (unit dual quaternions r + ε½pr, batch (N, njoints)); every joint and frame placement
is compared with Pinocchio's ``forwardKinematics`` / ``updateFramePlacements`` run one
configuration at a time.

    python examples/fk_crosscheck.py                 # panda ur5 solo12 all_joints
    python examples/fk_crosscheck.py talos --n 500

Exits 1 if an error exceeds the tolerance.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import pinocchio as pin

from dualkin.bridge.model import DualModel
from dualkin.robots import load, random_configurations

TOLERANCE = 1e-12


def crosscheck(name: str, n: int, seed: int) -> float:
    model = load(name, geometry=False).model
    Q = random_configurations(model, n, rng=seed)
    dm = DualModel(model, name)
    t0 = time.perf_counter()
    res = dm.forward_kinematics(Q)
    oMi = res.placements.matrix()                       # (n, njoints, 4, 4)
    oMf = res.frame_placements.matrix()                 # (n, nframes, 4, 4)
    t_dual = time.perf_counter() - t0
    data = model.createData()
    err_j = err_f = 0.0
    for k in range(n):
        pin.forwardKinematics(model, data, Q[k])
        pin.updateFramePlacements(model, data)
        err_j = max(err_j, max(np.abs(oMi[k, i] - data.oMi[i].homogeneous).max()
                               for i in range(model.njoints)))
        err_f = max(err_f, max(np.abs(oMf[k, f] - data.oMf[f].homogeneous).max()
                               for f in range(model.nframes)))
    scale = max(1.0, float(np.abs(oMi[..., :3, 3]).max()))
    err = max(err_j, err_f) / scale
    print(f"{name:12s} nq = {model.nq:3d}, {model.njoints - 1:3d} joints, {model.nframes:3d} frames,"
          f" {n} configurations: joints {err_j:.1e}, frames {err_f:.1e} (max abs);"
          f" dual FK {1e6 * t_dual / n:.1f} µs per configuration (batched)")
    return err


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("robots", nargs="*", default=["panda", "ur5", "solo12", "all_joints"])
    ap.add_argument("--n", type=int, default=200, help="configurations per robot")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    worst = max(crosscheck(name, args.n, args.seed) for name in args.robots)
    if worst > TOLERANCE:
        print(f"fk_crosscheck: FAILED (scale-relative error {worst:.1e} > {TOLERANCE:g})")
        return 1
    print(f"fk_crosscheck: OK (scale-relative error {worst:.1e} <= {TOLERANCE:g})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
