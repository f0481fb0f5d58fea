"""Batched inverse kinematics in Cayley-n coordinates (issue 17; docs/ik.md).

``solve(dm, frame, targets, q0=None, *, n=3, tol=1e-10, max_iterations=100, restarts=5,
joint_limits=True, mode="pose", weights=None, seed=0, backend="auto") -> IKResult``.

Modules, one job each: :mod:`~dualkin.ik.targets` (what a target may be),
:mod:`~dualkin.ik.configuration` (q ⊕ dq, limits, seeds), :mod:`~dualkin.ik.residual`
(Cayley-n pose error and its Jacobian dcay_n⁻ᵀ·J), :mod:`~dualkin.ik.step` (the
bound-constrained damped least-squares step), :mod:`~dualkin.ik.flips` (flips that
keep the frame's orientation), :mod:`~dualkin.ik.solver` (the batched loop
with restarts), :mod:`~dualkin.ik.result` (``IKResult``). Above the bridge: it imports
``dualkin.bridge``, ``dualkin.cayley``, ``dualkin.kinematics`` and ``dualkin.robots``
(for seeds), never Pinocchio itself.
"""

from .result import IKResult
from .solver import solve

__all__ = ["IKResult", "solve"]
