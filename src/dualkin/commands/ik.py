"""``dualkin ik``: inverse kinematics of one frame in Cayley-n coordinates (dualkin.ik)."""

from __future__ import annotations

import argparse

NAME = "ik"
ORDER = 25
HELP = "inverse kinematics of a frame in Cayley-n coordinates, checked with Pinocchio's FK"
DESCRIPTION = """\
Solve q such that the frame's placement is the target: the error of every iteration is the
Cayley-n coordinates (automatic branch) of target⁻¹·current, the step a bound-constrained
damped least-squares step on dcay_n⁻ᵀ·J (docs/ik.md). Prints the solution, its pose error
by Pinocchio's forward kinematics, the iterations and attempts. With --targets, N targets
are solved in one batch and summarised. --bench solves random reachable targets with
dualkin and with Pinocchio's inverse-geometry recipe (looped over the targets, 39 restarts)
and prints success and solved targets per second of both.

examples:
  dualkin ik panda --target 0.4 0.1 0.5 1 0 0 0          # x y z qx qy qz qw
  dualkin ik ur5 --frame tool0 --targets poses.npy --out q.npy
  dualkin ik panda --bench --bench-targets 2000
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    from . import integer, number, output_file

    p.description = DESCRIPTION
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("robot", nargs="?", default="panda",
                   help="robot name or URDF/MJCF path (default: panda)")
    p.add_argument("--frame", help="frame name or index 0 … nframes-1 (default: the robot's"
                   " end effector)")
    p.add_argument("--target", nargs="+", metavar="X",
                   help="the target pose: x y z qx qy qz qw (Pinocchio's XYZQUAT, a unit"
                   " quaternion)")
    p.add_argument("--targets", metavar="FILE",
                   help="N target poses: a .npy file of (N, 7) XYZQUAT rows or (N, 4, 4)"
                   " matrices")
    p.add_argument("--q0", nargs="+", metavar="Q",
                   help="the first seed: nq numbers or 'neutral' (default: random within the"
                   " limits, from --seed)")
    p.add_argument("--n", type=integer(2), default=3,
                   help="order of the Cayley coordinates, >= 2 (default 3)")
    p.add_argument("--tol", type=number(positive=True), default=1e-10,
                   help="success threshold on the pose error, m and rad (default 1e-10)")
    p.add_argument("--max-iterations", type=integer(1), default=100,
                   help="iterations per attempt, >= 1 (default 100)")
    p.add_argument("--restarts", type=integer(0), default=5,
                   help="new random seeds after a failed attempt, >= 0 (default 5)")
    p.add_argument("--mode", choices=("pose", "position", "orientation"), default="pose",
                   help="what to match (default pose)")
    p.add_argument("--no-limits", action="store_true", help="ignore the joint limits")
    p.add_argument("--seed", type=integer(0), default=0,
                   help="seed of the random seeds (and of --bench's targets), >= 0")
    p.add_argument("--out", metavar="FILE", type=output_file("output"),
                   help="write the solutions q (N, nq) to this .npy file")
    p.add_argument("--bench", action="store_true",
                   help="compare with Pinocchio's recipe on random reachable targets")
    p.add_argument("--bench-targets", type=integer(1), default=500,
                   help="how many targets --bench solves (default 500)")
    p.add_argument("--mimic", action="store_true", help="build URDF <mimic> tags as mimic joints")
    p.add_argument("--precision", type=integer(0), default=6,
                   help="digits printed, >= 0 (default 6)")


def _targets(args, robot):
    """``(N, 4, 4)`` target matrices from --target or --targets (UsageError naming them)."""
    import numpy as np

    from ..cli import UsageError
    from . import numbers, placements_from_xyzquat

    if args.target is not None and args.targets is not None:
        raise UsageError("give --target or --targets, not both", "--target")
    if args.target is not None:
        xyzquat = numbers(args.target, 7, "--target", "x y z qx qy qz qw", robot.name)[None]
    elif args.targets is not None:
        try:
            arr = np.load(args.targets, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise UsageError(f"cannot read {args.targets}: {exc}", "--targets") from None
        arr = np.asarray(arr, dtype=float)
        if arr.ndim == 3 and arr.shape[1:] == (4, 4):
            if not np.all(np.isfinite(arr)):
                raise UsageError(f"{args.targets} holds NaN or infinite entries", "--targets")
            return arr
        if arr.ndim != 2 or arr.shape[1] != 7 or len(arr) == 0:
            raise UsageError(f"expected (N, 7) XYZQUAT rows or (N, 4, 4) matrices in "
                             f"{args.targets}, got an array of shape {arr.shape}", "--targets")
        xyzquat = arr
    else:
        raise UsageError("a target is needed: --target x y z qx qy qz qw, --targets FILE or"
                         " --bench", "--target")
    return placements_from_xyzquat(xyzquat, "--targets" if args.targets else "--target")


def _q0(args, robot):
    import numpy as np

    from . import numbers

    if args.q0 is None:
        return None
    if len(args.q0) == 1 and args.q0[0] == "neutral":
        from ..robots import named_configuration

        return named_configuration(robot.model, "neutral")
    return np.asarray(numbers(args.q0, robot.model.nq, "--q0", "nq", robot.name,
                              keywords=("neutral",)))


def run(args) -> int:
    import numpy as np

    from ..bridge import DualModel
    from ..cli import UsageError
    from . import frame_index, load_robot

    robot = load_robot(args.robot, mimic=args.mimic, geometry=False)
    model = robot.model
    names = [f.name for f in model.frames]
    fid = frame_index(args.frame if args.frame is not None else robot.end_effector, names,
                      robot.name)
    dm = DualModel(model, robot.name)
    if args.bench:
        if args.target is not None or args.targets is not None:
            raise UsageError("--bench draws its own targets: drop --target/--targets",
                             "--bench")
        return _bench(args, robot, dm, fid)
    H = _targets(args, robot)
    q0 = _q0(args, robot)
    from ..bridge.ik_reference import pose_errors
    from ..ik import solve

    try:
        res = solve(dm, fid, H, q0, n=args.n, tol=args.tol,
                    max_iterations=args.max_iterations, restarts=args.restarts,
                    joint_limits=not args.no_limits, mode=args.mode, seed=args.seed)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    pos, ang = pose_errors(model, fid, H, res.q)
    prec = args.precision
    N = len(H)
    print(f"dualkin ik — robot '{robot.name}', frame {fid} '{names[fid]}', {N} target"
          f"{'s' if N != 1 else ''}, Cayley-{args.n}, mode {args.mode}, tol {args.tol:g}")
    if N == 1:
        q = ", ".join(f"{x:.{prec}f}" for x in res.q[0])
        print(f"  q = [{q}]")
        print(f"  {'solved' if res.success[0] else 'NOT solved'} in {int(res.iterations[0])}"
              f" iterations, {int(res.attempts[0])} attempt"
              f"{'s' if res.attempts[0] != 1 else ''}")
        print(f"  pose error by Pinocchio's FK: position {pos[0]:.2e} m, rotation"
              f" {ang[0]:.2e} rad")
    else:
        print(f"  solved {int(res.success.sum())} of {N} ({100 * res.success_rate:.2f} %);"
              f" mean iterations {float(np.mean(res.iterations)):.1f}, mean attempts"
              f" {float(np.mean(res.attempts)):.2f}")
        print(f"  pose error by Pinocchio's FK: position max {pos.max():.2e} m, rotation max"
              f" {ang.max():.2e} rad (solved targets: {pos[res.success].max(initial=0):.2e} m,"
              f" {ang[res.success].max(initial=0):.2e} rad)")
    if args.out is not None:
        np.save(args.out, res.q)
        print(f"wrote {args.out} ({N} × {model.nq} configurations)")
    return 0 if bool(np.all(res.success)) else 1


def _bench(args, robot, dm, fid) -> int:
    import time

    from ..bridge.ik_reference import judge, recipe
    from ..ik import solve
    from ..robots import random_configurations

    model = robot.model
    N = args.bench_targets
    qt = random_configurations(model, N, rng=args.seed)
    q0 = random_configurations(model, N, rng=args.seed + 1)
    H = dm.forward_kinematics(qt).frame_placement(fid).homogeneous().copy()
    solve(dm, fid, H[:8], q0[:8], restarts=0, max_iterations=2)  # compile / load kernels
    rows = []
    t = time.perf_counter()
    res = solve(dm, fid, H, q0, n=args.n, max_iterations=args.max_iterations,
                restarts=args.restarts, seed=args.seed + 2)
    dt = time.perf_counter() - t
    ok, _ = judge(model, fid, H, res.q, 1e-9)
    rows.append((f"dualkin.ik, restarts ≤ {args.restarts}", ok, dt))
    t = time.perf_counter()
    qr, _ = recipe(model, fid, H, q0, restarts=39, max_iterations=args.max_iterations,
                   seed=args.seed + 3)
    dt = time.perf_counter() - t
    ok_r, _ = judge(model, fid, H, qr, 1e-9)
    rows.append(("Pinocchio recipe, restarts ≤ 39", ok_r, dt))
    print(f"dualkin ik --bench — robot '{robot.name}', frame '{model.frames[fid].name}', {N}"
          f" random reachable targets, {args.max_iterations} iterations per attempt; success ="
          f" ≤ 1e-9 m and rad by Pinocchio's FK, within the limits")
    print(f"  {'solver':<34} {'success':>9} {'time (s)':>9} {'solved/s':>9}")
    for label, good, seconds in rows:
        print(f"  {label:<34} {100 * good.mean():8.2f}% {seconds:9.2f} {good.sum() / seconds:9.0f}")
    rate = [good.sum() / seconds for _, good, seconds in rows]
    print(f"  throughput ratio: {rate[0] / rate[1]:.1f}× the recipe's solved targets per second"
          if rate[1] > 0 else "  the recipe solved nothing")
    return 0
