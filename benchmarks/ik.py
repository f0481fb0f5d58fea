"""Batched inverse kinematics (``dualkin.ik.solve``) against Pinocchio's CLIK recipe (issue 17).

    python benchmarks/ik.py                                   # panda, ur5, talos_arm; N = 10⁴
    python benchmarks/ik.py --n 2000 --rounds 1               # a quicker look
    python benchmarks/ik.py --robots panda --restarts 5 39 --recipe-restarts 39

Targets: the FK of N random configurations within the joint limits (one seeded draw per
robot); first seeds: N other random configurations within the limits, the same for both
solvers; each solver draws its restart seeds from its own seeded generator. Per robot:

* ``dualkin.ik.solve(dm, frame, targets, q0, max_iterations=100, restarts=R)`` for each R
  of ``--restarts`` (default 5 and 39);
* the recipe a new user writes from Pinocchio's inverse-geometry example, looped in Python
  over the targets: ``log6`` error of target⁻¹·current, ``Jlog6`` × the LOCAL frame Jacobian,
  damped least squares with λ = max(1e-12, 1e-3·min(1, ‖err‖²)), ``pin.integrate`` with
  dt = 1, clamped to the limits, stop at ‖err‖ < tol; 100 iterations per attempt and
  ``--recipe-restarts`` (39) new random seeds.

Success is judged the same way for both, by Pinocchio: ``framesForwardKinematics`` of the
returned q, position error ≤ 1e-9 m and rotation angle ≤ 1e-9 rad (``--judge``), every
coordinate within [lowerPositionLimit, upperPositionLimit]. Throughput = solved targets /
wall time. The two are alternated (dualkin, recipe, dualkin, … for ``--rounds`` rounds) and
the table gives the median time per solver; the kernels are compiled before timing. The
machine is a shared 2-core VM: times vary from run to run (benchmarks/README.md).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import pinocchio as pin

import dualkin.robots
from dualkin.bridge import DualModel
from dualkin.bridge.ik_reference import judge, recipe
from dualkin.ik import solve

ROBOTS = {"panda": None, "ur5": "tool0", "talos_arm": None}


def run_robot(name, frame, args, rows):
    robot = dualkin.robots.load(name, geometry=False)
    model = robot.model
    frame = frame or robot.end_effector
    dm = DualModel(model, name)
    fid = model.getFrameId(frame)
    N = args.n
    qt = dualkin.robots.random_configurations(model, N, rng=args.seed)
    q0 = dualkin.robots.random_configurations(model, N, rng=args.seed + 1)
    H = dm.forward_kinematics(qt).frame_placement(frame).homogeneous().copy()
    targets = [pin.SE3(h) for h in H]
    solve(dm, frame, H[:16], q0[:16], restarts=1)  # compile / load the kernels

    times = {R: [] for R in args.restarts}
    times["recipe"] = []
    results = {}
    for _ in range(args.rounds):
        for R in args.restarts:
            t = time.perf_counter()
            res = solve(dm, frame, H, q0, max_iterations=100, restarts=R, seed=args.seed + 2)
            times[R].append(time.perf_counter() - t)
            results[R] = (res.q, res.attempts, res.iterations)
        if not args.skip_recipe:
            sub = slice(0, args.recipe_n or N)
            t = time.perf_counter()
            qr, att = recipe(model, fid, targets[sub], q0[sub], restarts=args.recipe_restarts,
                             seed=args.seed + 3)
            times["recipe"].append(time.perf_counter() - t)
            results["recipe"] = (qr, att, None)
    for key, (q, att, its) in results.items():
        n_k = q.shape[0]
        ok, err = judge(model, fid, targets[:n_k], q, args.judge)
        t = statistics.median(times[key])
        label = f"dualkin.ik, restarts ≤ {key}" if key != "recipe" else \
            f"Pinocchio recipe, restarts ≤ {args.recipe_restarts}"
        rows.append(dict(robot=name, frame=frame, solver=label, N=n_k,
                         success=100.0 * ok.mean(), first=100.0 * np.mean(ok & (att == 1)),
                         attempts=float(att.mean()),
                         iterations=float(its.mean()) if its is not None else float("nan"),
                         time=t, rate=ok.sum() / t))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robots", nargs="+", default=list(ROBOTS))
    ap.add_argument("--n", type=int, default=10_000, help="targets per robot")
    ap.add_argument("--restarts", type=int, nargs="+", default=[5, 39])
    ap.add_argument("--recipe-restarts", type=int, default=39)
    ap.add_argument("--recipe-n", type=int, default=0, help="time the recipe on the first "
                    "RECIPE_N targets only (0: all)")
    ap.add_argument("--skip-recipe", action="store_true")
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--judge", type=float, default=1e-9)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    rows = []
    for name in args.robots:
        run_robot(name, ROBOTS.get(name), args, rows)
    print(f"\n| robot | frame | solver | N | success (≤ {args.judge:g}, in limits) | solved at "
          "attempt 1 | mean attempts | mean iterations | time (s) | solved / s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        its = "—" if np.isnan(r["iterations"]) else f"{r['iterations']:.1f}"
        print(f"| {r['robot']} | {r['frame']} | {r['solver']} | {r['N']} | {r['success']:.2f} % "
              f"| {r['first']:.1f} % | {r['attempts']:.2f} | {its} | {r['time']:.2f} | "
              f"{r['rate']:.0f} |")
    for name in args.robots:
        rec = [r for r in rows if r["robot"] == name and r["solver"].startswith("Pinocchio")]
        if rec:
            for r in rows:
                if r["robot"] == name and r is not rec[0]:
                    print(f"{name}: {r['solver']}: {r['rate'] / rec[0]['rate']:.1f}× the "
                          "recipe's solved targets per second")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
