"""Framing: where the camera goes so that a set of points fills the picture.

meshcat 0.3.2's camera is a three.js ``PerspectiveCamera`` (vertical field of view 75°)
whose orbit controls always look at the world origin, and it has no command to move that
target. A :class:`~dualkin.viz.scene.viewer.Viewer` therefore looks at a point c by
translating its whole scene root (``/dualkin``) by −c and putting the camera at
``position − c`` (:meth:`Viewer.set_camera`); the orbit then turns about c.

:func:`frame_points` chooses that camera: it looks at the centre of the points' bounding
box from a direction above the ground (``elevation`` radians), at the nearest distance at
which every point projects inside ``fill`` of the half-width and half-height of a picture
of the given aspect ratio. :func:`grid_half_size` sizes a ground grid so that its far
edge stays in the picture.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CENTRING", "FIELD_OF_VIEW", "Camera", "frame_points", "grid_half_size", "project"]

#: meshcat 0.3.2's vertical field of view (radians)
FIELD_OF_VIEW = np.deg2rad(75.0)
#: :func:`frame_points` centres the projections to this fraction of the half-picture
CENTRING = 5e-3
#: no point nearer the camera than this fraction of the points' bounding-box diagonal: a
#: camera among the links would show a distorted close-up (and a tiny move of it would
#: change the picture a lot)
NEAREST = 0.2


@dataclass(frozen=True)
class Camera:
    """A camera at world ``position`` looking at world ``target`` (z up)."""

    position: np.ndarray
    target: np.ndarray

    def __post_init__(self):
        for name in ("position", "target"):
            p = np.asarray(getattr(self, name), dtype=float)
            if p.shape != (3,) or not np.all(np.isfinite(p)):
                raise ValueError(f"camera {name} must be 3 finite numbers, got {p.tolist()}")
            object.__setattr__(self, name, p)
        if np.linalg.norm(self.position - self.target) < 1e-9:
            raise ValueError(f"camera position and target must differ, both are "
                             f"{self.position.tolist()}")


def _basis(view_direction: np.ndarray):
    """(forward, right, up) of a camera looking along ``view_direction`` with z up."""
    f = view_direction / np.linalg.norm(view_direction)
    r = np.cross(f, [0.0, 0.0, 1.0])
    if np.linalg.norm(r) < 1e-9:                 # looking straight down or up
        r = np.array([1.0, 0.0, 0.0])
    r = r / np.linalg.norm(r)
    return f, r, np.cross(r, f)


def project(camera: Camera, points, aspect: float) -> tuple[np.ndarray, np.ndarray]:
    """Normalised picture coordinates of ``points`` (..., 3): ``(xy (..., 2), depth (...))``;
    x to the right and y up, ±1 at the picture's edges; depth > 0 in front of the camera."""
    f, r, u = _basis(camera.target - camera.position)
    rel = np.asarray(points, dtype=float) - camera.position
    depth = rel @ f
    t = np.tan(FIELD_OF_VIEW / 2)
    safe = np.where(depth > 1e-12, depth, 1e-12)
    xy = np.stack([(rel @ r) / (safe * t * aspect), (rel @ u) / (safe * t)], axis=-1)
    return xy, depth


