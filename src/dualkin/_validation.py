"""Input checks shared by every layer: clear errors naming the argument.

Every public entry point converts its array arguments with :func:`as_float_array`,
which raises a ``ValueError`` that names the argument, the expected trailing shape
and what actually came, and rejects non-finite values. :func:`check_output_path` is the
one check of a file to be written (the CLI's options and ``dualkin.viz.view``), made before
any work starts.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

__all__ = ["as_float_array", "check_finite", "check_output_path", "shape_text"]


def shape_text(shape: tuple[int, ...]) -> str:
    """``(3, 4)`` -> ``'(3, 4)'``; ``()`` -> ``'()'`` (for messages)."""
    return "(" + ", ".join(str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def check_finite(array: np.ndarray, name: str) -> None:
    """Raise ``ValueError`` if ``array`` holds NaN or inf, saying where the first one is."""
    if array.size and not np.isfinite(array).all():
        bad = np.argwhere(~np.isfinite(array))[0]
        raise ValueError(
            f"{name} must be finite, but holds {array[tuple(bad)]!r} at index {tuple(bad.tolist())}"
            f" (shape {shape_text(array.shape)})"
        )


def as_float_array(
    value,
    name: str,
    trailing: tuple[int, ...] = (),
    *,
    finite: bool = True,
) -> np.ndarray:
    """Convert ``value`` to a float64 array whose last axes are ``trailing``.

    Args:
        value: array-like.
        name: the argument's name, used in error messages.
        trailing: required trailing (component) shape, e.g. ``(3,)`` or ``(4, 4)``.
        finite: also reject NaN and inf.

    Returns:
        ``np.ndarray`` of dtype float64 and shape ``(*batch, *trailing)`` (no copy when
        ``value`` already is such an array).
    """
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"{name} must be a real array of shape (*batch, {', '.join(map(str, trailing))}),"
            f" got {type(value).__name__}: {exc}"
        ) from None
    k = len(trailing)
    if array.ndim < k or (k and array.shape[-k:] != tuple(trailing)):
        expect = "(*batch" + "".join(f", {t}" for t in trailing) + ")"
        raise ValueError(
            f"{name} must have shape {expect}, got shape {shape_text(array.shape)}"
        )
    if finite:
        check_finite(array, name)
    return array


def check_output_path(path, what: str = "output") -> Path:
    """``Path(path)`` if a file can be written there, else ``OSError`` saying why (a missing
    directory, a directory as target, no permission, a read-only file system). Nothing is
    left behind: a file created to probe the directory is removed at once."""
    p = Path(path)
    if str(path) == "":
        raise OSError(f"cannot write the {what} file: the path is empty")
    if p.is_dir():
        raise OSError(f"cannot write the {what} file {p}: it is a directory")
    parent = p.absolute().parent
    if not parent.is_dir():
        raise OSError(f"cannot write the {what} file {p}: directory {parent} does not exist")
    existed = p.exists()
    if existed and not p.is_file():  # /dev/stdout, a FIFO: opening it could block
        if not os.access(p, os.W_OK):
            raise OSError(f"cannot write the {what} file {p}: permission denied")
        return p
    try:  # the real test (os.access says yes to root on a read-only directory)
        fd = os.open(p, os.O_WRONLY | os.O_APPEND | os.O_CREAT)
    except OSError as exc:
        raise OSError(f"cannot write the {what} file {p}: {exc.strerror}") from None
    os.close(fd)
    if not existed:
        os.unlink(p)
    return p
