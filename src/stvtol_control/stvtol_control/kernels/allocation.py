"""Control allocation with longitudinal priority (docs/design.md §8 "Allocation").

δ_L = δ + δ_roll, δ_R = δ − δ_roll; σ_L = σ_T + Δσ_yaw, σ_R = σ_T − Δσ_yaw. δ is clipped to
±δ_max and σ_T to [σ_min, σ_max]; the roll and yaw terms get only the headroom left,
|δ_roll| ≤ δ_max − |δ|, |Δσ_yaw| ≤ min(σ_T − σ_min, σ_max − σ_T); the four channels are
clipped once more (rounding can leave 1 ulp outside the limits).
"""

from __future__ import annotations

from typing import NamedTuple

from stvtol_common.compiled import kernel
from stvtol_control.kernels.scalar import clip, minimum
from stvtol_control.rows import Array


class LimitConstants(NamedTuple):
    """δ_max [rad], σ_min, σ_max [throttle 0..1]."""

    max_deflection: float
    min_throttle: float
    max_throttle: float


@kernel
def allocate_row(c: LimitConstants, longitudinal: Array, lateral: Array, command: Array,
                 saturated: Array, flags: Array) -> None:
    """One row: (δ, σ_T), (δ_roll, Δσ_yaw) → ``command`` = [δ_L, δ_R, σ_L, σ_R],
    ``saturated`` = the clipped (δ, σ_T), ``flags`` = [δ clipped, σ_T clipped, δ_roll cut,
    Δσ_yaw cut] (1.0/0.0). Units: rad and throttle [0..1]."""
    deflection = clip(longitudinal[0], -c.max_deflection, c.max_deflection)
    throttle = clip(longitudinal[1], c.min_throttle, c.max_throttle)
    roll_room = c.max_deflection - abs(deflection)
    yaw_room = minimum(throttle - c.min_throttle, c.max_throttle - throttle)
    roll = clip(lateral[0], -roll_room, roll_room)
    yaw = clip(lateral[1], -yaw_room, yaw_room)
    command[0] = clip(deflection + roll, -c.max_deflection, c.max_deflection)
    command[1] = clip(deflection - roll, -c.max_deflection, c.max_deflection)
    command[2] = clip(throttle + yaw, c.min_throttle, c.max_throttle)
    command[3] = clip(throttle - yaw, c.min_throttle, c.max_throttle)
    saturated[0] = deflection
    saturated[1] = throttle
    flags[0] = 1.0 if deflection != longitudinal[0] else 0.0
    flags[1] = 1.0 if throttle != longitudinal[1] else 0.0
    flags[2] = 1.0 if roll != lateral[0] else 0.0
    flags[3] = 1.0 if yaw != lateral[1] else 0.0


@kernel
def allocate_rows(c: LimitConstants, longitudinal: Array, lateral: Array, command: Array,
                  saturated: Array, flags: Array) -> None:
    """:func:`allocate_row` for each row of (B, 2) inputs into (B, 4), (B, 2), (B, 4)."""
    for b in range(longitudinal.shape[0]):
        allocate_row(c, longitudinal[b], lateral[b], command[b], saturated[b], flags[b])
