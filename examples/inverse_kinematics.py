"""Batched inverse kinematics in Cayley-n coordinates, judged by Pinocchio.

N reachable targets (the FK of random configurations within the limits) and up to N
half-turn targets (the seed's pose with the first joint turned by π: a relative rotation of
π between seed and target, where a principal Cayley-n chart alone would be singular) are
solved in one ``dualkin.ik.solve`` call each; every returned q is checked with Pinocchio's
``framesForwardKinematics`` (≤ 1e-9 m and rad) and against the joint limits. A few
unreachable targets (2 m beyond the workspace) end unsolved but finite, within the limits.

    python examples/inverse_kinematics.py                 # panda, N = 1000
    python examples/inverse_kinematics.py ur5 --n 300

Exits 1 if fewer than 99 % of the reachable or of the half-turn targets are solved, if an
unreachable one is reported solved, or if a returned q leaves the limits or is not finite.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from dualkin.bridge import DualModel
from dualkin.bridge.ik_reference import judge
from dualkin.ik import solve
from dualkin.robots import load, random_configurations

TOLERANCE = 1e-9


def half_turns(model, dm, frame, seeds):
    """``(targets, seeds)`` at a relative half-turn: each target is the frame's pose with the
    first joint (revolute) turned by ±π from its seed, so the target is reachable and
    target⁻¹·seed pose is a rotation by π; seeds whose first joint cannot turn by π within
    its limits are dropped."""
    j = model.joints[1]
    if j.nq != 1 or not j.shortname().startswith("JointModelR"):
        raise SystemExit(f"inverse_kinematics: the half-turn targets turn the first joint, "
                         f"which must be revolute; {model.names[1]} is {j.shortname()}")
    i = j.idx_q
    lo, hi = model.lowerPositionLimit[i], model.upperPositionLimit[i]
    turned = seeds.copy()
    turned[:, i] = np.where(seeds[:, i] + np.pi <= hi, seeds[:, i] + np.pi, seeds[:, i] - np.pi)
    keep = (turned[:, i] >= lo) & (turned[:, i] <= hi)
    targets = dm.forward_kinematics(turned[keep]).frame_placement(frame).homogeneous()
    return targets, seeds[keep]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("robot", nargs="?", default="panda")
    ap.add_argument("--frame", help="default: the robot's end effector")
    ap.add_argument("--n", type=int, default=1000, help="targets per kind")
    args = ap.parse_args(argv)
    robot = load(args.robot, geometry=False)
    model = robot.model
    frame = args.frame or robot.end_effector
    fid = model.getFrameId(frame)
    dm = DualModel(model, robot.name)
    goals = random_configurations(model, args.n, rng=1)
    reachable = dm.forward_kinematics(goals).frame_placement(frame).homogeneous()
    seeds = random_configurations(model, args.n, rng=2)
    far = reachable[:5].copy()
    far[:, :3, 3] += 2.0 * far[:, :3, 3] / np.linalg.norm(far[:, :3, 3], axis=1)[:, None]
    solve(dm, frame, reachable[:8], seeds[:8], max_iterations=2)  # compile / load kernels

    failed = 0
    print(f"inverse_kinematics: {robot.name}, frame '{frame}', Cayley-3, 100 iterations per"
          f" attempt, at most 5 restarts")
    turn_targets, turn_seeds = half_turns(model, dm, frame, seeds)
    for label, targets, q0 in (("reachable", reachable, None),
                               ("half-turn", turn_targets, turn_seeds),
                               ("unreachable", far, None)):
        t = time.perf_counter()
        res = solve(dm, frame, targets, q0)
        dt = time.perf_counter() - t
        ok, err = judge(model, fid, targets, res.q, TOLERANCE)
        inside = bool(np.all((res.q >= model.lowerPositionLimit)
                             & (res.q <= model.upperPositionLimit)))
        worst = f"worst solved {err[ok].max():.1e}" if ok.any() else f"best {err.min():.2f}"
        print(f"  {label:<11} {len(targets):5d} targets: {100 * ok.mean():6.2f} % solved by"
              f" Pinocchio's FK (error: {worst}), mean iterations {res.iterations.mean():5.1f},"
              f" mean attempts {res.attempts.mean():.2f}, {dt:.2f} s; q within the limits:"
              f" {inside}")
        if label == "unreachable":
            failed += int(ok.any() or not np.all(np.isfinite(res.q)) or not inside)
        else:
            failed += int(ok.mean() < 0.99 or not inside)
    print("inverse_kinematics: " + ("OK" if not failed else "FAILED"))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
