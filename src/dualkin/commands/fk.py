"""``dualkin fk``: one frame's placement in every dual form, checked against Pinocchio."""

from __future__ import annotations

import argparse
import warnings

NAME = "fk"
ORDER = 10
HELP = "forward kinematics of one frame in dual form, with the difference to Pinocchio"
DESCRIPTION = """\
Forward kinematics of one frame of a robot, printed as a unit dual quaternion, an
orthogonal dual tensor, a screw (Mozzi–Chasles axis, angle, pitch distance) and Cayley-n
coordinates on every branch, each with its difference to Pinocchio's data.oMf.

examples:
  dualkin fk                         # panda, its end effector, reference configuration
  dualkin fk ur5 --q random --seed 3
  dualkin fk panda --frame panda_link4 --q 0 0.3 0 -2 0 2 0.8 0.02 0.02 --n 4
  dualkin fk solo12 --q random --v random   # also the frame's twists and Cayley rates
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    from . import integer

    p.add_argument(
        "robot", nargs="?", default="panda", help="robot name or URDF/MJCF path (default: panda)"
    )
    p.add_argument(
        "--q",
        nargs="+",
        metavar="Q",
        help="configuration: nq numbers (Pinocchio layout), 'neutral' or 'random'"
        " (default: the robot's first reference configuration, else neutral)",
    )
    p.add_argument(
        "--v", nargs="+", metavar="V", help="velocity: nv numbers or 'random' (optional)"
    )
    p.add_argument("--frame", help="frame name or index 0 … nframes-1 (negative indices are"
                   " rejected; default: the robot's end effector)")
    p.add_argument("--n", type=integer(1), default=3,
                   help="order of the Cayley coordinates, >= 1 (default 3)")
    p.add_argument("--seed", type=integer(0), default=0,
                   help="seed for --q/--v random, >= 0 (default 0)")
    p.add_argument("--mimic", action="store_true", help="build URDF <mimic> tags as mimic joints")
    p.add_argument("--precision", type=integer(0), default=6,
                   help="digits printed, >= 0 (default 6)")


def _vector(values, size: int, what: str, size_name: str, robot: str, random, neutral=None):
    from . import numbers

    if values is None:
        return None
    if len(values) == 1 and values[0] == "random":
        return random()
    if len(values) == 1 and values[0] == "neutral" and neutral is not None:
        return neutral()
    keywords = ("random", "neutral") if neutral is not None else ("random",)
    return numbers(values, size, f"--{what}", size_name, robot, keywords)


def run(args) -> int:
    import numpy as np

    import dualkin as dk

    from ..bridge.model import DualModel
    from ..bridge.validate import (
        default_configuration,
        neutral_configuration,
        pinocchio_exp6,
        pinocchio_frame_reference,
    )
    from ..cayley import IllConditionedBranchWarning, cayley_inverse, cayley_margin
    from ..cli import UsageError
    from ..robots import random_configurations, random_velocities
    from . import frame_index, load_robot

    robot = load_robot(args.robot, mimic=args.mimic, geometry=False)
    model = robot.model
    dm = DualModel(model, robot.name)
    if args.frame is None:
        fid = dm.frame_id(robot.end_effector)
    else:
        fid = frame_index(args.frame, dm.frame_names, dm.name)

    qsource = "command line"
    q = _vector(
        args.q,
        dm.nq,
        "q",
        "nq",
        dm.name,
        lambda: random_configurations(model, 1, rng=args.seed)[0],
        lambda: neutral_configuration(model),
    )
    if args.q is not None and args.q[0] in ("random", "neutral") and len(args.q) == 1:
        qsource = args.q[0] + (f" (seed {args.seed})" if args.q[0] == "random" else "")
    if q is None:
        q, qsource = default_configuration(model)
    v = _vector(
        args.v, dm.nv, "v", "nv", dm.name, lambda: random_velocities(model, 1, rng=args.seed + 1)[0]
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            qn = dm.check_configuration(q)  # a zero quaternion block, say
        except (ValueError, TypeError) as exc:
            raise UsageError(str(exc), "--q") from None
        res = dm.forward_kinematics(qn, v)
    prec = args.precision

    def num(x):
        if abs(x) < 0.5 * 10.0**-prec:
            return f"{0.0: .{prec}f}"
        if abs(x) >= 1e6:
            return f"{x: .{min(prec, 4)}e}"
        return f"{x: .{prec}f}"

    fmt = {"float_kind": num}

    def arr(a, indent=0):
        s = np.array2string(np.asarray(a), separator=", ", formatter=fmt, max_line_width=100)
        return s.replace("\n", "\n" + " " * indent)

    # Pinocchio reference on the same (normalised) configuration
    ref = pinocchio_frame_reference(model, qn, fid, v)
    H_pin = ref["homogeneous"]

    pose = res.frame_placement(fid)
    fr = model.frames[fid]
    j = int(fr.parentJoint)
    out = []
    out.append(
        f"dualkin fk — robot '{dm.name}' (nq = {dm.nq}, nv = {dm.nv}, {dm.njoints - 1} joints),"
        f" frame {fid} '{fr.name}' on joint {j} '{dm.joint_names[j]}'"
    )
    out.append(f"q = {arr(q, 4)}   ({qsource})")
    for w in caught:
        out.append(f"warning: {w.message}")
    out.append("")
    out.append("Pinocchio data.oMf")
    out.append(f"  rotation    {arr(H_pin[:3, :3], 14)}")
    out.append(f"  translation {arr(H_pin[:3, 3], 14)}")
    out.append("")
    out.append("Unit dual quaternion  q̂ = r + ε s,  s = ½ p r,  components (w, x, y, z)")
    out.append(f"  r = {arr(pose.real, 6)}")
    out.append(f"  s = {arr(pose.dual, 6)}")
    out.append("")
    T = pose.tensor()
    out.append("Orthogonal dual tensor  R = Q + ε Q⁰ = (I + ε p̃) Q   (Theorem 2; Δ(q̂), Eq. 24)")
    out.append(f"  Q  = {arr(T.real, 7)}")
    out.append(f"  Q⁰ = {arr(T.dual, 7)}")
    out.append("")
    angle, axis = pose.natural_invariants()
    alpha, d = float(angle.real), float(angle.dual)
    u, u0 = axis.real, axis.dual
    out.append(
        "Screw (Mozzi–Chasles): rotation α about the line u + ε u⁰ and translation d along it"
    )
    out.append(f"  axis direction   u     = {arr(u, 26)}")
    out.append(f"  axis moment      u⁰    = {arr(u0, 26)}")
    out.append(f"  foot point       u × u⁰ = {arr(np.cross(u, u0), 26)}")
    out.append(f"  angle            α     = {alpha:.{prec}f} rad ({np.degrees(alpha):.3f}°)")
    out.append(f"  pitch distance   d     = {d:.{prec}f} m")
    out.append("")
    n = args.n
    auto = int(np.asarray(_auto_branch(pose, n)))
    out.append(
        f"Cayley-{n} coordinates  v_k = tan((α + 2kπ)/{2 * n}) u  (dual angle and axis),"
        f" k = 0 … {n - 1}: real part + ε dual part"
    )
    cay_err = 0.0
    for k in range(n):
        try:
            with warnings.catch_warnings(record=True) as ill:
                warnings.simplefilter("always", IllConditionedBranchWarning)
                vk = cayley_inverse(pose, n, k)
        except Exception as exc:  # noqa: BLE001 - a singular branch is reported, not fatal
            out.append(f"  k = {k}: singular ({type(exc).__name__}: {exc})")
            continue
        margin = float(cayley_margin(vk, n))
        if margin < 1e-6 or not np.all(np.isfinite(vk.real)):
            out.append(
                f"  k = {k}: singular here (α + 2kπ = {n}π: the coordinates are at infinity)"
            )
            continue
        mark = "   ← branch='auto'" if k == auto else ""
        out.append(
            f"  k = {k}: {arr(vk.real, 10)} + ε {arr(vk.dual, 10)}  margin {margin:.3f} rad{mark}"
        )
        if ill:
            w = ill[-1].message
            out.append(f"         ill-conditioned: κ = {w.condition:.1e}, cay(v_{k}) misses the"
                       f" pose by ≈ {w.position_error:.1e} m (docs/maths.md §3.10)")
            continue
        H = dk.cayley(vk, n).matrix()
        cay_err = max(cay_err, float(np.max(np.abs(H - H_pin))))
    out.append("")
    diffs = []
    diffs.append(("dual quaternion → SE3   vs  data.oMf", np.abs(pose.homogeneous() - H_pin).max()))
    diffs.append(
        ("dual tensor (6×6 image) vs  oMf.action", np.abs(T.block_matrix() - ref["action"]).max())
    )
    H_screw = pinocchio_exp6(pose.euler_vector())
    diffs.append(("screw: exp6(α u + ε(d u + α u⁰)) vs oMf", np.abs(H_screw - H_pin).max()))
    diffs.append((f"Cayley-{n}: cay(v_k), well-conditioned branches, vs oMf", cay_err))
    out.append("Difference to Pinocchio (max abs)")
    for label, e in diffs:
        out.append(f"  {label:<46} {e:.1e}")
    if v is not None:
        out.append("")
        out.append(f"v = {arr(v, 4)}")
        out.append("Frame twist  ω + ε v  (angular + ε linear)  vs  pin.getFrameVelocity")
        for name, vel in ref["velocity"].items():
            tw = res.frame_twist(fid, name)
            e = np.abs(tw.vector6() - vel).max()
            out.append(f"  {name:<20} {arr(tw.real, 10)} + ε {arr(tw.dual, 10)}  diff {e:.1e}")
        try:
            coords, rate = res.cayley_rates(n, branch=0, frame=fid)
            out.append(f"Cayley-{n} rates (branch 0)  v̇ = dcay_{n}⁻¹(v) ω_world")
            out.append(f"  {arr(rate.real, 2)} + ε {arr(rate.dual, 2)}")
        except Exception as exc:  # noqa: BLE001
            out.append(f"Cayley-{n} rates: unavailable ({type(exc).__name__}: {exc})")
    print("\n".join(out))
    return 0


def _auto_branch(pose, n):
    from ..cayley import cayley_best_branch

    return cayley_best_branch(pose, n)