def frame_points(points, *, aspect: float = 4 / 3, azimuth: float = np.deg2rad(35.0),
                 elevation: float = np.deg2rad(22.0), fill: float = 0.9) -> Camera:
    """The camera that frames ``points`` (N, 3), or the frames of an animation (K, N, 3): it
    looks from ``azimuth`` (about z, from +x) and ``elevation`` (above the horizontal) at
    the centre of their bounding box, moved across the view until the projections are
    centred in the picture (for K frames: the range of the K frames' own centres is), from
    the nearest distance where every point is within ``fill`` of the picture's half-width
    and half-height (``aspect`` = width / height) and none is nearer than :data:`NEAREST`
    of the box's diagonal.

    Raises ``ValueError`` for no points or non-finite ones, ``aspect`` ≤ 0, ``fill`` outside
    (0, 1] or ``elevation`` outside (0, π/2).
    """
    frames = np.asarray(points, dtype=float)
    frames = frames.reshape(-1, frames.shape[-2] if frames.ndim >= 2 else 1, 3)
    P = frames.reshape(-1, 3)
    if len(P) == 0 or not np.all(np.isfinite(P)):
        raise ValueError(f"frame_points needs finite points (N, 3), got {len(P)} points "
                         f"with {int(np.sum(~np.isfinite(P)))} non-finite coordinates")
    if not aspect > 0:
        raise ValueError(f"aspect (width / height) must be > 0, got {aspect}")
    if not 0 < fill <= 1:
        raise ValueError(f"fill must be in (0, 1], got {fill}")
    if not 0 < elevation < np.pi / 2:
        raise ValueError(f"elevation must be in (0, π/2) radians, got {elevation}")
    lo, hi = P.min(axis=0), P.max(axis=0)
    target = 0.5 * (lo + hi)
    back = np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth),
                     np.sin(elevation)])                 # from the target to the camera
    size = max(float(np.linalg.norm(hi - lo)), 1e-3)
    _, right, up = _basis(-back)
    t = np.tan(FIELD_OF_VIEW / 2)
    for _ in range(40):
        distance = _nearest_distance(P, target, back, aspect, fill, size)
        # perspective puts the box centre off the picture's centre: slide the camera and its
        # target across the view until the points' projections are centred (half steps: the
        # nearest distance changes with the slide, and full steps oscillate)
        xy, _ = project(Camera(target + distance * back, target), frames, aspect)
        centres = 0.5 * (xy.min(axis=1) + xy.max(axis=1))     # (K, 2): each frame's centre
        mid = 0.5 * (centres.min(axis=0) + centres.max(axis=0))
        if np.all(np.abs(mid) <= CENTRING):
            break
        target = target + 0.5 * distance * t * (mid[0] * aspect * right + mid[1] * up)
    else:
        distance = _nearest_distance(P, target, back, aspect, fill, size)
    return Camera(target + distance * back, target)


def _nearest_distance(P, target, back, aspect: float, fill: float, size: float) -> float:
    """The nearest distance along ``back`` from ``target`` at which every point projects
    within ``fill`` of the picture and lies at least ``NEAREST · size`` in front of the
    camera (bisection; the fit is monotone in the distance)."""

    def fits(distance: float) -> bool:
        xy, depth = project(Camera(target + distance * back, target), P, aspect)
        return bool(np.all(depth >= NEAREST * size) and np.all(np.abs(xy) <= fill))

    near, far = 0.0, size
    while not fits(far):
        near, far = far, 2 * far
    for _ in range(50):
        mid = 0.5 * (near + far)
        near, far = (near, mid) if fits(mid) else (mid, far)
    return far


def grid_half_size(camera: Camera, center, aspect: float, largest: float,
                   margin: float = 0.95) -> float:
    """The largest half-size h ≤ ``largest`` of a square ground grid (z = 0) centred at
    ``center`` (x, y) whose far corners and far edges project inside ``margin`` of the
    picture: the grid then ends visibly inside the image instead of at its border."""
    c = np.asarray(center, dtype=float)[:2]
    s = np.linspace(-1.0, 1.0, 9)
    edge = np.concatenate([np.stack([s, np.full_like(s, e)], axis=-1) for e in (-1, 1)]
                          + [np.stack([np.full_like(s, e), s], axis=-1) for e in (-1, 1)])

    def fits(h: float) -> bool:
        pts = np.concatenate([c + h * edge, np.zeros((len(edge), 1))], axis=-1)
        xy, depth = project(camera, pts, aspect)
        far = depth >= np.median(depth)           # the half of the rim away from the camera
        return bool(np.all(np.abs(xy[far]) <= margin) and np.all(depth[far] > 0))

    if fits(largest):
        return float(largest)
    lo, hi = 0.0, float(largest)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    return lo
