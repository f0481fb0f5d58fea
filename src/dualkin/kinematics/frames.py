"""The two frames of a dual twist (paper §8, docs/design.md conventions).

* ``"spatial"``: **ω** = vect(Ṙ**R**ᵀ) = ω + ε(ρ̇ − ω×ρ) (Eq. 69), Pinocchio's WORLD velocity;
* ``"body"``: **ω**_B = **R**ᵀ**ω** = vect(**R**ᵀṘ) (Corollary 6), Pinocchio's LOCAL velocity.
"""

from __future__ import annotations

__all__ = ["FRAMES", "check_frame"]

#: the accepted frame names
FRAMES = ("spatial", "body")


def check_frame(frame, name: str = "frame") -> str:
    """Return ``frame`` if it is ``"spatial"`` or ``"body"``; else raise naming ``name``."""
    if not isinstance(frame, str) or frame not in FRAMES:
        raise ValueError(f"{name} must be 'spatial' or 'body', got {frame!r}")
    return frame
