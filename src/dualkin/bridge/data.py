"""``DualData``: the buffers of a batch of configurations, as ``pin.Data`` is for one.

``data = dm.create_data(n)`` allocates, once, everything ``dm.forward_kinematics(q, v,
data=data)`` writes for batches of up to n configurations: the placements and LOCAL twists
of every node (structure-of-arrays, batch last: ``(n_nodes, 8, n)`` and ``(n_nodes, 6, n)``)
and the kernels' per-block flags. A call with ``data=`` allocates nothing and returns a
result whose arrays are views into these buffers: the next call with the same data
overwrites them (copy what you keep), exactly as the next ``pin.forwardKinematics`` on a
``pin.Data`` does. As with ``pin.Data``, give each Python thread a DualData of its own.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DualData", "BLOCK"]

#: configurations per kernel block (the value of dualkin.bridge.kernels.B, which imports
#: numba; tests/test_engine.py checks that they agree)
BLOCK = 128


def empty_node_buffers(n_nodes: int, n: int, velocities: bool):
    """Fresh ``(placements (n_nodes, 8, n), twists (n_nodes, 6, n) or None)``; node 0, the
    universe, is set (identity placement, zero twist) and never written again."""
    dq = np.empty((n_nodes, 8, n))
    dq[0] = 0.0
    dq[0, 0] = 1.0
    tw = None
    if velocities:
        tw = np.empty((n_nodes, 6, n))
        tw[0] = 0.0
    return dq, tw


class DualData:
    """Buffers of :meth:`DualModel.forward_kinematics` for up to ``capacity`` configurations.

    Attributes:
        model: the :class:`~dualkin.bridge.DualModel` it was made for.
        capacity: the largest batch (product of the batch shape) it holds.
        node_placements: ``(n_nodes, 8, capacity)`` unit dual quaternions [r; s] per node.
        node_twists: ``(n_nodes, 6, capacity)`` LOCAL twists (ω; v), or None when made with
            ``velocities=False``.
        flags: ``(nblocks,)`` int8, the kernels' per-block input flags.
    """

    def __init__(self, dm, capacity: int = 1, *, velocities: bool = True):
        if isinstance(capacity, bool) or not isinstance(capacity, (int, np.integer)) \
                or capacity < 1:
            raise ValueError(f"create_data(n): n must be an int >= 1, got {capacity!r}")
        self.model = dm
        self.capacity = int(capacity)
        self.node_placements, self.node_twists = empty_node_buffers(
            dm.n_nodes, self.capacity, velocities)
        self.flags = np.zeros(-(-self.capacity // BLOCK), dtype=np.int8)
        self._scratches = []  # the FK kernel's scratch per thread, made on first use

    def check(self, dm, n: int, with_v: bool) -> None:
        """Raise ``ValueError`` unless these buffers fit a call on ``n`` configurations."""
        if self.model is not dm:
            raise ValueError(
                f"data was created for robot '{self.model.name}' ({self.model!r}), not for this"
                f" DualModel '{dm.name}': use dm.create_data(n) of the model you call"
            )
        if n > self.capacity:
            raise ValueError(
                f"data holds {self.capacity} configurations, the call has {n}: create it with"
                f" dm.create_data({n})"
            )
        if with_v and self.node_twists is None:
            raise ValueError(
                "data was created with velocities=False, but v was given: use"
                " dm.create_data(n) (velocities=True)"
            )

    def __repr__(self) -> str:
        vel = "with twists" if self.node_twists is not None else "placements only"
        return f"DualData('{self.model.name}', capacity={self.capacity}, {vel})"
