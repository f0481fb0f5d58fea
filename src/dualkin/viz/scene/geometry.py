"""Numpy-only geometry for the viewer: frames for three.js primitives, screw decompositions,
tube and sphere meshes, geometry placements of a robot.

Nothing here imports meshcat. three.js (and so meshcat) builds cylinders and cones along
their local **y** axis, centred at the origin, cone tip towards +y; every helper below that
returns a 4x4 for a primitive follows that convention.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "EPS",
    "as_rgba",
    "color_int",
    "frame_y_along",
    "geometry_placements",
    "helix_points",
    "line_foot",
    "line_from_plucker",
    "plucker_from_line",
    "quaternions_xyzw_from_matrices",
    "screw_from_twist",
    "segment_frame",
    "sphere_mesh",
    "tube_mesh",
    "unit",
]

#: lengths below this are treated as zero (directions, twists)
EPS = 1e-12

_NAMED = {
    "red": (1.0, 0.0, 0.0),
    "green": (0.0, 0.8, 0.0),
    "blue": (0.0, 0.2, 1.0),
    "magenta": (1.0, 0.0, 1.0),
    "cyan": (0.0, 0.9, 0.9),
    "yellow": (1.0, 0.9, 0.0),
    "orange": (1.0, 0.5, 0.0),
    "white": (1.0, 1.0, 1.0),
    "gray": (0.5, 0.5, 0.5),
    "black": (0.0, 0.0, 0.0),
}


def as_rgba(color, opacity: float | None = None) -> tuple[float, float, float, float]:
    """Normalise a colour: ``0xRRGGBB``, a name, ``(r, g, b)`` or ``(r, g, b, a)`` floats in [0, 1].

    ``opacity``, when given, overrides the alpha.
    """
    if isinstance(color, str):
        try:
            rgb = _NAMED[color.lower()]
        except KeyError:
            raise ValueError(f"unknown colour name {color!r}; known: {sorted(_NAMED)}") from None
        rgba = (*rgb, 1.0)
    elif isinstance(color, (int, np.integer)):
        c = int(color)
        if not 0 <= c <= 0xFFFFFF:
            raise ValueError(f"colour int must be 0xRRGGBB, got {color!r}")
        rgba = ((c >> 16 & 255) / 255.0, (c >> 8 & 255) / 255.0, (c & 255) / 255.0, 1.0)
    else:
        arr = np.asarray(color, dtype=float).ravel()
        if arr.shape not in ((3,), (4,)) or np.any(arr < 0) or np.any(arr > 1):
            raise ValueError(f"colour must be (r, g, b[, a]) in [0, 1], got {color!r}")
        rgba = (*map(float, arr[:3]), float(arr[3]) if arr.size == 4 else 1.0)
    if opacity is not None:
        if not 0.0 <= opacity <= 1.0:
            raise ValueError(f"opacity must be in [0, 1], got {opacity}")
        rgba = (*rgba[:3], float(opacity))
    return rgba


def color_int(color) -> int:
    """``0xRRGGBB`` of a colour accepted by :func:`as_rgba` (alpha dropped)."""
    r, g, b, _ = as_rgba(color)
    return (round(r * 255) << 16) | (round(g * 255) << 8) | round(b * 255)


def unit(v, what: str = "direction") -> np.ndarray:
    """``v / |v|`` along the last axis; raises ``ValueError`` for a zero vector."""
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(n < EPS):
        raise ValueError(f"{what} must be non-zero, got {v.tolist()}")
    return v / n


def _perpendicular(d: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to each unit ``d`` (..., 3), smooth away from the z axis."""
    a = np.where(np.abs(d[..., 2:3]) < 0.9, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    x = np.cross(a, d)
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def frame_y_along(origin, direction) -> np.ndarray:
    """4x4 (batched over leading axes) whose **y** axis is ``direction`` and origin ``origin``.

    Columns are (x, d, x × d): right-handed, det = +1.
    """
    d = unit(direction)
    o = np.asarray(origin, dtype=float)
    d, o = np.broadcast_arrays(d, o)
    x = _perpendicular(d)
    z = np.cross(x, d)
    T = np.zeros((*d.shape[:-1], 4, 4))
    T[..., :3, 0] = x
    T[..., :3, 1] = d
    T[..., :3, 2] = z
    T[..., :3, 3] = o
    T[..., 3, 3] = 1.0
    return T


def segment_frame(p0, p1) -> tuple[np.ndarray, np.ndarray]:
    """Frames and lengths placing a y-axis, origin-centred cylinder on segments p0 → p1.

    Returns ``(T (..., 4, 4), length (...))``.
    """
    p0 = np.asarray(p0, dtype=float)
    p1 = np.asarray(p1, dtype=float)
    d = p1 - p0
    length = np.linalg.norm(d, axis=-1)
    if np.any(length < EPS):
        raise ValueError("segment of zero length")
    return frame_y_along(0.5 * (p0 + p1), d), length


def line_foot(point, direction) -> np.ndarray:
    """Foot of the perpendicular from the world origin on the line (point, direction):
    the foot point of its Plücker line (:meth:`dualkin.algebra.DualVector.foot_point`)."""
    from ...algebra import DualVector

    return DualVector.line_through(point, unit(direction)).foot_point()


def plucker_from_line(point, direction) -> tuple[np.ndarray, np.ndarray]:
    """Plücker coordinates ``(u, m)`` of a line: unit direction u and moment m = p × u
    (:meth:`dualkin.algebra.DualVector.line_through`)."""
    from ...algebra import DualVector

    line = DualVector.line_through(point, unit(direction))
    return np.asarray(line.real), np.asarray(line.dual)


def line_from_plucker(direction, moment) -> tuple[np.ndarray, np.ndarray]:
    """``(foot point, unit direction)`` of the Plücker line (d, m), m = p × d, from the
    dual vector d + εm (:meth:`~dualkin.algebra.DualVector.foot_point`,
    :meth:`~dualkin.algebra.DualVector.direction`); m is assumed ⊥ d (a line), a component
    of m along d is ignored."""
    from ...algebra import DualVector

    d = np.asarray(direction, dtype=float)
    if np.any(np.sum(d * d, axis=-1) < EPS**2):
        raise ValueError("Plücker direction must be non-zero")
    line = DualVector(d, np.asarray(moment, dtype=float))
    return line.foot_point(), line.direction()


def screw_from_twist(omega, v):
    """Screw axis of one twist ω + εv (v = velocity of the point at the world origin), from
    the algebra's decomposition a = α u_a of a dual vector (Proposition 1,
    :meth:`dualkin.algebra.DualVector.unit`) and the foot of its line.

    Returns ``(point, direction, angular, linear)``: the foot of the axis (closest to the
    origin), its unit direction u, the angular speed |ω| = Re α and the translation speed
    along the axis Du α (pitch = linear / angular). A pure translation (ω = 0) gives the
    axis through the origin along v with angular = 0; the zero twist raises ``ValueError``.
    """
    from ...algebra import DualVector

    t = DualVector(np.asarray(omega, dtype=float).reshape(3), np.asarray(v, dtype=float).reshape(3))
    try:
        alpha, line = t.unit()
    except ValueError:
        raise ValueError("zero twist has no axis") from None
    angular = float(alpha.real)
    point = t.foot_point() if angular > 0 else np.zeros(3)
    return np.asarray(point, dtype=float), np.asarray(line.real, dtype=float), angular, \
        float(alpha.dual)


def helix_points(point, direction, pitch: float, radius: float, turns: float, n: int = 96,
                 start_phase: float = 0.0) -> np.ndarray:
    """(n, 3) points of the helix of a screw: radius ``radius`` about the axis, advancing
    ``pitch`` along it per radian (a right-handed screw for pitch > 0), centred on ``point``.
    """
    u = unit(direction)
    x = _perpendicular(u)
    y = np.cross(u, x)
    t = start_phase + np.linspace(-np.pi * turns, np.pi * turns, n)
    axial = pitch * (t - start_phase)
    return (np.asarray(point, dtype=float) + radius * np.cos(t)[:, None] * x
            + radius * np.sin(t)[:, None] * y + axial[:, None] * u)


def tube_mesh(points, radius: float, sides: int = 8,
              closed_joints: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """A triangle mesh for a polyline: one open prism per segment (``sides`` faces),
    plus a small octahedron-like cap at each interior joint so bends have no gaps.

    Returns ``(vertices (V, 3) float64, faces (F, 3) int)``.
    """
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3 or len(P) < 2:
        raise ValueError(f"points must be (N >= 2, 3), got shape {P.shape}")
    d = P[1:] - P[:-1]
    keep = np.linalg.norm(d, axis=1) > EPS
    if not np.any(keep):
        raise ValueError("polyline has zero length")
    p0, p1, d = P[:-1][keep], P[1:][keep], d[keep]
    m = len(d)
    T = frame_y_along(np.zeros_like(d), d)
    x, z = T[:, :3, 0], T[:, :3, 2]
    a = 2 * np.pi * np.arange(sides) / sides
    ring = radius * (np.cos(a)[None, :, None] * x[:, None, :]
                     + np.sin(a)[None, :, None] * z[:, None, :])          # (m, sides, 3)
    verts = np.concatenate([p0[:, None, :] + ring, p1[:, None, :] + ring], axis=1)
    k = np.arange(sides)
    k1 = (k + 1) % sides
    quad = np.concatenate([np.stack([k, k1, sides + k], 1),
                           np.stack([k1, sides + k1, sides + k], 1)])   # (2 sides, 3)
    faces = quad[None, :, :] + (2 * sides * np.arange(m))[:, None, None]
    V, F = verts.reshape(-1, 3), faces.reshape(-1, 3)
    if closed_joints and m > 1:
        sv, sf = sphere_mesh(p1[:-1], radius, subdivisions=0)
        F = np.concatenate([F, sf + len(V)])
        V = np.concatenate([V, sv])
    return V, F


_ICO_CACHE: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    if subdivisions in _ICO_CACHE:
        return _ICO_CACHE[subdivisions]
    t = (1 + 5**0.5) / 2
    v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]],
                 dtype=float)
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                  [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                  [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                  [8, 6, 7], [9, 8, 1]])
    verts = list(v / np.linalg.norm(v, axis=1, keepdims=True))
    faces = f
    for _ in range(subdivisions):
        cache: dict[tuple[int, int], int] = {}

        def mid(i: int, j: int, cache=cache) -> int:
            key = (min(i, j), max(i, j))
            if key not in cache:
                p = verts[i] + verts[j]
                verts.append(p / np.linalg.norm(p))
                cache[key] = len(verts) - 1
            return cache[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        faces = np.array(new)
    out = (np.array(verts), np.asarray(faces))
    _ICO_CACHE[subdivisions] = out
    return out


def sphere_mesh(centers, radius: float, subdivisions: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """One merged triangle mesh of spheres (icospheres) of ``radius`` at each of ``centers``
    (N, 3). Vertex block i (``len(vertices) // N`` vertices each) belongs to sphere i.
    """
    C = np.asarray(centers, dtype=float).reshape(-1, 3)
    v, f = _icosphere(subdivisions)
    V = (C[:, None, :] + radius * v[None, :, :]).reshape(-1, 3)
    F = (f[None, :, :] + len(v) * np.arange(len(C))[:, None, None]).reshape(-1, 3)
    return V, F


def geometry_placements(joint_placements, parent_joints, placements, scales=None) -> np.ndarray:
    """World placements of geometry objects, oMg = oMi[parentJoint] · placement (· diag(scale)).

    ``joint_placements``: (..., njoints, 4, 4), Pinocchio joint indexing (0 = universe);
    ``parent_joints``: (ngeom,) ints; ``placements``: (ngeom, 4, 4) geometry placements in their
    parent joint; ``scales``: optional (ngeom, 3) mesh scales, applied on the right as
    Pinocchio's MeshcatVisualizer does. Returns (..., ngeom, 4, 4).
    """
    oMi = np.asarray(joint_placements, dtype=float)
    if oMi.shape[-2:] != (4, 4):
        raise ValueError(f"joint placements must be (..., njoints, 4, 4), got {oMi.shape}")
    idx = np.asarray(parent_joints, dtype=int)
    if idx.size and idx.max() >= oMi.shape[-3]:
        raise ValueError(f"a geometry has parent joint {idx.max()} but only "
                         f"{oMi.shape[-3]} joint placements were given")
    M = np.asarray(placements, dtype=float)
    if scales is not None:
        S = np.zeros((len(idx), 4, 4))
        S[:, [0, 1, 2], [0, 1, 2]] = np.asarray(scales, dtype=float)
        S[:, 3, 3] = 1.0
        M = M @ S
    return oMi[..., idx, :, :] @ M


def quaternions_xyzw_from_matrices(R) -> np.ndarray:
    """Unit quaternions in three.js order (x, y, z, w) of rotation matrices (..., 3, 3)
    (or the rotation block of (..., 4, 4)); w >= 0 is not enforced (see :func:`_continuous`).
    """
    R = np.asarray(R, dtype=float)[..., :3, :3]
    tr = np.trace(R, axis1=-2, axis2=-1)
    diag = np.diagonal(R, axis1=-2, axis2=-1)
    # four candidate magnitudes (Shepperd): |w|, |x|, |y|, |z| (times 2)
    cand = np.stack([1 + tr, 1 + 2 * diag[..., 0] - tr, 1 + 2 * diag[..., 1] - tr,
                     1 + 2 * diag[..., 2] - tr], axis=-1)
    k = np.argmax(cand, axis=-1)
    s = np.sqrt(np.maximum(np.take_along_axis(cand, k[..., None], -1)[..., 0], 1e-300))
    r21, r12 = R[..., 2, 1], R[..., 1, 2]
    r02, r20 = R[..., 0, 2], R[..., 2, 0]
    r10, r01 = R[..., 1, 0], R[..., 0, 1]
    q = np.empty((*R.shape[:-2], 4))  # (w, x, y, z)
    cases = [
        np.stack([s * s, r21 - r12, r02 - r20, r10 - r01], -1),
        np.stack([r21 - r12, s * s, r01 + r10, r02 + r20], -1),
        np.stack([r02 - r20, r01 + r10, s * s, r12 + r21], -1),
        np.stack([r10 - r01, r02 + r20, r12 + r21, s * s], -1),
    ]
    for i, c in enumerate(cases):
        q = np.where((k == i)[..., None], c / (2 * s[..., None]), q)
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return q[..., [1, 2, 3, 0]]


def _continuous(q: np.ndarray, axis: int = 0) -> np.ndarray:
    """Flip signs along ``axis`` so consecutive quaternions have a non-negative dot product."""
    q = np.moveaxis(np.asarray(q, dtype=float), axis, 0)
    dots = np.sum(q[1:] * q[:-1], axis=-1)
    sgn = np.concatenate([np.ones((1, *dots.shape[1:])), np.where(dots < 0, -1.0, 1.0)])
    return np.moveaxis(q * np.cumprod(sgn, axis=0)[..., None], 0, axis)
