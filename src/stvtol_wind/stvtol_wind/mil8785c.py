"""MIL-F-8785C low-altitude Dryden turbulence intensities and scale lengths (docs/design.md §6).

The standard's formulas are in feet: with h the altitude above ground [ft] and W₂₀ the wind
speed at 20 ft (6.096 m),

    σ_w = 0.1·W₂₀,   σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4
    L_w = h [ft],    L_u = L_v = h / (0.177 + 0.000823 h)^1.2 [ft]

σ has the unit of W₂₀ (we use m/s throughout). This module takes and returns SI (altitude and
scale lengths in metres) and converts explicitly: h_ft = h_m / 0.3048, L_m = 0.3048·L_ft.
The low-altitude model is defined for h < 1000 ft; the altitude is clamped to
[10 ft, 1000 ft] (below 10 ft L_w = h → 0 makes the vertical filter degenerate; 10 ft is the
floor used by common Dryden implementations, e.g. MATLAB's Dryden block). The formulas are
the compiled kernel :func:`stvtol_wind.kernels.mil8785c.low_altitude_scales_row`, applied here
element by element over any array shape (the Dryden step calls the same kernel).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_wind.checks import array_non_negative
from stvtol_wind.kernels.mil8785c import (
    FEET_TO_METRES,
    MAX_ALTITUDE_FT,
    MIN_ALTITUDE_FT,
    low_altitude_scales_rows,
)

__all__ = ["FEET_TO_METRES", "MAX_ALTITUDE_FT", "MIN_ALTITUDE_FT", "W20_HEIGHT_M",
           "TurbulenceScales", "low_altitude_scales"]

#: Height of the W₂₀ reference wind [m] (20 ft).
W20_HEIGHT_M = 20.0 * FEET_TO_METRES


@dataclass(frozen=True)
class TurbulenceScales:
    """Intensities σ [m/s] and scale lengths L [m] of u, v, w (arrays of the input shape)."""

    sigma_u: NDArray[np.float64]
    sigma_v: NDArray[np.float64]
    sigma_w: NDArray[np.float64]
    length_u: NDArray[np.float64]
    length_v: NDArray[np.float64]
    length_w: NDArray[np.float64]
    altitude_used_m: NDArray[np.float64]

    @property
    def sigmas(self) -> NDArray[np.float64]:
        """(σ_u, σ_v, σ_w) stacked on a new last axis."""
        return np.stack([self.sigma_u, self.sigma_v, self.sigma_w], axis=-1)

    @property
    def lengths(self) -> NDArray[np.float64]:
        """(L_u, L_v, L_w) [m] stacked on a new last axis."""
        return np.stack([self.length_u, self.length_v, self.length_w], axis=-1)


def low_altitude_scales(altitude_m: ArrayLike, wind_speed_20ft: ArrayLike) -> TurbulenceScales:
    """σ_u, σ_v, σ_w [m/s] and L_u, L_v, L_w [m] at altitude h [m] for W₂₀ [m/s] (≥ 0).

    Raises ``ValueError`` for NaN/Inf altitude or a negative or non-finite W₂₀.
    """
    altitude = np.asarray(altitude_m, dtype=float)
    if not np.all(np.isfinite(altitude)):
        raise ValueError(f"altitude = {altitude_m!r} m must be finite")
    w20 = array_non_negative("wind_speed_20ft", wind_speed_20ft)
    shape = np.broadcast_shapes(altitude.shape, w20.shape)
    flat_altitude = np.ascontiguousarray(np.broadcast_to(altitude, shape).reshape(-1))
    flat_w20 = np.ascontiguousarray(np.broadcast_to(w20, shape).reshape(-1))
    out = np.empty((flat_altitude.size, 5))
    low_altitude_scales_rows(flat_altitude, flat_w20, out)
    sigma_uv, sigma_w, length_uv, length_w, used = (out[:, i].reshape(shape) for i in range(5))
    return TurbulenceScales(
        sigma_u=sigma_uv,
        sigma_v=sigma_uv.copy(),
        sigma_w=sigma_w,
        length_u=length_uv,
        length_v=length_uv.copy(),
        length_w=length_w,
        altitude_used_m=used,
    )
