"""Building a meshcat scene from plain numpy: the :class:`~.viewer.Viewer`, robots
(:mod:`.robot`), overlay primitives (:mod:`.overlays`), animation tracks
(:mod:`.animation`), camera framing (:mod:`.camera`), and the geometry helpers behind them
(:mod:`.geometry`: colours, frames, meshes, Plücker lines)."""
