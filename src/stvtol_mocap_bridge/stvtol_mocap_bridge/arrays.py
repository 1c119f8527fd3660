"""The kernels' argument arrays: float64 (or bool) C-contiguous and writable, the one type each
kernel is compiled and cached for (a strided or read-only array would make Numba compile a
second specialisation at run time)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray


def kernel_array(values: ArrayLike, shape: tuple[int, ...], dtype: Any = np.float64) -> NDArray:
    """``values`` as a C-contiguous writable array of ``shape`` (broadcast, copied only when
    needed; a (n,) input of a (1, n) shape is reshaped, not copied)."""
    array = np.asarray(values, dtype=dtype)
    if array.shape != shape:
        if shape[0] == 1 and array.shape == shape[1:]:
            array = array.reshape(shape)
        else:
            array = np.broadcast_to(array, shape)
    if array.flags.c_contiguous and array.flags.writeable:
        return array
    return np.array(array, dtype=dtype, order="C")
