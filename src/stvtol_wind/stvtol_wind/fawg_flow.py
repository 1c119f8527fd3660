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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_wind.checks import positive
from stvtol_wind.fawg_geometry import FanArrayGeometry

#: Jets are cut off beyond this many widths b (calm outside).
CUTOFF_WIDTHS = 3.0
DEFAULT_SPREAD_RATE = 0.11


@dataclass(frozen=True)
class FanJetFlow:
    """Superposed Gaussian fan jets of a :class:`FanArrayGeometry`; ``spread_rate`` k > 0.

    The fan centres and b₀ depend on the (frozen) geometry only: computed once
    (``cached_property``), not on every :meth:`wind_at` — the node calls it at 200 Hz, for one
    point, whose distance, width and magnitude are then Python floats (the same operations as
    the batch path, tested equal).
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

    def wind_at(self, positions_ned: ArrayLike, outlet_speeds: ArrayLike) -> NDArray[np.float64]:
        """Wind velocity (NED, [m/s]) at ``positions_ned`` (batch + (3,)) for per-fan outlet
        speeds (batch + (R, C), broadcastable), shape batch + (3,)."""
        positions = self.geometry.to_wall_frame(np.asarray(positions_ned, dtype=float))
        batch_shape = positions.shape[:-1]
        grid_shape = batch_shape + (self.geometry.rows, self.geometry.cols)
        speeds = np.asarray(outlet_speeds, dtype=float)
        if speeds.shape != grid_shape:
            speeds = np.broadcast_to(speeds, grid_shape)
        speeds = speeds.reshape(batch_shape + (-1,))
        center_y, center_z = self.fan_centers
        if not batch_shape:  # one point (the node, every tick): its scalars on floats
            # The same rounding as before this shortcut: numpy squares an array as x·x (the
            # widths), a scalar ** 2 (the width ratio) goes through pow().
            x, y, z = positions.tolist()
            distance = self.geometry.wall_x - x
            width = float(self.outlet_width + self.spread_rate * max(distance, 0.0))
            cutoff, ratio = CUTOFF_WIDTHS * width, float(self.outlet_width / width)
            dy, dz = y - center_y, z - center_z
            r2 = dy * dy + dz * dz
            weight = np.where(r2 <= cutoff * cutoff, np.exp(-2.0 * r2 / (width * width)), 0.0)
            momentum = np.sum(speeds**2 * weight) * ratio**2
            magnitude = math.sqrt(momentum) if distance >= 0.0 else 0.0
            return self.geometry.from_wall_frame(np.array([-magnitude, 0.0, 0.0]))
        distance = self.geometry.wall_x - positions[..., 0]
        width = self.jet_width(distance)[..., None]
        dy = positions[..., 1, None] - center_y
        dz = positions[..., 2, None] - center_z
        r2 = dy * dy + dz * dz
        weight = np.where(r2 <= (CUTOFF_WIDTHS * width) ** 2, np.exp(-2.0 * r2 / width**2), 0.0)
        momentum = np.sum(speeds**2 * weight, axis=-1) * (self.outlet_width / width[..., 0]) ** 2
        magnitude = np.where(distance >= 0.0, np.sqrt(momentum), 0.0)
        wind = np.zeros(batch_shape + (3,))
        wind[..., 0] = -magnitude
        return self.geometry.from_wall_frame(wind)
