"""``dualkin robots``: the robot names every other command accepts."""

from __future__ import annotations

NAME = "robots"
HELP = "list the robot names the other commands accept (--status: load each one and say how)"
ORDER = 95


def add_arguments(parser) -> None:
    parser.description = (
        "Print the names `dualkin fk/validate/bench/view` accept as ROBOT, one per line: the"
        " project's own models (robots/), the all-joints model and every example robot of"
        " example-robot-data. A URDF/MJCF path is accepted too. With --status each example"
        " robot is loaded (kinematics only, under a second for all) and a table says which"
        " load here, with nq, nv and their joint types, and why the others do not."
    )
    parser.add_argument("--status", action="store_true",
                        help="load every example robot and print a table of what loads")


def run(args) -> int:
    from ..robots import available, example_robot_status, status_table

    if args.status:
        print(status_table(example_robot_status()))
        return 0
    print("\n".join(available()))
    return 0
