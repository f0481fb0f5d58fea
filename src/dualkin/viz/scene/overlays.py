"""Overlay primitives drawn into a meshcat node: lines, arrows, triads, screw axes, twists,
paths and markers, from plain numpy inputs.

meshcat/three.js ignore line widths (WebGL draws 1-pixel lines), so every line here is a
thin cylinder and every arrow head a cone (``meshcat.geometry.Cylinder`` with
``radiusTop=0``): both are built by three.js along their local **y** axis, centred on the
origin, the cone tip at +y (see :func:`dualkin.viz.scene.geometry.frame_y_along`). Long or batched
shapes (polylines, helices, many markers) are one merged triangle mesh each, so a path of
thousands of points is a single meshcat command.

Each function draws the children of ``node`` (the overlay's own group node, which the
:class:`~dualkin.viz.scene.viewer.Viewer` creates at ``/dualkin/overlays/<name>`` and toggles
with its ``visible`` property) and returns the names of the children it made.
meshcat is imported here only inside the functions.
"""

from __future__ import annotations

import numpy as np

from .geometry import (
    EPS,
    as_rgba,
    color_int,
    frame_y_along,
    helix_points,
    line_foot,
    segment_frame,
    sphere_mesh,
    tube_mesh,
    unit,
)

__all__ = [
    "AXIS_COLORS",
    "draw_arrow",
    "draw_grid",
    "draw_line",
    "draw_markers",
    "draw_path",
    "draw_screw_axis",
    "draw_triad",
    "draw_twist",
    "grid_spacing",
]

#: x, y, z axis colours of a triad
AXIS_COLORS = (0xFF0000, 0x00C000, 0x0040FF)


def _material(color, opacity=None, kind: str = "lambert"):
    import meshcat.geometry as mg

    r, g, b, a = as_rgba(color, opacity)
    cls = {"lambert": mg.MeshLambertMaterial, "basic": mg.MeshBasicMaterial,
           "phong": mg.MeshPhongMaterial}[kind]
    return cls(color=color_int((r, g, b)), opacity=a)


def _cylinder(node, T, length: float, radius: float, material, radius_top=None):
    import meshcat.geometry as mg

    if radius_top is None:
        geom = mg.Cylinder(float(length), float(radius))
    else:
        geom = mg.Cylinder(float(length), radiusTop=float(radius_top), radiusBottom=float(radius))
    node.set_object(geom, material)
    node.set_transform(np.asarray(T, dtype=float))


def _mesh(node, vertices, faces, material):
    import meshcat.geometry as mg

    node.set_object(mg.TriangularMeshGeometry(np.asarray(vertices), np.asarray(faces)), material)


def _cone(node, base, direction, height: float, radius: float, material):
    u = unit(direction)
    _cylinder(node, frame_y_along(np.asarray(base, float) + 0.5 * height * u, u), height,
              radius, material, radius_top=0.0)


def draw_line(node, point, direction, length: float = 2.0, radius: float = 0.004,
              color=0xFF00FF, opacity=None) -> list[str]:
    """An (infinite, Plücker) line through ``point`` along ``direction``, drawn as a cylinder
    of ``length`` centred at the line's foot (the point closest to the world origin)."""
    if length <= 0 or radius <= 0:
        raise ValueError("length and radius must be positive")
    foot = line_foot(point, direction)
    _cylinder(node["line"], frame_y_along(foot, direction), length, radius,
              _material(color, opacity))
    return ["line"]


def _arrow_parts(node, origin, vector, radius, head_radius, head_length, material) -> list[str]:
    o = np.asarray(origin, dtype=float)
    v = np.asarray(vector, dtype=float)
    L = float(np.linalg.norm(v))
    if L < EPS:
        raise ValueError("arrow vector must be non-zero")
    u = v / L
    head_radius = 2.5 * radius if head_radius is None else head_radius
    head_length = 4.0 * head_radius if head_length is None else head_length
    head_length = min(head_length, 0.5 * L)
    shaft = L - head_length
    _cylinder(node["shaft"], frame_y_along(o + 0.5 * shaft * u, u), shaft, radius, material)
    _cone(node["head"], o + shaft * u, u, head_length, head_radius, material)
    return ["shaft", "head"]


