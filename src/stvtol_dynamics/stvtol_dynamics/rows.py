"""Arrays as the rows kernels take them: (N, k) C-contiguous float64, from any leading shape.

One run (1-D arrays) becomes a batch of one — a view, no copy — so a run alone and a batch row
go through the same compiled code (:mod:`stvtol_dynamics.kernels`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

def as_rows(*pairs: tuple[ArrayLike, int]) -> tuple[tuple[int, ...], list[Array]]:
    """(leading shape, arrays) for ``(array, size)`` pairs: each array (..., size) broadcast
    over the common leading shape and flattened to (N, size), C-contiguous, aligned and
    writeable — the one array type the kernels are compiled for (a read-only view such as
    ``np.broadcast_to``'s would compile another specialisation), copied only when it is not
    that already. Raises ValueError on a last axis of the wrong size (the kernels do not
    check)."""
    arrays = []
    one_run = True
    for value, size in pairs:
        array = np.asarray(value, dtype=np.float64)
        if array.shape[-1:] != (size,):
            raise ValueError(f"expected an array (..., {size}), got shape {array.shape}")
        one_run = one_run and array.ndim == 1
        arrays.append(array)
    if one_run:
        return (), [(a if a.flags.carray else a.copy()).reshape(1, -1) for a in arrays]
    lead = np.broadcast_shapes(*(array.shape[:-1] for array in arrays))
    rows = []
    for array in arrays:
        if array.shape[:-1] != lead or not array.flags.carray:
            array = np.array(np.broadcast_to(array, lead + array.shape[-1:]), order="C")
        rows.append(array.reshape(-1, array.shape[-1]))
    return lead, rows


def from_rows(lead: tuple[int, ...], rows: Array) -> Array:
    """(N, k) rows back to the leading shape: (k,) for one run, lead + (k,) else."""
    return rows.reshape(lead + rows.shape[1:])
