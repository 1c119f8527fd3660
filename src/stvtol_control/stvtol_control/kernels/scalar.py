"""Scalar helpers of the control kernels with NumPy's NaN semantics.

``np.clip``, ``np.minimum`` and ``np.sign`` propagate NaN (a NaN bound gives NaN); Python's
``min``/``max`` do not. The control laws relied on NumPy's behaviour, so the kernels use these.
"""

from __future__ import annotations

import math

from stvtol_common.compiled import kernel


@kernel
def minimum(a: float, b: float) -> float:
    """``np.minimum(a, b)``: the smaller value, NaN if either is NaN."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return a if a <= b else b


@kernel
def clip(value: float, low: float, high: float) -> float:
    """``np.clip(value, low, high)`` = min(max(value, low), high); NaN in any argument → NaN."""
    if math.isnan(value) or math.isnan(low) or math.isnan(high):
        return math.nan
    if value < low:
        return low
    if value > high:
        return high
    return value


@kernel
def sign(value: float) -> float:
    """``np.sign``: −1, 0 or 1, NaN for NaN."""
    if value > 0.0:
        return 1.0
    if value < 0.0:
        return -1.0
    if value == 0.0:
        return 0.0
    return math.nan
