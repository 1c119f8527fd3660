"""Nominal actuator lag (docs/design.md §5 actuators): per period Δt with the command held,
x ← c + (x − c)·e^(−Δt/τ), the servo change clipped to ±ω_max·Δt (τ = 0: ideal, decay 0)."""

from __future__ import annotations

from typing import NamedTuple

from stvtol_common.compiled import kernel
from stvtol_control.kernels.scalar import clip
from stvtol_control.rows import Array


class ActuatorConstants(NamedTuple):
    """e^(−Δt/τ_s), e^(−Δt/τ_m) (0 for τ = 0) and the servo step limit ω_max·Δt [rad]."""

    servo_decay: float
    motor_decay: float
    max_step: float


@kernel
def actuator_row(c: ActuatorConstants, command: Array, state: Array) -> None:
    """Advance (δ_a [rad], σ_a) in ``state`` one period toward ``command`` (δ, σ_T)."""
    target = command[0] + (state[0] - command[0]) * c.servo_decay
    state[0] = state[0] + clip(target - state[0], -c.max_step, c.max_step)
    target = command[1] + (state[1] - command[1]) * c.motor_decay
    state[1] = state[1] + (target - state[1])


@kernel
def actuator_rows(c: ActuatorConstants, command: Array, state: Array) -> None:
    """:func:`actuator_row` for each row of (B, 2) arrays."""
    for b in range(command.shape[0]):
        actuator_row(c, command[b], state[b])
