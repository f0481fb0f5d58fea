"""The common base of every dual object: two float64 arrays with leading batch axes.

A dual object holds ``real`` and ``dual`` arrays of the same shape
``(*batch, *component_shape)``. Batch axes lead and broadcast as numpy does; indexing,
``reshape``, ``broadcast_to``, ``stack`` and ``concatenate`` act on batch axes only.
Objects are immutable (the attributes cannot be rebound; the arrays are not copied, so
an object made from a view aliases that array, like numpy views do).

``__array_ufunc__ = None`` makes ``ndarray * dual`` call our reflected operators instead
of building object arrays.
"""

from __future__ import annotations

from typing import ClassVar, TypeVar

import numpy as np

from .._validation import as_float_array, shape_text

__all__ = ["DualBase"]

T = TypeVar("T", bound="DualBase")


class DualBase:
    """Base class: ``real`` and ``dual`` arrays of shape ``(*batch, *component_shape)``."""

    __slots__ = ("real", "dual")
    __array_ufunc__ = None
    #: trailing component shape, ``()`` numbers, ``(3,)`` vectors, ``(3, 3)`` tensors, ``(4,)``
    component_shape: ClassVar[tuple[int, ...]] = ()

    real: np.ndarray
    dual: np.ndarray

    def __init__(self, real, dual=None):
        name = type(self).__name__
        real = as_float_array(real, f"{name}.real", self.component_shape)
        if dual is None:
            dual = np.zeros_like(real)
        else:
            dual = as_float_array(dual, f"{name}.dual", self.component_shape)
        if real.shape != dual.shape:
            raise ValueError(
                f"{name}: real and dual parts must have the same shape, got real "
                f"{shape_text(real.shape)} and dual {shape_text(dual.shape)}"
            )
        object.__setattr__(self, "real", real)
        object.__setattr__(self, "dual", dual)

    @classmethod
    def _new(cls: type[T], real: np.ndarray, dual: np.ndarray) -> T:
        """Internal constructor: no checks, no copies (arrays must already be valid)."""
        obj = object.__new__(cls)
        object.__setattr__(obj, "real", real)
        object.__setattr__(obj, "dual", dual)
        return obj

    def __setattr__(self, key, value):
        raise AttributeError(f"{type(self).__name__} is immutable")

    def __reduce__(self):
        return (type(self)._new, (self.real, self.dual))

    # --- shape --------------------------------------------------------------------
    @property
    def batch_shape(self) -> tuple[int, ...]:
        """The leading batch axes, ``real.shape`` without the component axes."""
        k = len(self.component_shape)
        return self.real.shape[: self.real.ndim - k]

    @property
    def shape(self) -> tuple[int, ...]:
        """Same as :attr:`batch_shape` (the shape of the batch of dual objects)."""
        return self.batch_shape

    @property
    def ndim(self) -> int:
        return len(self.batch_shape)

    def __len__(self) -> int:
        if not self.batch_shape:
            raise TypeError(f"len() of an unbatched {type(self).__name__}")
        return self.batch_shape[0]

    def _component_slices(self) -> tuple[slice, ...]:
        return (slice(None),) * len(self.component_shape)

    def __getitem__(self: T, index) -> T:
        """Index the batch axes (components are never indexed). Returns views, like numpy."""
        if not isinstance(index, tuple):
            index = (index,)
        if any(i is Ellipsis for i in index):
            index = index + self._component_slices()
        else:
            used = sum(
                (np.ndim(i) if isinstance(i, np.ndarray) and i.dtype == bool else 1)
                for i in index
                if i is not None
            )
            if used > self.ndim:
                raise IndexError(
                    f"too many indices for {type(self).__name__} with batch shape "
                    f"{shape_text(self.batch_shape)}: components cannot be indexed "
                    f"(use .real / .dual)"
                )
        return type(self)._new(self.real[index], self.dual[index])

    def reshape(self: T, *batch_shape) -> T:
        """Reshape the batch axes to ``batch_shape`` (components untouched)."""
        if len(batch_shape) == 1 and isinstance(batch_shape[0], (tuple, list)):
            batch_shape = tuple(batch_shape[0])
        new = tuple(batch_shape) + self.component_shape
        return type(self)._new(self.real.reshape(new), self.dual.reshape(new))

    def broadcast_to(self: T, batch_shape) -> T:
        """Broadcast the batch axes to ``batch_shape`` (read-only views, like numpy)."""
        new = tuple(batch_shape) + self.component_shape
        return type(self)._new(np.broadcast_to(self.real, new), np.broadcast_to(self.dual, new))

    def flatten(self: T) -> T:
        """All batch axes folded into one: batch shape ``(prod(batch),)``."""
        return self.reshape((-1,))

    def copy(self: T) -> T:
        return type(self)._new(self.real.copy(), self.dual.copy())

    @classmethod
    def stack(cls: type[T], items, axis: int = 0) -> T:
        """Stack dual objects of one type along a new batch axis ``axis``."""
        items = list(items)
        _check_same_type(cls, items, "stack")
        nb = items[0].ndim + 1
        ax = _normalize_axis(axis, nb, "stack")
        return cls._new(
            np.stack([i.real for i in items], axis=ax), np.stack([i.dual for i in items], axis=ax)
        )

    @classmethod
    def concatenate(cls: type[T], items, axis: int = 0) -> T:
        """Concatenate dual objects of one type along the existing batch axis ``axis``."""
        items = list(items)
        _check_same_type(cls, items, "concatenate")
        ax = _normalize_axis(axis, items[0].ndim, "concatenate")
        return cls._new(
            np.concatenate([i.real for i in items], axis=ax),
            np.concatenate([i.dual for i in items], axis=ax),
        )

    # --- comparisons of whole objects -----------------------------------------------
    def allclose(self, other, rtol: float = 1e-12, atol: float = 1e-12) -> bool:
        """True when real and dual parts agree elementwise within tolerances."""
        if type(other) is not type(self):
            return False
        return bool(
            np.allclose(self.real, other.real, rtol=rtol, atol=atol)
            and np.allclose(self.dual, other.dual, rtol=rtol, atol=atol)
        )

    def is_finite(self) -> np.ndarray:
        """Boolean array of batch shape: all components finite."""
        axes = tuple(range(self.ndim, self.real.ndim))
        return np.isfinite(self.real).all(axis=axes) & np.isfinite(self.dual).all(axis=axes)

    __hash__ = None  # type: ignore[assignment]

    def __bool__(self):
        raise TypeError(
            f"the truth value of a {type(self).__name__} is ambiguous; compare .real or use"
            " allclose()"
        )

    def __repr__(self) -> str:
        name = type(self).__name__
        if self.real.size <= 12:
            r = np.array2string(self.real, precision=6, separator=", ")
            d = np.array2string(self.dual, precision=6, separator=", ")
            return f"{name}(real={r}, dual={d})"
        return f"{name}(batch_shape={shape_text(self.batch_shape)})"


def _check_same_type(cls, items, verb):
    if not items:
        raise ValueError(f"{cls.__name__}.{verb} needs at least one item")
    for k, item in enumerate(items):
        if type(item) is not cls:
            raise TypeError(
                f"{cls.__name__}.{verb}: item {k} is a {type(item).__name__}, expected {cls.__name__}"
            )


def _normalize_axis(axis: int, ndim: int, verb: str) -> int:
    if not -ndim <= axis < ndim:
        raise ValueError(f"{verb}: axis {axis} is out of range for {ndim} batch axes")
    return axis % ndim
