"""Align streams by header stamp (integer ns) onto a target timeline.

Lockstep streams share stamps exactly (docs/design.md §4), so a sample-and-hold with
``max_age_ns=0`` is an exact join; real-time streams use a small positive age; slow streams
such as the setpoint are held without limit.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def hold_align(
    target_ns: NDArray[np.int64],
    source_ns: NDArray[np.int64],
    values: NDArray[np.float64],
    max_age_ns: int | None = None,
) -> NDArray[np.float64]:
    """``values`` (leading axis = source samples, stamps sorted) at each target stamp.

    Takes the latest source sample stamped at or before the target stamp; NaN where there is
    none, or where it is older than ``max_age_ns`` (None = hold forever).
    """
    values = np.asarray(values, dtype=float)
    out = np.full((target_ns.shape[0],) + values.shape[1:], np.nan)
    if source_ns.shape[0] == 0:
        return out
    index = np.searchsorted(source_ns, target_ns, side="right") - 1
    valid = index >= 0
    if max_age_ns is not None:
        age = target_ns - source_ns[np.clip(index, 0, None)]
        valid &= age <= max_age_ns
    out[valid] = values[index[valid]]
    return out
