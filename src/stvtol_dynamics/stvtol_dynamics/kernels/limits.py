"""Saturation shared by the kernels."""

from __future__ import annotations

from stvtol_common.compiled import kernel


@kernel
def clip(value: float, low: float, high: float) -> float:
    """``value`` limited to [low, high]; NaN passes through (as ``np.clip`` and as Python's
    ``min(max(value, low), high)``)."""
    if value < low:
        return low
    if value > high:
        return high
    return value
