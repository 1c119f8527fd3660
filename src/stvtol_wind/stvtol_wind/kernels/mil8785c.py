"""MIL-F-8785C low-altitude Dryden intensities and scale lengths (docs/design.md §6).

With h the altitude above ground [ft] clamped to [10, 1000] ft and W₂₀ the wind speed at
20 ft: σ_w = 0.1·W₂₀, σ_u = σ_v = σ_w/(0.177 + 0.000823 h)^0.4, L_w = h,
L_u = L_v = h/(0.177 + 0.000823 h)^1.2 [ft] (MIL-F-8785C §3.7.3.3; MIL-HDBK-1797 p. 678).
SI in and out: h_ft = h_m/0.3048, L_m = 0.3048·L_ft.
"""

from __future__ import annotations

import numpy as np

from stvtol_common.compiled import kernel

FEET_TO_METRES = 0.3048
#: Valid altitude range of the low-altitude model [ft] (the input is clamped to it).
MIN_ALTITUDE_FT = 10.0
MAX_ALTITUDE_FT = 1000.0


@kernel
def low_altitude_scales_row(
    altitude_m: float, wind_speed_20ft: float
) -> tuple[float, float, float, float, float]:
    """(σ_uv [m/s], σ_w [m/s], L_uv [m], L_w [m], altitude used [m]) at h [m] for W₂₀ [m/s].

    The clamp keeps NaN (as ``np.clip``); the callers refuse NaN altitudes beforehand."""
    h_ft = altitude_m / FEET_TO_METRES
    if h_ft < MIN_ALTITUDE_FT:
        h_ft = MIN_ALTITUDE_FT
    elif h_ft > MAX_ALTITUDE_FT:
        h_ft = MAX_ALTITUDE_FT
    base = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * wind_speed_20ft
    sigma_uv = sigma_w / base**0.4
    length_w = h_ft * FEET_TO_METRES
    length_uv = h_ft / base**1.2 * FEET_TO_METRES
    return sigma_uv, sigma_w, length_uv, length_w, h_ft * FEET_TO_METRES


@kernel
def low_altitude_scales_rows(
    altitude_m: np.ndarray, wind_speed_20ft: np.ndarray, out: np.ndarray
) -> None:
    """:func:`low_altitude_scales_row` for each b of (B,) inputs; ``out`` (B, 5) holds
    (σ_uv, σ_w, L_uv, L_w, altitude used)."""
    for b in range(altitude_m.shape[0]):
        s_uv, s_w, l_uv, l_w, used = low_altitude_scales_row(altitude_m[b], wind_speed_20ft[b])
        out[b, 0] = s_uv
        out[b, 1] = s_w
        out[b, 2] = l_uv
        out[b, 3] = l_w
        out[b, 4] = used


def warm() -> None:
    """Compile for (B,) float64 inputs."""
    low_altitude_scales_rows(np.ones(1), np.ones(1), np.empty((1, 5)))
