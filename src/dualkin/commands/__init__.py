"""Subcommands of the ``dualkin`` command, one module per subcommand.

A subcommand is a module in this package that defines

* ``NAME``: the subcommand's name (``dualkin NAME …``);
* ``HELP``: a one-line description for ``dualkin --help``;
* ``add_arguments(parser)``: add its options to an ``argparse.ArgumentParser``;
* ``run(args) -> int``: do the work and return the exit code.

Optionally ``ORDER`` (an int, default 100) sorts it in the help listing. Modules are
discovered automatically (:func:`discover`): to add ``dualkin view`` write
``dualkin/commands/view.py`` — nothing else needs editing. Keep the module's top level
light (argparse only) and import the layers it uses (``dualkin.bridge``,
``dualkin.robots``, ``dualkin.viz``) inside ``run``, so ``dualkin --help`` stays fast and a
missing optional dependency only affects its own subcommand. Layering (docs/design.md,
tests/test_layering.py): a subcommand never imports ``pinocchio`` or ``meshcat`` itself;
whatever it needs from Pinocchio goes through a function of ``dualkin.bridge`` or
``dualkin.robots`` (e.g. ``dualkin.bridge.validate.pinocchio_frame_reference``), and meshcat
through ``dualkin.viz``. Raise :class:`dualkin.cli.UsageError` for bad input (exit code 2).

Usage errors are one line naming the argument and never a traceback; the helpers below
detect them before any work: ``type=integer(low)`` / ``number()`` / ``output_file(what)``
for counts, numbers and output paths (checked while parsing), :func:`load_robot`,
:func:`frame_index` and :func:`numbers` for what needs the robot.
"""

from __future__ import annotations

import argparse
import importlib
import math
import pkgutil
from pathlib import Path
from types import ModuleType

from .._validation import check_output_path

__all__ = ["LIST_ROBOTS", "check_output_path", "check_robot_name", "discover", "frame_index",
           "integer", "load_robot", "number", "numbers", "output_file",
           "placements_from_xyzquat"]


def discover() -> list[ModuleType]:
    """The subcommand modules of this package, sorted by (ORDER, NAME).

    A module that fails to import is skipped here; :func:`dualkin.cli.main` reports it
    when asked for that subcommand.
    """
    found = []
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(module, "NAME") and hasattr(module, "run") and hasattr(module, "add_arguments"):
            found.append(module)
    return sorted(found, key=lambda m: (getattr(m, "ORDER", 100), m.NAME))


# --- checks shared by the subcommands ---------------------------------------------------------
# Each raises a one-line error naming the argument, what was expected and what came: the
# ``type=`` factories ``argparse.ArgumentTypeError`` (argparse then prints
# ``dualkin <cmd>: error: argument --x: …`` and exits with 2 while parsing, before any work),
# the others :class:`dualkin.cli.UsageError` with ``argument=`` set.


