"""Fan-array wind generator geometry (docs/design.md §6, paper §4.3).

A wall of ``module_rows × module_cols`` stackable modules, each a grid of
``fans_per_module_rows × fans_per_module_cols`` fans at a uniform centre-to-centre pitch p [m].
The wall is a vertical plane x = x_wall (NED) north of the vehicle, blowing south (−x).
Fan (row, col) indices: row 0 at the bottom, rows upwards; col 0 at the west edge, columns
eastwards (+y). Fan centre:

    y = y_c + (col − (C − 1)/2)·p,    z = z_c − (row − (R − 1)/2)·p     (z down)

with (x_wall, y_c, z_c) = ``wall_center_ned``. Row-major arrays of shape (R, C) follow this
order everywhere (profile duties, fan speeds, ``/fawg/fan_command``).

**Wall azimuth (crosswind studies).** ``azimuth_deg`` = β turns the whole wall about the
vertical axis through the NED origin: positions above are in the *wall frame*, and a NED point
p is seen by the flow model at R_z(−β)p, its wind rotated back by R_z(β). β is the azimuth the
wind comes FROM (clockwise from north, as the Dryden node's ``mean_wind_from_direction``): at
β = 30° the wall stands 30° east of north of the origin and blows toward 210°; a vehicle
hovering at the origin with its belly north then meets the wind 30° off its heading. β = 0 is
the unrotated wall (bit-identical to before).

Assumed defaults (the paper gives none): 4 × 4 modules of 3 × 3 fans, p = 0.10 m (a 1.2 m ×
1.2 m wall), centred 1.5 m north of the origin at 1.0 m height (z = −1.0 m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from stvtol_wind.checks import finite, positive


@dataclass(frozen=True)
class FanArrayGeometry:
    """Module grid, fans per module, fan pitch [m] and wall centre (NED, [m])."""

    module_rows: int = 4
    module_cols: int = 4
    fans_per_module_rows: int = 3
    fans_per_module_cols: int = 3
    fan_pitch: float = 0.10
    wall_center_ned: tuple[float, float, float] = (1.5, 0.0, -1.0)
    azimuth_deg: float = 0.0

    def __post_init__(self) -> None:
        for name in ("module_rows", "module_cols", "fans_per_module_rows", "fans_per_module_cols"):
            value = getattr(self, name)
            if isinstance(value, bool) or int(value) != value or value < 1:
                raise ValueError(f"{name} = {value!r} must be an integer >= 1")
        positive("fan_pitch", self.fan_pitch)
        if len(self.wall_center_ned) != 3:
            raise ValueError(f"wall_center_ned = {self.wall_center_ned!r} must have 3 elements")
        for axis, value in zip("xyz", self.wall_center_ned, strict=True):
            finite(f"wall_center_ned.{axis}", value)
        finite("azimuth_deg", self.azimuth_deg)
        if not -360.0 <= self.azimuth_deg <= 360.0:
            raise ValueError(f"azimuth_deg = {self.azimuth_deg!r} must be in [-360, 360]")

    def to_wall_frame(self, positions_ned: NDArray[np.float64]) -> NDArray[np.float64]:
        """NED positions (..., 3) in the wall frame R_z(−β)p (the input itself when β = 0)."""
        if self.azimuth_deg == 0.0:
            return positions_ned
        c, s = np.cos(np.radians(self.azimuth_deg)), np.sin(np.radians(self.azimuth_deg))
        out = np.array(positions_ned, dtype=float, copy=True)
        out[..., 0] = c * positions_ned[..., 0] + s * positions_ned[..., 1]
        out[..., 1] = -s * positions_ned[..., 0] + c * positions_ned[..., 1]
        return out

    def from_wall_frame(self, vectors: NDArray[np.float64]) -> NDArray[np.float64]:
        """Wall-frame vectors (..., 3) in NED, R_z(β)v (unchanged when β = 0)."""
        if self.azimuth_deg == 0.0:
            return vectors
        c, s = np.cos(np.radians(self.azimuth_deg)), np.sin(np.radians(self.azimuth_deg))
        out = np.array(vectors, dtype=float, copy=True)
        out[..., 0] = c * vectors[..., 0] - s * vectors[..., 1]
        out[..., 1] = s * vectors[..., 0] + c * vectors[..., 1]
        return out

    @property
    def rows(self) -> int:
        """Fan rows R (bottom to top)."""
        return int(self.module_rows * self.fans_per_module_rows)

    @property
    def cols(self) -> int:
        """Fan columns C (west to east)."""
        return int(self.module_cols * self.fans_per_module_cols)

    @property
    def fan_count(self) -> int:
        """R·C."""
        return self.rows * self.cols

    @property
    def wall_x(self) -> float:
        """North coordinate of the wall plane [m]."""
        return float(self.wall_center_ned[0])

    @property
    def height(self) -> float:
        """Height of the fan area R·p [m]."""
        return self.rows * self.fan_pitch

    def fan_centers_ned(self) -> NDArray[np.float64]:
        """Fan centres (R, C, 3) in NED [m]."""
        x_c, y_c, z_c = (float(v) for v in self.wall_center_ned)
        row = np.arange(self.rows)[:, None] * np.ones((1, self.cols))
        col = np.ones((self.rows, 1)) * np.arange(self.cols)[None, :]
        y = y_c + (col - (self.cols - 1) / 2.0) * self.fan_pitch
        z = z_c - (row - (self.rows - 1) / 2.0) * self.fan_pitch
        return np.stack([np.full_like(y, x_c), y, z], axis=-1)

    def row_height_fraction(self) -> NDArray[np.float64]:
        """η_j = (j + ½)/R ∈ (0, 1): normalised height of each fan row's centre (bottom 0)."""
        return (np.arange(self.rows) + 0.5) / self.rows

    def module_index(self) -> NDArray[np.int64]:
        """(R, C) module index of each fan (row-major over modules, bottom-left 0)."""
        row = np.arange(self.rows)[:, None] // self.fans_per_module_rows
        col = np.arange(self.cols)[None, :] // self.fans_per_module_cols
        return (row * self.module_cols + col).astype(np.int64)
