"""Roll and yaw hold of the 6-DOF plant (docs/design.md §8 "Lateral"):

    δ_roll = −(ω² e_φ + 2ζω p + k_i ∫e_φ)/b_roll,  Δσ_yaw = −(ω² e_ψ + 2ζω r + k_i ∫e_ψ)/b_yaw
"""

from __future__ import annotations

from typing import NamedTuple

from stvtol_common.compiled import kernel
from stvtol_control.rows import Array


class LateralConstants(NamedTuple):
    """ω [rad/s], ζ, k_i [1/s³], b_roll, b_yaw [1/s² per rad / per throttle]."""

    omega: float
    damping: float
    ki: float
    roll_input_gain: float
    yaw_input_gain: float


@kernel
def lateral_row(c: LateralConstants, angles: Array, rates: Array, dt: float, integrate: int,
                integral: Array, out: Array) -> None:
    """One row: ``out`` = (δ_roll [rad], Δσ_yaw [throttle]) for attitude errors (e_φ, e_ψ)
    [rad] and rates (p, r) [rad/s]; ∫e += e·Δt when ``integrate`` ≠ 0."""
    gains = (c.roll_input_gain, c.yaw_input_gain)
    for k in range(2):
        if integrate != 0:
            integral[k] = integral[k] + angles[k] * dt
        demand = (c.omega**2 * angles[k] + 2.0 * c.damping * c.omega * rates[k]
                  + c.ki * integral[k])
        out[k] = -demand / gains[k]


@kernel
def lateral_rows(c: LateralConstants, angles: Array, rates: Array, dt: float, integrate: int,
                 integral: Array, out: Array) -> None:
    """:func:`lateral_row` for each row of (B, 2) arrays."""
    for b in range(angles.shape[0]):
        lateral_row(c, angles[b], rates[b], dt, integrate, integral[b], out[b])
