"""``dualkin view``: a robot and its dual geometry in meshcat (live, HTML, PNG)."""

from __future__ import annotations

import argparse

NAME = "view"
ORDER = 30
HELP = "meshcat view of a robot with its screw axes, twists and Cayley-n trajectory"
DESCRIPTION = """\
Show a robot in meshcat, placed by batched dual forward kinematics, with the geometry the
dual formulation makes explicit: the joint screw axes (Plücker lines), the Mozzi–Chasles
axis of the end-effector displacement (helix = pitch), the instantaneous screw axis of the
end-effector twist (angular and linear velocity), frames from dual quaternions, and a
translucent Pinocchio ghost for a visual cross-check. With --animate (or --trajectory)
the robot plays a joint trajectory and the end-effector pose is also obtained by
integrating its twist in Cayley-n coordinates: its frame, its path, and markers where the
branch of the coordinates changed.

Without --html/--png (or with --open) a meshcat server is started: the viewer URL is
printed and the scene is served until interrupted (Ctrl-C). With --html/--png and no
--open the files are written and the command exits (no server, no browser left running).

examples:
  dualkin view                                  # panda, live viewer
  dualkin view panda --animate --n 90 --html panda.html
  dualkin view ur5 --q random --png ur5.png --width 640 --height 480
  dualkin view panda --trajectory traj.npy --cayley 2 --open
  dualkin view talos --png talos.png --camera 3 -2 1.5 0 0 0.9
  dualkin view panda --ik-target 0.4 0.2 0.5 1 0 0 0 --html ik.html
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    from . import integer, number, output_file

    p.add_argument("robot", nargs="?", default="panda",
                   help="robot name or URDF/MJCF path (default: panda)")
    p.add_argument("--q", nargs="+", metavar="Q",
                   help="configuration: nq numbers (Pinocchio layout), 'neutral', 'random' or"
                   " 'reference' (default: the robot's first reference configuration, else"
                   " neutral); with --animate the centre of the default trajectory")
    p.add_argument("--v", nargs="+", metavar="V",
                   help="velocity of a static view, nv numbers or 'random' (default: the"
                   " default trajectory's velocity at q)")
    p.add_argument("--trajectory", metavar="FILE",
                   help="key frames (K, nq): a .npy file or a text file of K rows (implies"
                   " --animate)")
    p.add_argument("--animate", action="store_true",
                   help="play the default smooth trajectory about q")
    p.add_argument("--n", type=integer(2), default=60,
                   help="key frames of the animation, >= 2 (default 60)")
    p.add_argument("--fps", type=number(positive=True), default=20.0,
                   help="key frames per second (default 20)")
    p.add_argument("--amplitude", type=number(), default=0.6,
                   help="amplitude of the default trajectory, rad or m (default 0.6)")
    p.add_argument("--frame", help="end-effector frame, name or index 0 … nframes-1 (negative"
                   " indices are rejected; default: the robot's)")
    p.add_argument("--cayley", type=integer(1), default=3, metavar="N",
                   help="order n of the Cayley-n coordinates of the integration (default 3)")
    p.add_argument("--substeps", type=integer(1), default=None,
                   help="RK4 steps per key-frame interval (default: automatic, at least 8,"
                   " so that one step turns the end effector by at most 0.02 rad)")
    p.add_argument("--no-ghost", action="store_true", help="no Pinocchio ghost")
    p.add_argument("--html", metavar="FILE", type=output_file("HTML"),
                   help="write the self-contained HTML page")
    p.add_argument("--png", metavar="FILE", type=output_file("PNG"),
                   help="write a PNG snapshot (headless Chromium)")
    p.add_argument("--width", type=integer(16), default=800, help="PNG width (default 800)")
    p.add_argument("--height", type=integer(16), default=600, help="PNG height (default 600)")
    p.add_argument("--open", action="store_true",
                   help="serve the live viewer and open it in the web browser")
    p.add_argument("--port", type=integer(1, 65535), default=None,
                   help="first HTTP port to try for the live viewer (default 7000; the next"
                   " free one is taken)")
    p.add_argument("--ik-target", nargs="+", metavar="X",
                   help="show an inverse-kinematics solve of --frame (default the end"
                   " effector) for this target, x y z qx qy qz qw: the robot through the"
                   " iterates from --q (default a random seed), the target frame, the"
                   " end-effector iterates")
    p.add_argument("--camera", nargs="+", type=number(), metavar="X",
                   help="camera position x y z (looking at the framed robot's centre) or"
                   " position and target x y z tx ty tz, in metres, world frame (default: framed"
                   " on the robot's bounding box over every key frame, from above the ground)")
    p.add_argument("--chromium", metavar="PATH",
                   help="Chromium executable for --png (default $DUALKIN_CHROMIUM or"
                   " /usr/bin/chromium)")
    p.add_argument("--seed", type=integer(0), default=0,
                   help="seed for --q/--v random, >= 0 (default 0)")
    p.add_argument("--mimic", action="store_true", help="build URDF <mimic> tags as mimic joints")


def _configuration(args, robot):
    from ..robots import named_configuration, random_configurations
    from . import numbers

    model = robot.model
    if args.q is None:
        return None
    if len(args.q) == 1 and args.q[0] in ("neutral", "random", "reference"):
        if args.q[0] == "random":
            return random_configurations(model, 1, rng=args.seed)[0]
        return named_configuration(model, args.q[0])
    return numbers(args.q, model.nq, "--q", "nq", robot.name, ("neutral", "random", "reference"))


def _velocity(args, robot):
    from ..robots import random_velocities
    from . import numbers

    if args.v is None:
        return None
    if len(args.v) == 1 and args.v[0] == "random":
        return random_velocities(robot.model, 1, rng=args.seed + 1)[0]
    return numbers(args.v, robot.model.nv, "--v", "nv", robot.name, ("random",))


def _trajectory(path: str, robot):
    import numpy as np

    from ..cli import UsageError

    try:
        Q = np.load(path) if path.endswith(".npy") else np.loadtxt(path, delimiter=None,
                                                                   ndmin=2)
    except (OSError, ValueError) as exc:
        raise UsageError(f"cannot read {path} ({exc})", "--trajectory") from None
    try:
        Q = np.asarray(Q, dtype=float)
    except (TypeError, ValueError) as exc:
        raise UsageError(f"{path} holds no array of numbers ({exc})", "--trajectory") from None
    if Q.ndim != 2 or Q.shape[1] != robot.model.nq or len(Q) < 2:
        raise UsageError(f"{path} needs K >= 2 rows of nq = {robot.model.nq} numbers for"
                         f" robot '{robot.name}', got shape {Q.shape}", "--trajectory")
    if not np.all(np.isfinite(Q)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(Q))[0])
        raise UsageError(f"{path} must hold finite numbers, got {Q[bad]} at row {bad[0]},"
                         f" column {bad[1]}", "--trajectory")
    return Q


def _serve(viewer) -> int:
    """Keep the server alive until SIGINT/SIGTERM; then end it. The exit code is the shell's
    convention for a signal: 128 + its number (130 for Ctrl-C, 143 for SIGTERM)."""
    import signal
    import sys
    import time

    received = []

    def terminate(signum, frame):
        received.append(signum)
        raise KeyboardInterrupt

    # SIGINT too: a shell starts background jobs with SIGINT ignored, and Python then
    # installs no KeyboardInterrupt handler
    old = {sig: signal.signal(sig, terminate) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        # said once the handlers are in place: a signal sent on reading it is handled
        print(f"viewer: {viewer.url}", flush=True)
        print("serving until interrupted (Ctrl-C)", flush=True)
        while viewer.server is not None and viewer.server.alive:
            time.sleep(0.2)
        print("dualkin view: error: the meshcat server stopped unexpectedly"
              + (f"; its log: {viewer.server.log[-500:]}" if viewer.server else ""),
              file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        viewer.close()
        print("stopped: meshcat server ended", flush=True)
        return 128 + int(received[0] if received else signal.SIGINT)
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        viewer.close()


def _overlay_summary(vw) -> str:
    """``joint_axes (9), joint_frames (10, hidden), twist, …``: groups in drawing order."""
    groups: dict[str, list[bool]] = {}
    for name in vw.overlay_names:
        groups.setdefault(name.split("/", 1)[0], []).append(vw.overlay_visible(name))
    parts = []
    for group, shown in groups.items():
        notes = [str(len(shown))] if len(shown) > 1 else []
        if not any(shown):
            notes.append("hidden")
        parts.append(group + (f" ({', '.join(notes)})" if notes else ""))
    return ", ".join(parts)


def _xyz(p) -> str:
    return "(" + ", ".join(f"{x:.3g}" for x in p) + ")"


def run(args) -> int:
    import sys

    from ..cli import UsageError

    serve = args.open or (args.html is None and args.png is None)
    # cheap checks first (output paths and counts were checked while parsing): Chromium,
    # then the robot, q, v and the frame, before anything is computed
    if args.trajectory and args.q is not None:
        raise UsageError("not allowed with argument --q: give --q or --trajectory, not both",
                         "--trajectory")
    from ..viz.transport.png import ChromiumNotFoundError, RenderError, find_chromium

    chromium = None
    if args.png is not None:
        try:
            chromium = find_chromium(args.chromium)
        except ChromiumNotFoundError as exc:
            raise UsageError(f"needs headless Chromium: {exc}", "--png") from None

    from . import frame_index, load_robot

    robot = load_robot(args.robot, mimic=args.mimic)
    q = _trajectory(args.trajectory, robot) if args.trajectory else _configuration(args, robot)
    v = _velocity(args, robot)
    animate = bool(args.animate or args.trajectory)
    if v is not None and animate:
        raise UsageError("is for a static view; an animation takes v from its trajectory",
                         "--v")
    frame = None if args.frame is None else \
        frame_index(args.frame, [f.name for f in robot.model.frames], robot.name)
    ik_target = None
    if args.ik_target is not None:
        from . import numbers, placements_from_xyzquat

        if args.trajectory or args.animate:
            raise UsageError("is an animation of its own: drop --animate/--trajectory",
                             "--ik-target")
        xyzquat = numbers(args.ik_target, 7, "--ik-target", "x y z qx qy qz qw", robot.name)
        ik_target = placements_from_xyzquat(xyzquat, "--ik-target")[0]
    camera = args.camera
    if camera is not None:
        if len(camera) not in (3, 6):
            raise UsageError(f"expected 3 numbers (a position) or 6 (a position and a target),"
                             f" got {len(camera)}", "--camera")
        if len(camera) == 6 and camera[:3] == camera[3:]:
            raise UsageError("the position and the target must differ", "--camera")

    from ..viz import ServerError, view

    try:
        vw = view(robot, q, v=v, animate=animate, n=args.n, fps=args.fps,
                  amplitude=args.amplitude, frame=frame, cayley=args.cayley,
                  substeps=args.substeps, ghost=not args.no_ghost, html=args.html,
                  png=args.png, width=args.width, height=args.height, live=serve,
                  open=args.open, port=args.port, chromium=chromium, camera=camera,
                  ik_target=ik_target)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    except (RenderError, ServerError, OSError) as exc:
        print(f"dualkin view: error: {exc}", file=sys.stderr)
        return 1
    try:
        scene = vw.dual_geometry
        print(f"dualkin view — {scene.summary()[0]}")
        for line in scene.summary()[1:]:
            print(f"  {line}")
        print(f"  overlays: {_overlay_summary(vw)}")
        if vw.ik is not None:
            ik = vw.ik
            print(f"  inverse kinematics: {'solved' if ik.success[0] else 'NOT solved'} in"
                  f" {int(ik.iterations[0])} iterations ({int(ik.attempts[0])} attempt"
                  f"{'s' if ik.attempts[0] != 1 else ''}), position error"
                  f" {ik.position_error[0]:.1e} m, rotation error {ik.rotation_error[0]:.1e} rad;"
                  f" {scene.n_frames} distinct iterates animated")
        cam = vw.camera
        print(f"  camera: at {_xyz(cam.position)} looking at {_xyz(cam.target)}"
              + (" (framed on the robot)" if camera is None else ""))
        if args.html is not None:
            print(f"wrote {args.html} (self-contained HTML"
                  + (f", animation of {scene.n_frames} key frames)" if scene.animated else ")"))
        if args.png is not None:
            print(f"wrote {args.png} ({args.width}x{args.height} PNG, headless Chromium)")
        if not serve:
            vw.close()
            return 0
    except BaseException:
        vw.close()
        raise
    return _serve(vw)
