"""The kernels' argument arrays: float64 (or bool) C-contiguous and writable, the one type each
kernel is compiled and cached for (a strided or read-only array would make Numba compile a
second specialisation at run time)."""

from __future__ import annotations

from collections.abc import Callable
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


def specialisation(dispatcher: Any, arguments: tuple) -> Callable[..., Any] | None:
    """The compiled function the Numba kernel ``dispatcher`` runs for ``arguments``: the
    overload of exactly their types, or None (none compiled for them yet, or no JIT).

    Calling it is what the dispatcher does after matching the argument types, minus the
    matching, which for the NamedTuple constants is done in Python, field by field, on every
    call (several µs, more than a one-row kernel runs). A caller keeps it only while it passes
    the very same argument objects (its own C arrays, its constants), whose types cannot
    change, and looks it up again when one is replaced."""
    try:
        signature = tuple(dispatcher.typeof_pyval(argument) for argument in arguments)
        overload = dispatcher.overloads.get(signature)
    except (AttributeError, TypeError, ValueError):
        return None
    return None if overload is None else overload.entry_point
