"""The one protocol that every pose parameterization of dualkin implements.

A *parameterization* maps a dual vector **v** = v + εv⁰ (``DualVector``, batch shape
``B``) to a pose, given as a unit dual quaternion (``DualQuaternion``, Eq. 20–24) or an
orthogonal dual tensor (``DualTensor``, Theorem 2), and back. Maps with several inverse
branches (the fractional Cayley transforms cay_{n/2} for n ≥ 2, Eq. 47/49) number them
``0 … n_branches − 1``; ``branch="auto"`` picks the branch farthest from its singular set
(:meth:`Parameterization.best_branch`).

Members (all in :mod:`dualkin.cayley`): :class:`~dualkin.cayley.Cayley` (Cayley-n,
Eq. 46/50/57), the caym family :class:`~dualkin.cayley.CaymParameterization`
(Theorems 15–17) with its five named members of §7, and the exponential coordinates
:class:`~dualkin.cayley.Euler` (Eq. 25–26).

Conventions (docs/design.md): quaternions (w, x, y, z); a pose (R, p) is q̂ = r + ε½pr and
**R** = (I + εp̃)Q; the dual vector of a coordinate is real part (rotation) + ε dual part.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from ..algebra import DualTensor, DualVector
from ..quaternion import DualQuaternion

__all__ = ["Parameterization"]


@runtime_checkable
class Parameterization(Protocol):
    """A chart (or a family of n branch charts) of SE(3) by dual vectors.

    Attributes:
        name: short identifier, e.g. ``"cayley3"``, ``"euler"``, ``"lambert2"``.
        n_branches: number of inverse branches (1 for single-chart maps).

    Every method is batched: ``v`` has batch shape ``B`` (real/dual arrays ``(*B, 3)``),
    ``q`` has batch shape ``B`` (``(*B, 4)``), ``R`` has batch shape ``B`` (``(*B, 3, 3)``),
    and array results have shape ``B``.
    """

    name: str  # e.g. "cayley3", "euler", "lambert"
    n_branches: int  # 1 for single-chart maps

    def to_dual_quaternion(self, v: DualVector) -> DualQuaternion:
        """The unit dual quaternion of the pose with coordinates ``v``."""
        ...

    def to_dual_tensor(self, v: DualVector) -> DualTensor:
        """The orthogonal dual tensor of the pose with coordinates ``v``."""
        ...

    def from_dual_quaternion(self, q: DualQuaternion, branch: int | str = 0) -> DualVector:
        """Coordinates of the pose ``q`` (±q̂ give the same pose) on ``branch``.

        ``branch`` is an int in ``0 … n_branches − 1`` or, where ``n_branches > 1``,
        ``"auto"`` (per batch element, the branch of :meth:`best_branch`).
        """
        ...

    def from_dual_tensor(self, R: DualTensor, branch: int | str = 0) -> DualVector:
        """Coordinates of the pose ``R`` on ``branch`` (as :meth:`from_dual_quaternion`)."""
        ...

    def singularity_margin(self, v: DualVector) -> np.ndarray:
        """Distance of ``v`` from the chart's singular set, batch shape.

        > 0 inside the chart, → 0 at its singular set (where the coordinates blow up);
        comparable across branches and members (see each member's docstring).
        """
        ...

    def best_branch(self, q: DualQuaternion) -> np.ndarray:
        """Int array of batch shape: the branch farthest from its singularity (0 if single)."""
        ...
