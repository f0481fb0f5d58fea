"""Shared by the viz tests: process bookkeeping (no orphaned server or browser) and pixel
statistics of rendered scenes."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from tolerances import VIZ_PIXEL_DELTA

SRC = Path(__file__).resolve().parents[1] / "src"
#: processes of dualkin's viewer stack, recognised by their command line
STACK_MARKERS = ("chromium", "_meshcat_server", "playwright", "meshcat.servers")


def env_with_src(**extra) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(SRC) + os.pathsep + env.get("PYTHONPATH", "")
    env.update({k: str(v) for k, v in extra.items()})
    return env


def dualkin_command() -> list[str]:
    return [sys.executable, "-m", "dualkin"]


# --- processes --------------------------------------------------------------------------------
def pid_alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(") ", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return False


def wait_dead(pid: int, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not pid_alive(pid):
            return True
        time.sleep(0.05)
    return not pid_alive(pid)


def _read(path: str) -> bytes:
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError:
        return b""


def _processes():
    for entry in os.listdir("/proc"):
        if entry.isdigit() and pid_alive(int(entry)):
            yield int(entry)


def cmdline(pid: int) -> str:
    return _read(f"/proc/{pid}/cmdline").replace(b"\0", b" ").decode(errors="replace")


def descendants(pid: int | None = None) -> list[tuple[int, str]]:
    """(pid, cmdline) of every live descendant process of ``pid`` (default: this one)."""
    root = os.getpid() if pid is None else pid
    parent: dict[int, int] = {}
    for p in _processes():
        try:
            parent[p] = int(_read(f"/proc/{p}/stat").rsplit(b") ", 1)[1].split()[1])
        except (IndexError, ValueError):
            continue
    out, frontier = [], [root]
    while frontier:
        p = frontier.pop()
        for child, ppid in parent.items():
            if ppid == p:
                out.append((child, cmdline(child)))
                frontier.append(child)
    return out


def marked_processes(marker: str) -> list[tuple[int, str]]:
    """Live processes whose environment holds ``DUALKIN_TEST_MARKER=<marker>``: everything a
    subprocess started with :func:`env_with_src` (``DUALKIN_TEST_MARKER=marker``) left
    behind, wherever it was reparented to."""
    needle = f"DUALKIN_TEST_MARKER={marker}".encode()
    return [(p, cmdline(p)) for p in _processes()
            if needle in _read(f"/proc/{p}/environ").split(b"\0") and p != os.getpid()]


def wait_no_marked(marker: str, timeout: float = 5.0) -> list[tuple[int, str]]:
    deadline = time.monotonic() + timeout
    left = marked_processes(marker)
    while left and time.monotonic() < deadline:
        time.sleep(0.1)
        left = marked_processes(marker)
    return left


def stack_leftovers(profile_prefix: str) -> list[tuple[int, str]]:
    """Browser / server / driver processes of this test run: our descendants, plus any process
    anywhere using one of dualkin's browser profiles (a Chromium helper orphaned by a killed
    browser would be reparented away from us)."""
    mine = [(p, c) for p, c in descendants() if any(m in c for m in STACK_MARKERS)]
    orphans = [(p, cmdline(p)) for p in _processes() if profile_prefix in cmdline(p)]
    return sorted(set(mine) | set(orphans))


def kill_all(procs) -> None:
    for p, _ in procs:
        try:
            os.kill(p, 9)
        except OSError:
            pass


def run_dualkin(args, marker: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(dualkin_command() + list(args), capture_output=True, text=True,
                          timeout=timeout, env=env_with_src(DUALKIN_TEST_MARKER=marker))


# --- pixels -----------------------------------------------------------------------------------
def hue_mask(img: np.ndarray, hue: float, tol: float = 12.0, min_sat: float = 0.5,
             min_val: float = 0.2) -> np.ndarray:
    """Pixels of a saturated colour of the given hue (degrees)."""
    x = img.astype(float) / 255.0
    mx, mn = x.max(axis=2), x.min(axis=2)
    c = mx - mn
    r, g, b = x[..., 0], x[..., 1], x[..., 2]
    safe = np.where(c > 0, c, 1.0)
    h = np.where(mx == r, ((g - b) / safe) % 6, np.where(mx == g, (b - r) / safe + 2,
                                                          (r - g) / safe + 4)) * 60.0
    sat = np.where(mx > 0, c / np.where(mx > 0, mx, 1.0), 0.0)
    dh = np.abs((h - hue + 180.0) % 360.0 - 180.0)
    return (c > 0) & (sat >= min_sat) & (mx >= min_val) & (dh <= tol)


def hue_of(color: int) -> float:
    r, g, b = ((color >> 16) & 255) / 255, ((color >> 8) & 255) / 255, (color & 255) / 255
    mx, mn = max(r, g, b), min(r, g, b)
    c = mx - mn
    if c == 0:
        return 0.0
    if mx == r:
        h = ((g - b) / c) % 6
    elif mx == g:
        h = (b - r) / c + 2
    else:
        h = (r - g) / c + 4
    return 60.0 * h


def differing(a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of pixels whose colour differs by more than VIZ_PIXEL_DELTA in some channel."""
    return float(np.mean(np.abs(a.astype(int) - b.astype(int)).max(axis=2) > VIZ_PIXEL_DELTA))


def hue_counts(img: np.ndarray, hues: dict[str, float]) -> dict[str, int]:
    return {name: int(hue_mask(img, hue).sum()) for name, hue in hues.items()}


# --- independent references -----------------------------------------------------------------
def joint_screw_axes(model, joint_placements) -> list[tuple[int, np.ndarray, np.ndarray, float]]:
    """World screw axes ``(joint index, point, direction, pitch)`` of the 1-DoF joints at
    one configuration's joint placements (njoints, 4, 4): revolute pitch 0, prismatic
    pitch inf, helical its pitch, from Pinocchio's joint motion subspaces: the viz tests'
    independent reference for the dual-FK joint axes."""
    oMi = np.asarray(joint_placements, dtype=float)
    out = []
    for i in range(1, model.njoints):
        jm = model.joints[i]
        if jm.nv != 1:
            continue
        jd = jm.createData()
        S = np.asarray(jd.S, dtype=float).reshape(6, -1)[:, 0]     # [v, ω] local
        if not np.any(S):
            import pinocchio as pin

            jm.calc(jd, pin.neutral(model)[jm.idx_q:jm.idx_q + jm.nq])
            S = np.asarray(jd.S, dtype=float).reshape(6, -1)[:, 0]
        R, p = oMi[i, :3, :3], oMi[i, :3, 3]
        v, w = R @ S[:3], R @ S[3:]
        nw = np.linalg.norm(w)
        if nw > 1e-12:
            pitch = float(w @ v) / nw**2
            # the local axis passes through the joint origin, offset by w × v_perp / |w|²
            point = p + np.cross(w, v - pitch * w) / nw**2
            out.append((i, point, w / nw, pitch))
        elif np.linalg.norm(v) > 1e-12:
            out.append((i, p, v / np.linalg.norm(v), float("inf")))
    return out


def import_or_skip(name: str, variable: str = "DUALKIN_REQUIRE_BROWSER"):
    """``pytest.importorskip(name)``, except with ``variable`` = 1 (set by .ci/run): then a
    missing module is a collection error. (A module-level skip happens before conftest's
    report hook can turn skipped browser tests into failures.)"""
    import importlib

    import pytest

    if os.environ.get(variable) == "1":
        return importlib.import_module(name)
    return pytest.importorskip(name)
