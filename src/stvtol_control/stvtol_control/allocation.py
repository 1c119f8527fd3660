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


@dataclass(frozen=True)
class Allocation:
    """The saturated command and what saturation did (for anti-windup and diagnostics)."""

    command: Array  # (..., 4) [δ_L, δ_R, σ_L, σ_R]
    longitudinal: Array  # (..., 2) saturated (δ, σ_T)
    saturated: Array  # (..., 2) bool: δ, σ_T were clipped
    lateral_limited: Array  # (..., 2) bool: δ_roll, Δσ_yaw were clipped


def allocate(longitudinal: ArrayLike, lateral: ArrayLike | None,
             limits: ActuatorLimits) -> Allocation:
    """Allocate (δ, σ_T) and (δ_roll, Δσ_yaw) to the four actuators with saturation."""
    lon = np.asarray(longitudinal, dtype=float)
    lat = np.zeros_like(lon) if lateral is None else np.asarray(lateral, dtype=float)
    deflection = np.clip(lon[..., 0], -limits.max_deflection, limits.max_deflection)
    throttle = np.clip(lon[..., 1], limits.min_throttle, limits.max_throttle)
    roll_room = limits.max_deflection - np.abs(deflection)
    yaw_room = np.minimum(throttle - limits.min_throttle, limits.max_throttle - throttle)
    roll = np.clip(lat[..., 0], -roll_room, roll_room)
    yaw = np.clip(lat[..., 1], -yaw_room, yaw_room)
    command = np.stack([deflection + roll, deflection - roll, throttle + yaw, throttle - yaw],
                       axis=-1)
    # Rounding can leave 1 ulp outside the limits: clip the final channels too.
    command[..., :2] = np.clip(command[..., :2], -limits.max_deflection, limits.max_deflection)
    command[..., 2:] = np.clip(command[..., 2:], limits.min_throttle, limits.max_throttle)
    return Allocation(
        command,
        np.stack([deflection, throttle], axis=-1),
        np.stack([deflection != lon[..., 0], throttle != lon[..., 1]], axis=-1),
        np.stack([roll != lat[..., 0], yaw != lat[..., 1]], axis=-1),
    )


def longitudinal_of(command: ArrayLike) -> Array:
    """(δ, σ_T) = the common parts of a command [δ_L, δ_R, σ_L, σ_R]."""
    c = np.asarray(command, dtype=float)
    return np.stack([0.5 * (c[..., 0] + c[..., 1]), 0.5 * (c[..., 2] + c[..., 3])], axis=-1)
