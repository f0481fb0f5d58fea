"""Layer 0: dual numbers, dual vectors and dual tensors (numpy only); paper §2."""

from . import even, functions
from .base import DualBase
from .number import DualNumber
from .tensor import DualTensor
from .vector import DualVector

__all__ = ["DualBase", "DualNumber", "DualVector", "DualTensor", "functions", "even"]
