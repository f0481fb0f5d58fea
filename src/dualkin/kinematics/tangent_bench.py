"""Timing of the compiled tangent operators (:mod:`dualkin.kinematics.fast`) against their
numpy reference: the inputs and the interleaved rounds behind ``dualkin bench --tangent``
and ``benchmarks/tangent_fast.py``. Benchmark code, not part of the engine."""

from __future__ import annotations

import importlib
import time

import numpy as np

from ..algebra import DualVector
from .fast import (
    dcay_body_fast,
    dcay_fast,
    dcay_inv_apply_fast,
    dcay_inv_body_fast,
    dcay_inv_fast,
    dexp_body_fast,
    dexp_fast,
    dexp_inv_apply_fast,
    dexp_inv_body_fast,
    dexp_inv_fast,
)

__all__ = ["OPERATORS", "tangent_rows", "tangent_samples"]

# the modules (the package exports functions of the same names)
_dcay_ref = importlib.import_module(".dcay", __package__)
_dexp_ref = importlib.import_module(".dexp", __package__)

OPERATORS = ("dcay", "dcay_body", "dcay_inv", "dcay_inv_body", "dexp", "dexp_body", "dexp_inv",
             "dexp_inv_body", "dcay_inv_apply", "dexp_inv_apply")


def _contenders(name: str, v: DualVector, a: DualVector, x: DualVector, n: int, threads):
    rc, re_ = _dcay_ref, _dexp_ref
    fast, ref, args = {
        "dcay": (dcay_fast, rc.dcay, (v, n)),
        "dcay_body": (dcay_body_fast, rc.dcay_body, (v, n)),
        "dcay_inv": (dcay_inv_fast, rc.dcay_inv, (v, n)),
        "dcay_inv_body": (dcay_inv_body_fast, rc.dcay_inv_body, (v, n)),
        "dexp": (dexp_fast, re_.dexp, (a,)),
        "dexp_body": (dexp_body_fast, re_.dexp_body, (a,)),
        "dexp_inv": (dexp_inv_fast, re_.dexp_inv, (a,)),
        "dexp_inv_body": (dexp_inv_body_fast, re_.dexp_inv_body, (a,)),
        "dcay_inv_apply": (dcay_inv_apply_fast, rc.dcay_inv_apply, (v, n, x)),
        "dexp_inv_apply": (dexp_inv_apply_fast, lambda a, x: re_.dexp_inv_axial(a).apply(x),
                           (a, x)),
    }[name]
    return (lambda: fast(*args, threads=threads)), (lambda: ref(*args))


def _max_difference(got, ref) -> float:
    """Scale-relative max difference: per pose max|Δ| / max(1, max|ref|), over real and dual."""
    g = np.concatenate([got.real.reshape(len(got.real), -1), got.dual.reshape(len(got.real), -1)], 1)
    r = np.concatenate([ref.real.reshape(len(ref.real), -1), ref.dual.reshape(len(ref.real), -1)], 1)
    scale = np.maximum(1.0, np.abs(r).max(1))
    return float(np.max(np.abs(g - r).max(1) / scale))


def tangent_samples(n_poses: int, n: int, seed: int = 0):
    """The benchmark's inputs: Cayley-n coordinates ``v`` (principal chart, rotation angles
    uniform in [0, π), normal translations), dual Euler vectors ``a`` (|Re a| uniform in
    [0, π)) and twists ``x``, each of batch shape ``(n_poses,)``."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n_poses, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    angle = rng.uniform(0.0, np.pi, size=(n_poses, 1))
    v = DualVector._new(np.tan(angle / (2 * n)) * u, rng.normal(size=(n_poses, 3)))
    a = DualVector._new(angle * u[::-1], rng.normal(size=(n_poses, 3)))
    x = DualVector._new(rng.normal(size=(n_poses, 3)), rng.normal(size=(n_poses, 3)))
    return v, a, x


def tangent_rows(n_poses: int = 10**6, rounds: int = 3, *, n: int = 3, operators=OPERATORS,
                 seed: int = 0, threads: int | None = None, peers=(), progress=None) -> list:
    """Per-pose time of each fast operator against its numpy reference, interleaved.

    Every round runs, for each operator in turn, the fast function (on ``threads``) and the
    reference once on the same ``n_poses`` inputs (:func:`tangent_samples`, order ``n`` for
    Cayley), plus each peer; the best round of each is kept (a shared, noisy machine:
    docs/performance.md). The first fast call of each operator (compilation or cache load)
    is made before the rounds.

    Args:
        peers: extra contenders timed in the same rounds, as dicts ``{"name": str, "fn":
            callable running ``calls`` calls, "calls": int, "operators": names}``, e.g. a
            loop of ``pin.Jexp6`` (benchmarks/tangent_fast.py builds it: this layer does not
            import Pinocchio); their per-call time goes into the rows of ``operators``.
        progress: optional callable(str) told what is being measured.

    Returns:
        One dict per operator: ``operator``, ``n`` (None for dexp), ``n_poses``,
        ``fast_ns`` and ``reference_ns`` (per pose), ``speedup`` = reference / fast,
        ``max_difference`` (scale-relative, fast vs reference on these inputs), and for a
        peer ``peer``, ``peer_ns`` (per call), ``peer_ratio`` = peer / fast.
    """
    v, a, x = tangent_samples(n_poses, n, seed)
    pairs = {name: _contenders(name, v, a, x, n, threads) for name in operators}
    diffs = {}
    for name, (fast, ref) in pairs.items():
        if progress:
            progress(f"warm-up and agreement: {name}")
        diffs[name] = _max_difference(fast(), ref())
    best = {key: float("inf") for name in pairs for key in (name + ":fast", name + ":ref")}
    best.update({"peer:" + p["name"]: float("inf") for p in peers})
    for k in range(rounds):
        if progress:
            progress(f"round {k + 1}/{rounds}")
        for name, (fast, ref) in pairs.items():
            for key, fn in ((name + ":fast", fast), (name + ":ref", ref)):
                t0 = time.perf_counter()
                fn()
                best[key] = min(best[key], time.perf_counter() - t0)
        for p in peers:
            t0 = time.perf_counter()
            p["fn"]()
            best["peer:" + p["name"]] = min(best["peer:" + p["name"]],
                                            (time.perf_counter() - t0) / p["calls"])
    rows = []
    for name in pairs:
        f = 1e9 * best[name + ":fast"] / n_poses
        r = 1e9 * best[name + ":ref"] / n_poses
        row = {"operator": name, "n": n if name.startswith("dcay") else None,
               "n_poses": n_poses, "fast_ns": f, "reference_ns": r, "speedup": r / f,
               "max_difference": diffs[name]}
        for p in peers:
            if name in p.get("operators", ()):
                pn = 1e9 * best["peer:" + p["name"]]
                row.update({"peer": p["name"], "peer_ns": pn, "peer_ratio": pn / f})
        rows.append(row)
    return rows
