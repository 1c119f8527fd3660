"""Propulsion kernels: motor lag and the servos of the tilting mounts (docs/design.md §5).

Thrust of unit i follows its throttle through a first-order motor lag,
Ṫᵢ = (σᵢ·T_max − Tᵢ)/τ_m; propeller torque is Qᵢ = (C_Q·D / C_T)·Tᵢ (``torque_per_thrust``).
The slipstream's load on the wing behind each propeller is φ-theory's propeller–wing
interaction term, proportional to the thrust vector
(:func:`stvtol_dynamics.kernels.aerodynamics.wash_forces`).
"""

from __future__ import annotations

from stvtol_common.compiled import kernel
from stvtol_dynamics.kernels.constants import Array, VehicleConstants
from stvtol_dynamics.kernels.limits import clip


@kernel
def motor_thrust_rate(c: VehicleConstants, thrust: float, throttle: float) -> float:
    """Ṫ [N/s] of the motor lag towards σ·T_max (σ clipped to [0, 1], NaN passes)."""
    target = clip(throttle, 0.0, 1.0) * c.max_thrust_per_unit
    return (target - thrust) / c.motor_time_constant


@kernel
def servo_rate(c: VehicleConstants, deflection: float, command: float) -> float:
    """δ̇ [rad/s] of a servo: first-order lag to the angle-limited command, rate-limited.

    δ̇ = clip((clip(δ_cmd, ±δ_max) − δ)/τ_s, ±δ̇_max).
    """
    limit, rate_limit = c.servo_max_deflection, c.servo_max_rate
    target = clip(command, -limit, limit)
    rate = (target - deflection) / c.servo_time_constant
    return clip(rate, -rate_limit, rate_limit)


@kernel
def actuator_derivative_row(
    c: VehicleConstants,
    thrust_left: float,
    thrust_right: float,
    deflection_left: float,
    deflection_right: float,
    command: Array,
    out: Array,
    start: int,
) -> None:
    """Write [Ṫ_L, Ṫ_R, δ̇_L, δ̇_R] into ``out[start:start + 4]`` for the command
    [δ_L, δ_R, σ_L, σ_R] (1-D float64)."""
    out[start] = motor_thrust_rate(c, thrust_left, command[2])
    out[start + 1] = motor_thrust_rate(c, thrust_right, command[3])
    out[start + 2] = servo_rate(c, deflection_left, command[0])
    out[start + 3] = servo_rate(c, deflection_right, command[1])
