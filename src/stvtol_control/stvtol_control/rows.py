"""Arrays as the rows kernels take them: fresh, writable, C-contiguous float64 (N, n) with N
the batch (one array type per kernel argument, so each kernel has one specialisation)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]
#: Per-row flags (0/1) the kernels keep: int64, so they are not continuous states.
IntArray = NDArray[np.int64]


def as_rows(value: ArrayLike, shape: tuple[int, ...], width: int) -> Array:
    """``value`` broadcast to ``shape + (width,)`` as a fresh (N, width) float64 array."""
    out = np.empty(shape + (width,))
    out[...] = value
    return out.reshape(math.prod(shape), width)


def as_column(value: ArrayLike, shape: tuple[int, ...]) -> Array:
    """``value`` broadcast to ``shape`` as a fresh (N,) float64 array."""
    out = np.empty(shape)
    out[...] = value
    return out.reshape(math.prod(shape))


def own_state(value: ArrayLike, shape: tuple[int, ...]) -> Array:
    """A state array the kernels update in place: ``value`` itself when it already is a
    writable C-contiguous float64 array of ``shape``, else a fresh copy broadcast to it."""
    if (isinstance(value, np.ndarray) and value.shape == shape and value.dtype == np.float64
            and value.flags.c_contiguous and value.flags.writeable):
        return value
    out = np.empty(shape)
    out[...] = value
    return out