def draw_arrow(node, origin, vector, radius: float = 0.006, color=0xFF8000, opacity=None,
               head_radius: float | None = None, head_length: float | None = None) -> list[str]:
    """An arrow from ``origin`` to ``origin + vector``: cylinder shaft + cone head
    (head radius 2.5 × shaft radius and length 4 × head radius unless given; the head
    never takes more than half the arrow)."""
    return _arrow_parts(node, origin, vector, radius, head_radius, head_length,
                        _material(color, opacity))


def draw_triad(node, T, scale: float = 0.1, radius: float | None = None,
               colors=AXIS_COLORS, opacity=None) -> list[str]:
    """A frame: x, y, z arrows of length ``scale`` (red, green, blue). The overlay node's
    own transform is set to ``T`` (so the triad can be moved or animated as one node); the
    arrows are drawn in its local coordinates."""
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ValueError(f"triad pose must be 4x4, got {T.shape}")
    radius = 0.04 * scale if radius is None else radius
    node.set_transform(T)
    names = []
    for axis, name, c in zip(np.eye(3), "xyz", colors):
        _arrow_parts(node[name], np.zeros(3), scale * axis, radius, None, None,
                     _material(c, opacity))
        names.append(name)
    return names


def draw_screw_axis(node, point, direction, pitch: float, length: float = 1.0,
                    radius: float = 0.004, helix_radius: float = 0.04, turns: float = 1.5,
                    color=0xFFD700, helix_color=None, opacity=None) -> list[str]:
    """A screw axis: the axis line (``length``, centred at its foot) plus a helix of radius
    ``helix_radius`` advancing ``pitch`` (length per radian) along the axis, right-handed
    for pitch > 0, with a cone at its end giving the sense. ``pitch = 0`` (pure rotation)
    draws a circle with the cone; ``pitch = ±inf`` (pure translation) draws an arrow along
    the axis instead of the helix. The helix is centred at the axis foot and clipped to
    ``length``.
    """
    u = unit(direction)
    foot = line_foot(point, u)
    mat = _material(color, opacity)
    hmat = mat if helix_color is None else _material(helix_color, opacity)
    names = draw_line(node, foot, u, length, radius, color, opacity)
    if not np.isfinite(pitch):
        sense = 1.0 if pitch > 0 else -1.0
        names += [f"translation/{n}" for n in _arrow_parts(
            node["translation"], foot - 0.15 * length * sense * u, 0.3 * length * sense * u,
            2 * radius, None, None, hmat)]
        return names
    # clip the number of turns so the helix stays within the drawn axis
    if abs(pitch) > EPS:
        turns = min(turns, 0.8 * length / (2 * np.pi * abs(pitch)))
    turns = max(turns, 0.25)
    tube_r = max(0.6 * radius, 1e-4)
    pts = helix_points(foot, u, float(pitch), helix_radius, turns, n=max(24, int(64 * turns)))
    V, F = tube_mesh(pts, tube_r, sides=6)
    _mesh(node["helix"], V, F, hmat)
    tangent = pts[-1] - pts[-2]
    _cone(node["helix_head"], pts[-1], tangent, 6 * tube_r * 2, 3 * tube_r * 2, hmat)
    return names + ["helix", "helix_head"]


