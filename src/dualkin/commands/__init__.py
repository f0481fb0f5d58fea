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
"""

from __future__ import annotations

import importlib
import pkgutil
from types import ModuleType

__all__ = ["discover"]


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
