"""Twist propagation in dual form: every frame's twist in three reference frames, against
Pinocchio and against finite differences of the dual-FK placements.

The LOCAL twist recursion vᵢ = Δ(ᵖMᵢ)ᵀ v_parent + S q̇ runs batched in
``DualModel.forward_kinematics(q, v)``; a frame's WORLD (spatial) twist ω + εv is
vect(Ṙ Rᵀ) of the orthogonal dual tensor R = (I + εp̃)Q — ω the angular velocity, v the
velocity of the point at the world origin. Checks, per robot:

* ``frame_twists(ref)`` == ``pin.getFrameVelocity(model, data, f, ref)`` for LOCAL, WORLD,
  LOCAL_WORLD_ALIGNED (every frame, N random states);
* the WORLD twist == the central difference (step h) of the dual-FK placement along
  q(t) = q ⊕ t v: ω̂ ≈ log(T(h) T(−h)⁻¹) / 2h;
* the end effector's instantaneous screw axis (point, direction, pitch) from the twist.

    python examples/twist_propagation.py [ROBOT ...] [--n N]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pinocchio as pin

from dualkin.bridge.model import DualModel
from dualkin.robots import load, random_configurations, random_velocities

TOLERANCE = 1e-11
FD_TOLERANCE = 1e-7
REFERENCES = {"local": pin.LOCAL, "world": pin.WORLD,
              "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}


def check(name: str, n: int, seed: int) -> tuple[float, float]:
    robot = load(name, geometry=False)
    model = robot.model
    dm = DualModel(model, name)
    Q = random_configurations(model, n, rng=seed)
    V = random_velocities(model, n, rng=seed + 1)
    res = dm.forward_kinematics(Q, V)
    data = model.createData()
    errors = {}
    for ref, pref in REFERENCES.items():
        tw = res.frame_twists(ref).vector6()                  # (n, nframes, 6) [v, ω]
        e = 0.0
        for k in range(n):
            pin.forwardKinematics(model, data, Q[k], V[k])
            pin.updateFramePlacements(model, data)
            ref_v = np.array([pin.getFrameVelocity(model, data, f, pref).vector
                              for f in range(model.nframes)])
            e = max(e, float(np.abs(tw[k] - ref_v).max()))
        errors[ref] = e
    # finite differences of the dual-FK placements along q ⊕ t v
    h = 1e-5
    fid = robot.end_effector_id
    Qp = np.array([pin.integrate(model, q, h * v) for q, v in zip(Q, V)])
    Qm = np.array([pin.integrate(model, q, -h * v) for q, v in zip(Q, V)])
    Tp = dm.forward_kinematics(Qp).frame_placement(fid).matrix()
    Tm = dm.forward_kinematics(Qm).frame_placement(fid).matrix()
    fd = np.array([pin.log6(pin.SE3(a @ np.linalg.inv(b))).vector / (2 * h)
                   for a, b in zip(Tp, Tm)])
    world = res.frame_twist(fid, "world")
    err_fd = float(np.abs(fd - world.vector6()).max())
    w, v = world.real[0], world.dual[0]
    point = np.cross(w, v) / (w @ w)
    pitch = (w @ v) / (w @ w)
    print(f"{name:12s} {n} states, {model.nframes} frames: vs pin.getFrameVelocity "
          + ", ".join(f"{r} {e:.1e}" for r, e in errors.items())
          + f"; WORLD vs finite difference {err_fd:.1e}")
    print(f"{'':12s} end effector '{robot.end_effector}', state 0: |ω| = {np.linalg.norm(w):.3f}"
          f" rad/s, screw axis through {np.round(point, 3).tolist()} along"
          f" {np.round(w / np.linalg.norm(w), 3).tolist()}, pitch {pitch:.4f} m/rad")
    return max(errors.values()), err_fd


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("robots", nargs="*", default=["panda", "solo12", "all_joints"])
    ap.add_argument("--n", type=int, default=20, help="random states per robot")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    results = [check(name, args.n, args.seed) for name in args.robots]
    e_pin = max(r[0] for r in results)
    e_fd = max(r[1] for r in results)
    ok = e_pin <= TOLERANCE and e_fd <= FD_TOLERANCE
    print(f"twist_propagation: {'OK' if ok else 'FAILED'} (vs Pinocchio {e_pin:.1e} <="
          f" {TOLERANCE:g}, vs finite differences {e_fd:.1e} <= {FD_TOLERANCE:g})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
