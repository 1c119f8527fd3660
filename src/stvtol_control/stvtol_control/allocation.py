"""Control allocation and actuator saturation (docs/design.md §8 "Allocation").

δ_L = δ + δ_roll, δ_R = δ − δ_roll; σ_L = σ_T + Δσ_yaw, σ_R = σ_T − Δσ_yaw. Saturation protects
the longitudinal channel first: δ is clipped to ±δ_max and σ_T to [σ_min, σ_max]; the roll and
yaw terms get only the headroom left, |δ_roll| ≤ δ_max − |δ|, |Δσ_yaw| ≤ min(σ_T − σ_min,
σ_max − σ_T). Every command leaving this function is inside the plant's limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_control.kernels.allocation import LimitConstants, allocate_rows
from stvtol_control.rows import as_rows

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ActuatorLimits:
    """δ_max [rad], throttle range [0..1]. The default idle throttle 0.05 keeps the motors
    spinning (as real ESCs do in flight), which also keeps B invertible (no thrust: δ has no
    effect)."""

    max_deflection: float = np.radians(30.0)
    min_throttle: float = 0.05
    max_throttle: float = 1.0

    def __post_init__(self) -> None:
        if not (0.0 < self.max_deflection < np.pi / 2):
            raise ValueError(f"max_deflection {self.max_deflection} rad must be in (0, π/2)")
        if not (0.0 <= self.min_throttle < self.max_throttle <= 1.0):
            raise ValueError(f"throttle range [{self.min_throttle}, {self.max_throttle}] must "
                             "satisfy 0 ≤ min < max ≤ 1")

    @property
    def constants(self) -> LimitConstants:
        """The kernels' parameters."""
        return LimitConstants(float(self.max_deflection), float(self.min_throttle),
                              float(self.max_throttle))


@dataclass(frozen=True)
class Allocation:
    """The saturated command and what saturation did (for anti-windup and diagnostics)."""

    command: Array  # (..., 4) [δ_L, δ_R, σ_L, σ_R]
    longitudinal: Array  # (..., 2) saturated (δ, σ_T)
    saturated: Array  # (..., 2) bool: δ, σ_T were clipped
    lateral_limited: Array  # (..., 2) bool: δ_roll, Δσ_yaw were clipped


def allocate(longitudinal: ArrayLike, lateral: ArrayLike | None,
             limits: ActuatorLimits) -> Allocation:
    """Allocate (δ, σ_T) and (δ_roll, Δσ_yaw) to the four actuators with saturation
    (:func:`stvtol_control.kernels.allocation.allocate_rows`)."""
    lon = np.asarray(longitudinal, dtype=float)
    lat = np.zeros_like(lon) if lateral is None else np.asarray(lateral, dtype=float)
    shape = np.broadcast_shapes(lon.shape[:-1], lat.shape[:-1])
    command = np.empty(shape + (4,))
    saturated = np.empty(shape + (2,))
    flags = np.empty(shape + (4,))
    allocate_rows(limits.constants, as_rows(lon, shape, 2), as_rows(lat, shape, 2),
                  command.reshape(-1, 4), saturated.reshape(-1, 2), flags.reshape(-1, 4))
    cut = flags != 0.0
    return Allocation(command, saturated, cut[..., :2], cut[..., 2:])


def longitudinal_of(command: ArrayLike) -> Array:
    """(δ, σ_T) = the common parts of a command [δ_L, δ_R, σ_L, σ_R]."""
    c = np.asarray(command, dtype=float)
    return np.stack([0.5 * (c[..., 0] + c[..., 1]), 0.5 * (c[..., 2] + c[..., 3])], axis=-1)
