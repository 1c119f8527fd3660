"""Arrays as the rows kernels take them: (N, k) C-contiguous float64, from any leading shape.

One run (1-D arrays) becomes a batch of one — a view, no copy — so a run alone and a batch row
go through the same compiled code (:mod:`stvtol_dynamics.kernels`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

#: C-contiguous, aligned and writeable: the one array type the kernels are compiled for (a
#: read-only view, e.g. of ``np.broadcast_to``, would be another specialisation to compile).
KERNEL_ARRAY = "CAW"


def as_rows(*pairs: tuple[ArrayLike, int]) -> tuple[tuple[int, ...], list[Array]]:
    """(leading shape, arrays) for ``(array, size)`` pairs: each array (..., size) broadcast
    over the common leading shape and flattened to (N, size). Raises ValueError on a last
    axis of the wrong size (the kernels do not check)."""
    arrays = [np.asarray(array, dtype=np.float64) for array, _ in pairs]
    for array, (_, size) in zip(arrays, pairs, strict=True):
        if array.ndim == 0 or array.shape[-1] != size:
            raise ValueError(f"expected an array (..., {size}), got shape {array.shape}")
    if all(array.ndim == 1 for array in arrays):
        return (), [np.require(array, requirements=KERNEL_ARRAY).reshape(1, -1)
                    for array in arrays]
    lead = np.broadcast_shapes(*(array.shape[:-1] for array in arrays))
    return lead, [np.require(np.broadcast_to(array, lead + array.shape[-1:]),
                             requirements=KERNEL_ARRAY).reshape(-1, array.shape[-1])
                  for array in arrays]


def from_rows(lead: tuple[int, ...], rows: Array) -> Array:
    """(N, k) rows back to the leading shape: (k,) for one run, lead + (k,) else."""
    return rows.reshape(lead + rows.shape[1:])
