"""The end-effector pose of a moving robot, integrated in Cayley-n coordinates.

A smooth joint trajectory q(t) = q0 + a sin(2πt/T + φ) drives panda; dual FK with
velocities gives the end effector's spatial twist ω(t) + εv(t) (Pinocchio WORLD). The
kinematic equation v̇ = dcay_n(v)⁻¹ ω (paper Eq. 90) is integrated with RK4 by
``dualkin.kinematics.integrate`` in Cayley-n coordinates for several n (and as a unit dual
quaternion, Eq. 75), from the dual-FK pose at t = 0; the twist at every RK4 stage time comes
from one batched dual-FK call. Printed per form: the error of the
integrated pose against dual FK at every step, the chart switches and the branches the
coordinates visited.

    python examples/cayley_integration.py [--robot panda] [--orders 1 2 3 4] [--steps 400]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from dualkin.algebra import DualVector
from dualkin.bridge.model import DualModel
from dualkin.kinematics import integrate
from dualkin.robots import load

TOLERANCE = 1e-6


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="panda")
    ap.add_argument("--orders", type=int, nargs="+", default=[1, 2, 3, 4])
    ap.add_argument("--steps", type=int, default=400, help="RK4 steps over one period")
    ap.add_argument("--period", type=float, default=4.0, help="seconds")
    ap.add_argument("--amplitude", type=float, default=0.8, help="rad (or m)")
    args = ap.parse_args(argv)

    robot = load(args.robot, geometry=False)
    model = robot.model
    if model.nq != model.nv:
        print(f"cayley_integration: {args.robot} has nq != nv; pick a robot with only"
              " revolute/prismatic joints")
        return 2
    dm = DualModel(model, robot.name)
    fid = robot.end_effector_id
    lo, hi = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    refs = list(model.referenceConfigurations)
    q0 = np.array(refs[0].data()) if refs else np.clip(np.zeros(model.nq), lo, hi)
    # amplitudes that keep q0 ± a inside the limits
    a = np.minimum(args.amplitude, 0.95 * np.minimum(q0 - lo, hi - q0))
    a = np.where(np.isfinite(a), np.maximum(a, 0.0), args.amplitude)
    phase = 2 * np.pi * 0.618 * np.arange(model.nv)
    w = 2 * np.pi / args.period

    def joint_state(t):
        t = np.asarray(t, dtype=float)[..., None]
        return q0 + a * np.sin(w * t + phase), a * w * np.cos(w * t + phase)

    # RK4 evaluates the twist at multiples of h/2: one batched dual FK on that grid
    h = args.period / args.steps
    grid = np.arange(2 * args.steps + 1) * (h / 2)
    q_grid, v_grid = joint_state(grid)
    tw_grid = dm.forward_kinematics(q_grid, v_grid).frame_twist(fid, "world")

    def twist(t):
        j = int(round(t / (h / 2)))
        if abs(grid[j] - t) > 1e-9:                     # off the grid: one more FK
            q, v = joint_state(t)
            tw = dm.forward_kinematics(q, v).frame_twist(fid, "world")
            return DualVector(tw.real, tw.dual)
        return DualVector(tw_grid.real[j], tw_grid.dual[j])

    q_start, _ = joint_state(0.0)
    pose0 = dm.forward_kinematics(q_start).frame_placement(fid)
    print(f"{robot.name}: end effector '{robot.end_effector}', {args.steps} RK4 steps of"
          f" {h * 1e3:.1f} ms over {args.period:g} s, joint amplitudes up to {a.max():.2f}")
    worst = 0.0
    forms = [f"cayley{n}" for n in args.orders] + ["dual_quaternion"]
    for form in forms:
        out = integrate(twist, pose0, (0.0, args.period), form, method="rk4", step=h)
        q_t, _ = joint_state(out.times)
        truth = dm.forward_kinematics(q_t).frame_placement(fid).matrix()
        err = float(np.abs(out.poses.matrix() - truth).max())
        worst = max(worst, err)
        line = f"  {form:16s} pose error vs dual FK (max over steps) {err:.1e}"
        if out.branches is not None:
            kinds = sorted({s.kind for s in out.switches})
            line += (f"; {len(out.switches)} chart switches"
                     + (f" ({', '.join(kinds)})" if kinds else "")
                     + f"; branches visited {sorted(set(np.ravel(out.branches).tolist()))}")
        print(line)
    ok = worst <= TOLERANCE
    print(f"cayley_integration: {'OK' if ok else 'FAILED'} (worst pose error {worst:.1e}"
          f" {'<=' if ok else '>'} {TOLERANCE:g})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
