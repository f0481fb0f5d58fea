"""The numba helpers of the FK kernel live in :mod:`dualkin._jit` (shared with the core's
fast conversions); re-exported here. Imports numba: load lazily."""

from ..._jit import _FM, SINCOS_LIMIT, fma, prefer_wide_vectors, sincos, sincos_array

__all__ = ["_FM", "SINCOS_LIMIT", "fma", "prefer_wide_vectors", "sincos", "sincos_array"]