def integer(low: int | None = None, high: int | None = None):
    """An argparse ``type=``: an int in ``[low, high]`` (either bound optional)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {_integer_range(low, high)},"
                                             f" got {text!r}") from None
        if (low is not None and value < low) or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"expected {_integer_range(low, high)},"
                                             f" got {value}")
        return value

    parse.__name__ = "integer"
    return parse


def _integer_range(low, high) -> str:
    if high is not None:
        return f"an integer in {low} … {high}" if low is not None else f"an integer <= {high}"
    if low == 0:
        return "a non-negative integer"
    if low == 1:
        return "a positive integer"
    return "an integer" if low is None else f"an integer >= {low}"


def number(positive: bool = False):
    """An argparse ``type=``: a finite float (``positive``: > 0)."""
    what = "a positive finite number" if positive else "a finite number"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if not math.isfinite(value) or (positive and not value > 0):
            raise argparse.ArgumentTypeError(f"expected {what}, got {text}")
        return value

    parse.__name__ = "number"
    return parse


def output_file(what: str):
    """An argparse ``type=``: a path :func:`check_output_path` accepts (checked at parse
    time, so before any work), returned as given."""

    def parse(text: str) -> str:
        try:
            check_output_path(text, what)
        except OSError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return text

    parse.__name__ = "output_file"
    return parse


def check_robot_name(name: str, argument: str = "robot") -> None:
    """Fail fast on a robot that :func:`dualkin.robots.load` cannot find, without loading
    it: :class:`~dualkin.cli.UsageError` with close matches and how to list the names."""
    import difflib

    from ..cli import UsageError
    from ..robots import all_example_names, available
    from ..robots.loading import _looks_like_path  # the rule load() itself follows

    if not isinstance(name, str) or name == "":
        raise UsageError(f"expected a robot name or a URDF/MJCF path, got {name!r}", argument)
    if _looks_like_path(name):
        if not Path(name).expanduser().is_file():
            raise UsageError(f"no robot file at {Path(name).expanduser().absolute()}", argument)
        return
    names = available()
    if name in names or name in all_example_names():
        return
    close = difflib.get_close_matches(name, names, n=5, cutoff=0.5)
    hint = f"close matches: {', '.join(close)}" if close else "no close match"
    raise UsageError(
        f"unknown robot name {name!r} ({hint}); list the {len(names)} known names with"
        f" {LIST_ROBOTS}, or give a .urdf/.xml/.mjcf path", argument)


#: a shell command that prints every robot name dualkin.robots.load accepts
LIST_ROBOTS = "dualkin robots"


def load_robot(name: str, argument: str = "robot", **kwargs):
    """:func:`dualkin.robots.load` (``kwargs``: ``mimic``, ``geometry``) with its errors as
    :class:`~dualkin.cli.UsageError` naming ``argument``."""
    from ..cli import UsageError
    from ..robots import load

    check_robot_name(name, argument)
    try:
        return load(name, **kwargs)
    except (ValueError, FileNotFoundError, RuntimeError, TypeError) as exc:
        message = str(exc)
        raise UsageError(message[len("load: "):] if message.startswith("load: ") else message,
                         argument) from None


def frame_index(value, names, robot: str, argument: str = "--frame") -> int:
    """Index of a frame given on the command line by name or by index ``0 … len(names) − 1``.

    A string of digits (with an optional sign) is an index; a negative index is an error
    (as in :meth:`dualkin.bridge.DualModel.frame_id`), not a count from the end. Raises
    :class:`~dualkin.cli.UsageError` listing close names or the valid range."""
    import difflib

    from ..cli import UsageError

    names = list(names)
    text = str(value).strip()
    if text.lstrip("+-").isdigit():
        k = int(text)
        if not 0 <= k < len(names):
            raise UsageError(f"frame index {k} is out of range for robot '{robot}': expected"
                             f" 0 … {len(names) - 1} (or a frame name)", argument)
        return k
    if text in names:
        return names.index(text)
    close = difflib.get_close_matches(text, names, n=5, cutoff=0.5)
    hint = f"close matches: {', '.join(close)}" if close else \
        f"give a name or an index 0 … {len(names) - 1}"
    raise UsageError(f"robot '{robot}' has no frame named {text!r}; {hint}", argument)


def numbers(values, size: int, argument: str, size_name: str, robot: str,
            keywords=()):
    """``values`` (strings, separated by spaces or commas) as ``size`` finite floats, or a
    :class:`~dualkin.cli.UsageError` naming ``argument``, ``size`` and what came."""
    import numpy as np

    from ..cli import UsageError

    items = [s for v in values for s in v.replace(",", " ").split()]
    alternatives = "".join(f" or '{k}'" for k in keywords)
    try:
        arr = np.array([float(s) for s in items], dtype=float)
    except ValueError:
        raise UsageError(f"expected {size} numbers ({size_name} = {size} for robot '{robot}')"
                         f"{alternatives}; got {' '.join(values)!r}", argument) from None
    if arr.size != size:
        raise UsageError(f"needs {size} numbers ({size_name} = {size} for robot '{robot}'),"
                         f" got {arr.size}", argument)
    if not np.all(np.isfinite(arr)):
        raise UsageError(f"must be finite numbers, got {' '.join(values)!r}", argument)
    return arr


def placements_from_xyzquat(xyzquat, argument: str):
    """``(N, 4, 4)`` placements of ``(N, 7)`` rows x y z qx qy qz qw (Pinocchio's XYZQUAT),
    or a :class:`~dualkin.cli.UsageError` naming ``argument`` for a non-finite row or a
    quaternion whose norm is not 1 within 1e-6 (a unit one within that is normalised)."""
    import numpy as np

    from ..bridge import dual_quaternion_from_xyzquat
    from ..cli import UsageError

    rows = np.array(xyzquat, dtype=float).reshape(-1, 7)
    if not np.all(np.isfinite(rows)):
        raise UsageError("the target holds NaN or infinite numbers", argument)
    norms = np.linalg.norm(rows[:, 3:], axis=1)
    if np.any(np.abs(norms - 1.0) > 1e-6):
        k = int(np.argmax(np.abs(norms - 1.0)))
        raise UsageError(f"the quaternion (qx, qy, qz, qw) must be unit, target {k} has norm"
                         f" {norms[k]:.6g}", argument)
    rows[:, 3:] /= norms[:, None]
    return dual_quaternion_from_xyzquat(rows).matrix()
