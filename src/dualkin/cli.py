"""The ``dualkin`` command (also ``python -m dualkin``).

Subcommands live in :mod:`dualkin.commands`, one module each (``fk``, ``validate``, …);
they are found automatically, see that package's docstring for how to add one.

Exit codes: 0 success, 1 a check failed (e.g. ``validate`` found an error above
tolerance), 2 bad usage or input (unknown robot, frame, malformed ``--q``).
"""

from __future__ import annotations

import argparse
import sys

from . import __version__

__all__ = ["main", "build_parser", "UsageError"]


class UsageError(Exception):
    """Bad input on the command line: printed as ``dualkin <cmd>: error: …``, exit code 2."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every discovered subcommand."""
    from .commands import discover

    parser = argparse.ArgumentParser(
        prog="dualkin",
        description=(
            "Robot kinematics in the dual algebra (unit dual quaternions, orthogonal dual"
            " tensors, dual twists, Cayley-n coordinates), cross-checked against Pinocchio."
        ),
    )
    parser.add_argument("--version", action="version", version=f"dualkin {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in discover():
        p = sub.add_parser(
            module.NAME,
            help=getattr(module, "HELP", ""),
            description=getattr(module, "DESCRIPTION", getattr(module, "HELP", "")),
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        module.add_arguments(p)
        p.set_defaults(_run=module.run, _parser=p)
    return parser


def main(argv=None) -> int:
    """Run the ``dualkin`` command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "_run", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except UsageError as exc:
        args._parser.print_usage(sys.stderr)
        print(f"dualkin {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # pragma: no cover - interactive
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
