"""Layer 2: every parameterization of a pose as one protocol (paper §5–§7, §9).

Work in progress: the protocol is fixed first so that the tangent-operator layer can be
written against it.
"""

from .protocol import Parameterization

__all__ = ["Parameterization"]
