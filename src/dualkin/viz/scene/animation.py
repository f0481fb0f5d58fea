"""meshcat animations from batched 4x4 placements.

meshcat 0.3.2 (``meshcat/animation.py``): an ``Animation`` holds one ``AnimationClip`` per
node path, each with ``position`` (vector3) and ``quaternion`` (x, y, z, w) tracks keyed by
frame number and played at ``fps``; ``Visualizer.set_animation`` sends all clips as one
command that the viewer stores on the scene root (a later one replaces it). The viewer's
``Animator`` binds each clip to the node's three.js group, so a node must be *rigidly*
animated: the tracks carry no scale. A mesh scale stays in the node's static transform, which
is therefore set to frame 0 (scale included) before the animation.

:func:`build_animation` builds the clips directly from (T, 4, 4) arrays (quaternions in
numpy, sign-continuous over time) instead of calling ``at_frame`` per node and frame.
"""

from __future__ import annotations

import numpy as np

from .geometry import _continuous, quaternions_xyzw_from_matrices

__all__ = ["build_animation", "rigid_part"]


def rigid_part(T) -> np.ndarray:
    """The rotation-translation part of (..., 4, 4) matrices whose 3x3 block may carry a
    positive scale on the right (R · diag(s)): columns renormalised."""
    T = np.array(T, dtype=float)
    T[..., :3, :3] /= np.linalg.norm(T[..., :3, :3], axis=-2, keepdims=True)
    return T


def build_animation(vis, tracks: dict[str, np.ndarray], fps: float = 30.0):
    """A ``meshcat.animation.Animation`` moving each node ``vis[path]`` through the
    placements ``tracks[path]`` (T, 4, 4), one key frame per row (frame k at time k/fps).

    All tracks must have the same T. Returns the Animation (send it with
    ``vis.set_animation``).
    """
    from meshcat.animation import Animation, AnimationClip, AnimationTrack

    if fps <= 0:
        raise ValueError("fps must be positive")
    anim = Animation(default_framerate=fps)
    n = None
    for path, T in tracks.items():
        T = rigid_part(T)
        if T.ndim != 3 or T.shape[1:] != (4, 4):
            raise ValueError(f"track {path!r} must be (T, 4, 4), got {T.shape}")
        if n is None:
            n = len(T)
        elif len(T) != n:
            raise ValueError(f"track {path!r} has {len(T)} frames, others {n}")
        frames = list(range(len(T)))
        q = _continuous(quaternions_xyzw_from_matrices(T))
        clip = AnimationClip(fps=fps)
        clip.tracks["position"] = AnimationTrack("position", "vector3", list(frames),
                                                 T[:, :3, 3].tolist())
        clip.tracks["quaternion"] = AnimationTrack("quaternion", "quaternion", list(frames),
                                                   q.tolist())
        anim.clips[vis[path].path] = clip
    return anim
