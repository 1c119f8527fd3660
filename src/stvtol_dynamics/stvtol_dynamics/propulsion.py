"""Propulsion: motor lag, propeller torque and slipstream (DESIGN.md §5).

Thrust of unit i follows its throttle through a first-order motor lag,
Ṫᵢ = (σᵢ·T_max − Tᵢ)/τ_m; propeller torque is Qᵢ = (C_Q·D / C_T)·Tᵢ; the slipstream increment
behind the disk is 2vᵢ with the momentum-theory induced velocity
vᵢ = −V/2 + √(V²/4 + Tᵢ/(2ρA)), V ≥ 0 the axial inflow (a reversed inflow, e.g. a descent into
the wake, is clamped to 0: vortex-ring states are outside this model).

Scalars or batches as in :mod:`stvtol_dynamics.aerodynamics`, with the same optional ``xp``
(the math namespace, when the caller has already picked it for all its inputs).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from numpy.typing import NDArray

from stvtol_dynamics.parameters import VehicleParameters
from stvtol_dynamics.xp import namespace

Array = NDArray[np.float64]


def motor_thrust_rate(thrust: Array, throttle: Array, p: VehicleParameters,
                      xp: SimpleNamespace | None = None) -> Array:
    """Ṫ [N/s] of the motor lag towards σ·T_max (σ clipped to [0, 1])."""
    xp = xp or namespace(throttle)
    target = xp.minimum(xp.maximum(throttle, 0.0), 1.0) * p.max_thrust_per_unit
    return (target - thrust) / p.motor_time_constant


def propeller_torque(thrust: Array, p: VehicleParameters) -> Array:
    """Reaction torque magnitude Q = (C_Q D / C_T)·T [N·m]."""
    return p.torque_per_thrust * thrust


def slipstream_increment(thrust: Array, axial_inflow: Array, p: VehicleParameters,
                         xp: SimpleNamespace | None = None) -> Array:
    """Fully developed slipstream speed increment 2vᵢ [m/s] behind one propeller."""
    xp = xp or namespace(thrust, axial_inflow)
    inflow = xp.maximum(axial_inflow, 0.0)
    if p.air_density == 0.0:  # vacuum: no air, no slipstream
        return 0.0 * inflow * thrust
    loading = xp.maximum(thrust, 0.0) / (2.0 * p.air_density * p.propeller_disk_area)
    induced = -0.5 * inflow + xp.sqrt(0.25 * inflow * inflow + loading)
    return 2.0 * induced


def servo_rate(deflection: Array, command: Array, p: VehicleParameters,
               xp: SimpleNamespace | None = None) -> Array:
    """δ̇ [rad/s] of a servo: first-order lag to the angle-limited command, rate-limited.

    δ̇ = clip((clip(δ_cmd, ±δ_max) − δ)/τ_s, ±δ̇_max).
    """
    xp = xp or namespace(deflection, command)
    limit, rate_limit = p.servo_max_deflection, p.servo_max_rate
    target = xp.minimum(xp.maximum(command, -limit), limit)
    rate = (target - deflection) / p.servo_time_constant
    return xp.minimum(xp.maximum(rate, -rate_limit), rate_limit)
