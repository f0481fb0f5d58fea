"""The engine's acceptance figures against Pinocchio, in one run.

    python benchmarks/engine.py                        # the full set (a few minutes)
    python benchmarks/engine.py --rounds 9 --json engine.json
    python benchmarks/engine.py --sizes 256 --rounds 1 # a quick check that it all runs

Runs ``dualkin bench panda talos_full tiago_dual ur5 --compile`` (dualkin.bridge.bench;
every extra argument is passed on, see ``dualkin bench --help``) and prints its tables:

1. FK of every joint at N = 10⁴ (``--sizes``): ``dm.forward_kinematics(Q[, V])`` into a
   reused DualData and into a fresh result vs ``pin.forwardKinematics`` looped over Q;
2. latency, panda, reused DualData: 1 configuration vs 1 call, 8 vs 8 looped calls;
3. Jacobians, panda and talos_full: ``joint_jacobians()`` vs ``computeJointJacobians``,
   ``frame_jacobian`` (LOCAL, WORLD, LOCAL_WORLD_ALIGNED) vs ``computeJointJacobians`` +
   ``updateFramePlacements`` + ``getFrameJacobian``;
4. Cayley-3 of every joint of panda as a multiple of the FK call that made the poses;
5. compile time: the first FK call on an empty numba cache, in a subprocess.

Every ratio is Pinocchio / dual, timed alternately (pin, dual, pin, dual, …) and computed
per round; a cell is the median over the rounds (5), the range and the best-of.
Add ``--agreement`` (numba vs numpy backend on every model of ``dualkin validate --all``)
and ``--tangent`` (tangent operators) for the optional tables.
"""

from __future__ import annotations

import sys

from dualkin.cli import main as dualkin

ROBOTS = ["panda", "talos_full", "tiago_dual", "ur5"]


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    return dualkin(["bench", *ROBOTS, "--compile", *argv])


if __name__ == "__main__":
    raise SystemExit(main())