def _arc_points(center, u, radius, angle, n=48):
    u = unit(u)
    a = np.where(abs(u[2]) < 0.9, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    x = np.cross(a, u)
    x /= np.linalg.norm(x)
    y = np.cross(u, x)
    t = np.linspace(0.0, angle, n)
    return center + radius * (np.cos(t)[:, None] * x + np.sin(t)[:, None] * y)


def draw_twist(node, point_on_axis, axis_direction, angular: float, linear: float,
               length: float = 1.0, radius: float = 0.004, scale_angular: float = 1.0,
               scale_linear: float = 0.2, arc_radius: float = 0.06, color=0x00E0E0,
               opacity=None) -> list[str]:
    """A twist in screw form: angular speed ``angular`` about, and translation speed
    ``linear`` along, the axis (point, unit direction); ω = angular·u, v_axis = linear·u.

    Draws the axis line, a straight arrow along the axis of length ``scale_linear·linear``
    (from the foot; omitted when zero) and a curved arrow about the axis sweeping
    ``scale_angular·angular`` radians (clipped to 1.9π, sense = sign; omitted when zero).
    Use :func:`dualkin.viz.scene.geometry.screw_from_twist` for a twist given as ω + εv.
    """
    u = unit(axis_direction)
    foot = line_foot(point_on_axis, u)
    mat = _material(color, opacity)
    names = draw_line(node, foot, u, length, radius, color, opacity)
    if abs(linear * scale_linear) > EPS:
        names += [f"linear/{n}" for n in _arrow_parts(
            node["linear"], foot, scale_linear * linear * u, 1.5 * radius, None, None, mat)]
    sweep = float(np.clip(scale_angular * angular, -1.9 * np.pi, 1.9 * np.pi))
    if abs(sweep) > 1e-6:
        tube_r = max(0.8 * radius, 1e-4)
        head = min(8 * tube_r, 0.5 * abs(sweep) * arc_radius)
        # the arc stops short of the head, which then points along the tangent
        stop = sweep - np.sign(sweep) * head / arc_radius
        pts = _arc_points(foot, u, arc_radius, stop, n=max(8, int(24 * abs(stop))))
        if len(pts) >= 2 and abs(stop) > 1e-6:
            V, F = tube_mesh(pts, tube_r, sides=6)
            _mesh(node["angular"], V, F, mat)
            names.append("angular")
        end = _arc_points(foot, u, arc_radius, stop, n=2)[-1]
        tangent = np.sign(sweep) * np.cross(u, end - foot)
        _cone(node["angular_head"], end, tangent, head, 3.5 * tube_r, mat)
        names.append("angular_head")
    return names


def draw_path(node, points, color=0x00C0FF, radius: float = 0.004, style: str = "tube",
              markers: bool = False, marker_radius: float | None = None,
              marker_color=None, opacity=None) -> list[str]:
    """A polyline through ``points`` (N, 3). ``style="tube"``: one merged mesh of thin
    cylinders (visible at any zoom); ``"line"``: meshcat's 1-pixel ``Line``. With
    ``markers=True`` a sphere is added at every point (radius ``marker_radius``, default
    2 × ``radius``)."""
    import meshcat.geometry as mg

    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3 or len(P) < 2:
        raise ValueError(f"path points must be (N >= 2, 3), got shape {P.shape}")
    names = []
    if style == "tube":
        V, F = tube_mesh(P, radius)
        _mesh(node["tube"], V, F, _material(color, opacity))
        names.append("tube")
    elif style == "line":
        r, g, b, a = as_rgba(color, opacity)
        node["line"].set_object(mg.Line(mg.PointsGeometry(P.T.astype(np.float32)),
                                        mg.LineBasicMaterial(color=color_int((r, g, b)),
                                                             opacity=a)))
        names.append("line")
    else:
        raise ValueError(f"style must be 'tube' or 'line', got {style!r}")
    if markers:
        mr = 2 * radius if marker_radius is None else marker_radius
        V, F = sphere_mesh(P, mr)
        _mesh(node["markers"], V, F,
              _material(color if marker_color is None else marker_color, opacity))
        names.append("markers")
    return names


def draw_markers(node, points, color=0x40FF40, radius: float = 0.015, style: str = "spheres",
                 opacity=None) -> list[str]:
    """Markers at ``points`` (N, 3) (e.g. Cayley branch switches): ``"spheres"`` is one
    merged icosphere mesh (shaded, world-sized); ``"points"`` is meshcat's ``Points``
    (square sprites of world size 2 × ``radius``)."""
    import meshcat.geometry as mg

    P = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(P) == 0:
        raise ValueError("no marker points")
    if style == "spheres":
        V, F = sphere_mesh(P, radius)
        _mesh(node["spheres"], V, F, _material(color, opacity))
        return ["spheres"]
    if style == "points":
        # meshcat's PointsMaterial always sets vertexColors: give every point its colour
        rgb = np.tile(np.array(as_rgba(color)[:3], dtype=np.float32)[:, None], (1, len(P)))
        node["points"].set_object(mg.Points(mg.PointsGeometry(P.T.astype(np.float32), rgb),
                                            mg.PointsMaterial(size=2 * radius,
                                                              color=color_int(color))))
        return ["points"]
    raise ValueError(f"style must be 'spheres' or 'points', got {style!r}")


def segment_cylinders(node, p0, p1, radius: float, color=0xFFFFFF, opacity=None) -> list[str]:
    """Individual cylinders for segments p0[i] → p1[i] (one node each, ``"0"``, ``"1"``…);
    for a few segments that must be moved independently."""
    T, L = segment_frame(p0, p1)
    T, L = T.reshape(-1, 4, 4), np.ravel(L)
    mat = _material(color, opacity)
    for i in range(len(L)):
        _cylinder(node[str(i)], T[i], L[i], radius, mat)
    return [str(i) for i in range(len(L))]


def grid_spacing(half_size: float, lines: int = 10) -> float:
    """A round spacing (1, 2 or 5 × 10^k m) giving about ``lines`` lines per half-size."""
    raw = max(float(half_size), 1e-6) / lines
    k = np.floor(np.log10(raw))
    return float(min(m * 10.0**k for m in (1, 2, 5, 10) if m * 10.0**k >= raw))


def draw_grid(node, center, half_size: float, spacing: float | None = None,
              color=0x9A9A9A) -> list[str]:
    """A square ground grid (z = 0) of half-size ``half_size`` m about ``center`` (x, y),
    lines every ``spacing`` m (default :func:`grid_spacing`), drawn as 1-pixel
    ``LineSegments`` cut at every crossing. Short segments matter: headless Chromium's
    software WebGL drops a line that has an end behind the camera, so a grid of long lines
    seen from near the ground shows only as a distant band."""
    import meshcat.geometry as mg

    h = float(half_size)
    if not h > 0 or not np.isfinite(h):
        raise ValueError(f"grid half_size must be a positive number of metres, got {half_size}")
    s = grid_spacing(h) if spacing is None else float(spacing)
    if not s > 0:
        raise ValueError(f"grid spacing must be > 0, got {spacing}")
    c = np.asarray(center, dtype=float).reshape(-1)[:2]

    def positions(lo: float, hi: float) -> np.ndarray:   # the rim and the round lines inside
        ticks = np.arange(np.ceil(lo / s), np.floor(hi / s) + 1) * s
        return np.unique(np.concatenate([[lo], ticks[(ticks > lo) & (ticks < hi)], [hi]]))

    xs, ys = positions(c[0] - h, c[0] + h), positions(c[1] - h, c[1] + h)
    segs = []
    for x in xs:                                   # lines along y, cut at every crossing
        segs.append(np.stack([np.stack([np.full(len(ys) - 1, x), ys[:-1]], -1),
                              np.stack([np.full(len(ys) - 1, x), ys[1:]], -1)], 1))
    for y in ys:                                   # lines along x
        segs.append(np.stack([np.stack([xs[:-1], np.full(len(xs) - 1, y)], -1),
                              np.stack([xs[1:], np.full(len(xs) - 1, y)], -1)], 1))
    S = np.concatenate(segs)                       # (M, 2, 2): segment, end, xy
    P = np.concatenate([S.reshape(-1, 2), np.zeros((2 * len(S), 1))], axis=1)
    node["lines"].set_object(mg.LineSegments(mg.PointsGeometry(P.T.astype(np.float32)),
                                             mg.LineBasicMaterial(color=color_int(color))))
    return ["lines"]
