"""``dualkin validate``: cross-check dual kinematics against Pinocchio, one row per robot."""

from __future__ import annotations

import argparse

NAME = "validate"
ORDER = 20
HELP = "cross-check placements, twists and Jacobians against Pinocchio on random configurations"
DESCRIPTION = """\
Cross-check the dual kinematics of robots against Pinocchio on random configurations
(half inside the joint limits, half outside) and velocities: placements of every joint
and frame (oMi, liMi, oMf), twists (data.v, getVelocity, getFrameVelocity in LOCAL, WORLD,
LOCAL_WORLD_ALIGNED) and Jacobians (computeJointJacobians, getJointJacobian,
getFrameJacobian in the three frames). Errors are scale-relative:
max|ours − Pinocchio| / max(1, max|Pinocchio|) per object, worst over objects and samples.
Pass: placements ≤ 1e-12, twists and Jacobians ≤ 1e-11. The exit code is 1 if any robot
fails (or raises), 0 otherwise; robots this Pinocchio cannot load are reported as skipped.

Any number of samples runs in bounded memory: the dual side goes through the chunked
driver (dualkin.bridge.chunked; the compiled numba kernel by default, --backend numpy
checks the numpy reference instead), and each chunk is compared with Pinocchio's values
for the same configurations before the next is drawn. Pinocchio is looped from Python
(about 0.25 ms per panda configuration), so 10^6 samples take minutes; a progress bar
shows on stderr when it is a terminal (--progress / --no-progress to force). Jacobians
(about 10x dearer) are checked on the first min(K, --jacobian-samples) samples, 1000 by
default, half inside and half outside the limits; the K column counts all samples and the
line after the summary says how many had their Jacobians checked.

examples:
  dualkin validate                   # panda
  dualkin validate ur5 solo12 talos+mimic --samples 200
  dualkin validate --all --json validate.json
  dualkin validate panda --samples 1000000       # bounded memory, progress bar
  dualkin validate panda --backend numpy --no-jacobians
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    from . import integer, output_file

    p.add_argument(
        "robots",
        nargs="*",
        metavar="ROBOT",
        help="robot names or paths; append '+mimic' for the mimic variant (default: panda)",
    )
    p.add_argument(
        "--all",
        action="store_true",
        help="every example robot, their mimic variants, the robots/ files and all_joints",
    )
    p.add_argument(
        "--samples", type=integer(1), default=100,
        help="random configurations per robot, >= 1 (100); any number, in bounded memory",
    )
    p.add_argument("--seed", type=integer(0), default=0, help="random seed, >= 0 (0)")
    p.add_argument("--json", metavar="FILE", type=output_file("JSON"),
                   help="also write the reports as JSON")
    p.add_argument("--no-jacobians", action="store_true", help="skip the Jacobian checks")
    p.add_argument(
        "--inside-limits", action="store_true", help="draw every configuration inside the limits"
    )
    p.add_argument(
        "--jacobian-samples", type=integer(1), default=1000, metavar="J",
        help="check the Jacobians on at most J of the samples (1000; half inside, half outside)",
    )
    p.add_argument(
        "--backend", choices=("auto", "numba", "numpy"), default="auto",
        help="dual side to check: the numba kernel, the numpy reference, or auto (the kernel"
        " when numba is installed; the default)",
    )
    p.add_argument(
        "--chunk-size", type=integer(1), default=None, metavar="N",
        help="configurations per chunk (default: from a 128 MB budget and the robot's size)",
    )
    p.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=None,
        help="progress bar on stderr (default: when stderr is a terminal)",
    )


def run(args) -> int:
    import sys

    from ..bridge import validate as V
    from ..cli import UsageError

    try:
        backend = V.resolve_backend(args.backend)
    except ImportError as exc:
        raise UsageError(str(exc), "--backend") from None
    show = sys.stderr.isatty() if args.progress is None else args.progress
    if args.all and args.robots:
        raise UsageError("not allowed with argument ROBOT: give robot names or --all, not both",
                         "--all")
    if args.all:
        targets = V.validation_targets()
    else:
        targets = []
        for name in args.robots or ["panda"]:
            mimic = name.endswith("+mimic")
            targets.append((name[: -len("+mimic")] if mimic else name, mimic))
    _check_names(targets)
    if backend == "numba":  # compile or load the kernels now, so that no timing includes it
        from ..bridge.warmup import warm_up

        if show:
            print("loading the kernels (the first run on a machine compiles them, ~30 s)",
                  file=sys.stderr, flush=True)
        warm_up()
    width = max(12, max(len(n) + (6 if m else 0) for n, m in targets) + 1)
    print(V.format_header(width), flush=True)

    def progress(rep):
        print(V.format_row(rep, width), flush=True)

    try:
        reports = V.validate_many(
            targets,
            progress=progress,
            samples=args.samples,
            seed=args.seed,
            outside_limits=not args.inside_limits,
            jacobians=not args.no_jacobians,
            jacobian_samples=args.jacobian_samples,
            backend=backend,
            chunk_size=args.chunk_size,
            bar=show,
        )
    except ValueError as exc:  # unknown robot name (lists close matches)
        raise UsageError(str(exc), "ROBOT") from None
    print(V.summary(reports))
    note = V.method_note(reports)
    if note:
        print(note)
    if args.json:
        V.write_json(reports, args.json)
        print(f"wrote {args.json}")
    return 0 if all(r.passed for r in reports) else 1


def _check_names(targets) -> None:
    """Fail fast (UsageError listing close matches) on an unknown robot name, before any
    robot is loaded."""
    from . import check_robot_name

    for name, _mimic in targets:
        check_robot_name(name, "ROBOT")
