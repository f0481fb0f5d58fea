"""``dualkin compile``: compile every kernel for this CPU now (or load it from the cache)."""

from __future__ import annotations

NAME = "compile"
HELP = "compile the numba kernels for this CPU now (for images and CI); prints the seconds"
ORDER = 90


def add_arguments(parser) -> None:
    parser.description = (
        "Compile (or load from numba's cache) every batched kernel: forward kinematics,"
        " frames, twists, Jacobians, Cayley-n coordinates, tangent operators and the inverse"
        " kinematics step. The first call of a kernel in a fresh environment compiles it; running this once (in an"
        " image build, in CI) makes every later process start fast. The cache lives in"
        " __pycache__ next to the sources, or in NUMBA_CACHE_DIR."
    )


def run(args) -> int:
    from ..bridge.warmup import warm_up
    from ..cli import UsageError
    from ..ik.warmup import warm_up as warm_up_ik

    try:
        seconds = warm_up()
        seconds.update(warm_up_ik())
    except ImportError as exc:
        raise UsageError(str(exc)) from None
    width = max(len(k) for k in seconds)
    for what, s in seconds.items():
        print(f"{what:<{width}}  {s:6.2f} s")
    print(f"{'total':<{width}}  {sum(seconds.values()):6.2f} s")
    return 0
