"""Input checks shared by every layer: clear errors naming the argument.

Every public entry point converts its array arguments with :func:`as_float_array`,
which raises a ``ValueError`` that names the argument, the expected trailing shape
and what actually came, and rejects non-finite values.
"""

from __future__ import annotations

import numpy as np

__all__ = ["as_float_array", "check_finite", "shape_text"]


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
