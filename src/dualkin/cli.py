"""The ``dualkin`` command (also ``python -m dualkin``).

Subcommands live in :mod:`dualkin.commands`, one module each (``fk``, ``validate``, …);
they are found automatically, see that package's docstring for how to add one.

Exit codes: 0 success, 1 a check failed (e.g. ``validate`` found an error above
tolerance), 2 bad usage or input (unknown robot, frame, malformed ``--q``, a count out of
range, an output file that cannot be written), 130 interrupted (Ctrl-C, SIGINT), 141
the output's reader went away (a closed pipe: ``dualkin robots | head``).
A usage error is one line on stderr, ``dualkin <cmd>: error: argument <arg>: …``, and no
traceback; it is detected before any work starts whenever it can be (output paths and
counts when the command line is parsed, robot names before a robot is loaded).
"""

from __future__ import annotations

import argparse
import os
import sys

from . import __version__

__all__ = ["main", "build_parser", "UsageError"]


class UsageError(Exception):
    """Bad input on the command line: printed as ``dualkin <cmd>: error: …``, exit code 2.

    With ``argument`` (``"--q"``, ``"robot"``, …) the message reads
    ``argument <argument>: <message>``, as argparse's own errors do.
    """

    def __init__(self, message: str, argument: str | None = None):
        super().__init__(f"argument {argument}: {message}" if argument else message)
        self.argument = argument


class _Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line (no usage block): ``prog: error: …``."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {_one_line(message)}\n")


def _one_line(text) -> str:
    return " ".join(str(text).split())


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every discovered subcommand."""
    from .commands import discover

    parser = _Parser(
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
    """Run the ``dualkin`` command with ``argv`` (default ``sys.argv[1:]``); returns the exit code.

    Every exit is a returned code: argparse's errors (and ``--help``, ``--version``) too,
    whose ``SystemExit`` is caught. Ctrl-C (``KeyboardInterrupt``) anywhere, in any
    subcommand, gives one line on stderr and exit code 130, without a traceback.
    """
    prog = "dualkin"
    try:
        parser = build_parser()
        try:
            args, extra = parser.parse_known_args(argv)
            if getattr(args, "_run", None) is None:
                if extra:
                    parser.error(f"unrecognized arguments: {' '.join(extra)}")
                parser.print_help()
                return 2
            if extra:  # said by the subcommand's parser: "dualkin fk: error: unrecognized …"
                args._parser.error(f"unrecognized arguments: {' '.join(extra)}")
        except SystemExit as exc:  # argparse: 2 after its one-line error, 0 after --help
            return exc.code if isinstance(exc.code, int) else int(exc.code is not None)
        prog = args._parser.prog
        try:
            return int(args._run(args) or 0)
        except UsageError as exc:
            print(f"{prog}: error: {_one_line(exc)}", file=sys.stderr)
            return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr, flush=True)
        return 130
    except BrokenPipeError:  # the reader went away (`dualkin robots | head`): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # (so the interpreter's final flush is silent)
        return 141  # 128 + SIGPIPE, as a shell reports it


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
