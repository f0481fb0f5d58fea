"""How dualkin reaches its compiled kernels: lazy loading, cache stamps, the first-call notice.

* :func:`numba_available` — whether numba imports (looked up once, without importing it);
  where it cannot, :func:`warn_numpy_fallback` warns once that the numpy backend runs
  instead and what that costs.
* :func:`source_stamp` — a hash of the source files a kernel module compiles in. numba's
  on-disk cache (``cache=True``) only watches the file that defines a function, not the
  helpers it inlines from other files, so the kernel modules define their entry points in a
  factory that closes over this stamp: numba keys its cache on the closure's values, and a
  change to any file the stamp covers recompiles the kernels.
* :func:`compiling` — a context manager around a kernel's first call in a process: when the
  call lasts longer than a moment (numba compiles for this CPU, once, then reads its
  cache), one line on stderr says so.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import sys
import threading
import warnings
from pathlib import Path

__all__ = ["compiling", "numba_available", "source_stamp", "warn_numpy_fallback"]

_FOUND: bool | None = None
_WARNED = False
_NOTICE_GIVEN = False

#: seconds a first call may take before the notice is printed: loading the kernels from
#: numba's cache takes 0.3–0.6 s here, compiling them 5–10 s
NOTICE_AFTER = 1.5


def numba_available() -> bool:
    """True when numba can be imported (found once, without importing it)."""
    global _FOUND
    if _FOUND is None:
        _FOUND = importlib.util.find_spec("numba") is not None
    return _FOUND


def warn_numpy_fallback(what: str) -> None:
    """Warn once per process that ``what`` runs the numpy backend because numba is missing."""
    global _WARNED
    if not _WARNED:
        _WARNED = True
        warnings.warn(
            f"{what}: numba cannot be imported, so dualkin runs its numpy reference backend,"
            " 10-100x slower on large batches than the compiled one (pip install numba)",
            RuntimeWarning,
            stacklevel=3,
        )


def source_stamp(*files: str) -> str:
    """SHA-256 of the given source files (paths), in order: the kernels' cache key."""
    h = hashlib.sha256()
    for f in files:
        h.update(Path(f).read_bytes())
    return h.hexdigest()


@contextlib.contextmanager
def compiling(what: str):
    """Print one notice on stderr if the body (a kernel's first call) takes a while."""
    global _NOTICE_GIVEN
    if _NOTICE_GIVEN:
        yield
        return

    def notice():
        global _NOTICE_GIVEN
        if not _NOTICE_GIVEN:
            _NOTICE_GIVEN = True
            print(
                f"dualkin: compiling {what} for this CPU (once; cached afterwards,"
                " `dualkin compile` warms every kernel)",
                file=sys.stderr,
                flush=True,
            )

    timer = threading.Timer(NOTICE_AFTER, notice)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
