"""FAWG flow model: the wind at a point in front of the wall (docs/design.md §6 (3)).

Every fan i (centre (x_w, y_i, z_i), outlet speed U_i ≥ 0) issues a round turbulent jet along
−x. At distance d = x_w − x ≥ 0 in front of the wall the jet has a Gaussian velocity profile
of width b(d) = b₀ + k·d (linear spread, rate k) and conserves its momentum flux, so its
centreline speed is U_i·b₀/b(d) (≈ U_i near the outlet, ∝ 1/d far away — the classical
round-jet decay). Jets add momentum flux, not velocity:

    ‖v‖² = Σ_i U_i² (b₀/b)² exp(−2 r_i²/b²),   r_i² = (y − y_i)² + (z − z_i)²,
    v = (−‖v‖, 0, 0) in NED (along −x; entrainment cross-flow neglected).

Assumptions and constants:
* b₀ = p·√(2/π) (p = fan pitch): one jet carries the momentum flux of a uniform outlet over
  its p × p cell (π b₀²/2 = p²), so deep inside a uniformly driven array ‖v‖ equals the
  outlet speed (ripple ≈ ±4 % at the outlet plane, vanishing downstream).
* k = 0.11 default: the measured round-jet half-velocity spread dr½/dx ≈ 0.094 (Pope,
  *Turbulent Flows*, §5.1) divided by √ln 2 for the 1/e width b.
* A wall turned by ``geometry.azimuth_deg`` (crosswind studies) is handled by evaluating the
  point in the wall frame and rotating the wind back (:class:`FanArrayGeometry`).
* Outside the jet (r_i > 3b for every fan, where the Gaussian is < 2·10⁻⁸) and behind the
  wall (d < 0) the air is calm: exactly 0.

The formula is the compiled kernel :func:`stvtol_wind.kernels.fawg.jet_wind_row`; one point
(the node, every tick) and a batch of points both go through its rows kernel.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_wind.checks import positive
from stvtol_wind.fawg_geometry import FanArrayGeometry
from stvtol_wind.kernels.fawg import CUTOFF_WIDTHS, JetConstants, jet_wind_rows

__all__ = ["CUTOFF_WIDTHS", "DEFAULT_SPREAD_RATE", "FanJetFlow"]

DEFAULT_SPREAD_RATE = 0.11


@dataclass(frozen=True)
class FanJetFlow:
    """Superposed Gaussian fan jets of a :class:`FanArrayGeometry`; ``spread_rate`` k > 0.

    The fan centres, b₀ and the kernel's constants depend on the (frozen) geometry only:
    computed once (``cached_property``), not on every :meth:`wind_at` (the node calls it at
    200 Hz).
    """

    geometry: FanArrayGeometry
    spread_rate: float = DEFAULT_SPREAD_RATE

    def __post_init__(self) -> None:
        positive("spread_rate", self.spread_rate)

    @cached_property
    def outlet_width(self) -> float:
        """b₀ = p·√(2/π) [m]."""
        return self.geometry.fan_pitch * np.sqrt(2.0 / np.pi)

    @cached_property
    def fan_centers(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Fan centres (y_i, z_i) [m] in the wall frame, each flat (R·C,) in row-major order."""
        centers = self.geometry.fan_centers_ned().reshape(-1, 3)
        return centers[:, 1].copy(), centers[:, 2].copy()

    def jet_width(self, distance: ArrayLike) -> NDArray[np.float64]:
        """b(d) = b₀ + k·d [m] for d ≥ 0."""
        return self.outlet_width + self.spread_rate * np.maximum(np.asarray(distance, float), 0.0)

    @cached_property
    def constants(self) -> JetConstants:
        """The flow kernel's constants (wall x, b₀, k, the wall azimuth's cos and sin)."""
        azimuth = np.radians(self.geometry.azimuth_deg)
        return JetConstants(
            wall_x=self.geometry.wall_x, outlet_width=float(self.outlet_width),
            spread_rate=float(self.spread_rate), rotated=int(self.geometry.azimuth_deg != 0.0),
            cos_azimuth=float(np.cos(azimuth)), sin_azimuth=float(np.sin(azimuth)))

    def wind_at(self, positions_ned: ArrayLike, outlet_speeds: ArrayLike) -> NDArray[np.float64]:
        """Wind velocity (NED, [m/s]) at ``positions_ned`` (batch + (3,)) for per-fan outlet
        speeds (batch + (R, C), broadcastable), shape batch + (3,)."""
        positions = np.asarray(positions_ned, dtype=float)
        batch_shape = positions.shape[:-1]
        grid_shape = batch_shape + (self.geometry.rows, self.geometry.cols)
        speeds = np.asarray(outlet_speeds, dtype=float)
        if speeds.shape != grid_shape:
            speeds = np.broadcast_to(speeds, grid_shape)
        rows = int(np.prod(batch_shape, dtype=np.int64))
        wind = np.empty((rows, 3))
        center_y, center_z = self.fan_centers
        jet_wind_rows(self.constants, center_y, center_z,
                      np.ascontiguousarray(positions.reshape(rows, 3)),
                      np.ascontiguousarray(speeds.reshape(rows, -1)), wind)
        return wind.reshape(batch_shape + (3,))
