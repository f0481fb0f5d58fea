"""Cayley-n coordinates of Pinocchio placements: ``cayley_from_se3`` and ``se3_from_cayley``.

The coordinates are those of :func:`dualkin.cayley.cayley_inverse`: branch k is
**v**_k = tan((**α** + 2kπ)/2n) **u** for the pose's dual angle **α** = α + εd (α ∈ [0, π]) and
Mozzi–Chasles axis **u**, a :class:`~dualkin.algebra.DualVector` (rotation part + ε translation
part). A ``pin.SE3`` M is read through ``M.homogeneous``, so the pose is q̂ = r + ε½pr with
p = ``M.translation`` (docs/maths.md §2).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._validation import as_float_array
from ..algebra import DualVector
from ..cayley import cayley, cayley_inverse
from ..quaternion import DualQuaternion

__all__ = ["cayley_from_se3", "se3_from_cayley"]


def _homogeneous(M) -> np.ndarray:
    if isinstance(M, pin.SE3):
        return np.asarray(M.homogeneous)
    if isinstance(M, (list, tuple)) and M and isinstance(M[0], pin.SE3):
        raise TypeError(
            "M: pass a batch as a (*batch, 4, 4) array, e.g."
            " np.stack([m.homogeneous for m in placements])"
        )
    return as_float_array(M, "M", (4, 4))


def cayley_from_se3(M, n: int, branch=0) -> DualVector:
    """Cayley-n coordinates of a ``pin.SE3`` or of homogeneous matrices ``(*batch, 4, 4)``.

    Args:
        M: one ``pin.SE3`` (result batch shape ``()``) or an array ``(*batch, 4, 4)``.
        n: order ≥ 1.
        branch: 0 … n − 1, an int array of batch shape, or ``"auto"``
            (see :func:`dualkin.cayley.cayley_inverse`).

    Returns:
        ``DualVector`` with real/dual parts ``(*batch, 3)``; ``se3_from_cayley(v, n)`` gives M back.
    """
    q = DualQuaternion.from_matrix(_homogeneous(M), "M")
    return cayley_inverse(q, n, branch)


def se3_from_cayley(v: DualVector, n: int):
    """The placement cay_{n/2}(**v**): a ``pin.SE3`` for an unbatched **v**, else ``(*batch, 4, 4)``."""
    if not isinstance(v, DualVector):
        raise TypeError(f"v must be a DualVector, got {type(v).__name__}")
    T = cayley(v, n).matrix()
    return pin.SE3(T) if v.ndim == 0 else T
