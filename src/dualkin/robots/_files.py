"""Locate the project's own robot descriptions (the top-level ``robots/`` folder).

Two layouts are supported:

* wheel: ``pyproject.toml`` force-includes ``robots/`` as ``dualkin/robots/data``, so the
  files sit next to this module in ``data/``;
* editable install or source checkout: the files sit in ``<repo>/robots/``, found by
  walking up from this file.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

#: File stem -> file name of every project robot in ``robots/``.
PROJECT_FILES: dict[str, str] = {
    "planar": "planar.urdf",
    "floating": "floating.urdf",
    "continuous_chain": "continuous_chain.urdf",
    "prismatic_chain": "prismatic_chain.urdf",
    "spherical": "spherical.xml",
    "mimic": "mimic.urdf",
}

_MARKER = "planar.urdf"


def _candidates() -> list[Path]:
    here = Path(__file__).resolve().parent
    found = [here / "data"]
    # ``here`` is src/dualkin/robots: its parents are src/dualkin, src, <repo>, ...
    # (src/dualkin/robots itself is the Python package, hence the marker file check).
    found += [parent / "robots" for parent in here.parents]
    return found


@lru_cache(maxsize=1)
def data_dir() -> Path:
    """Return the folder holding the project's robot files (``planar.urdf``, ...).

    Looks first at ``dualkin/robots/data`` (wheel), then for a ``robots/`` folder in the
    parents of this file (editable install / checkout). Raises ``FileNotFoundError``
    listing the searched folders if none holds ``planar.urdf``.
    """
    searched = _candidates()
    for folder in searched:
        if (folder / _MARKER).is_file():
            return folder
    listing = ", ".join(str(p) for p in searched)
    raise FileNotFoundError(
        f"dualkin.robots: cannot find the project's robot files ({_MARKER}); searched: {listing}"
    )


def project_file(stem: str) -> Path:
    """Absolute path of the project robot ``stem`` (a key of ``PROJECT_FILES``)."""
    try:
        filename = PROJECT_FILES[stem]
    except KeyError:
        raise ValueError(
            f"project_file: stem must be one of {sorted(PROJECT_FILES)}, got {stem!r}"
        ) from None
    path = data_dir() / filename
    if not path.is_file():
        raise FileNotFoundError(f"project robot {stem!r}: {path} is missing")
    return path
