"""Propulsion: motor lag, propeller torque and the servos of the tilting mounts (docs/design.md §5).

Thrust of unit i follows its throttle through a first-order motor lag,
Ṫᵢ = (σᵢ·T_max − Tᵢ)/τ_m; propeller torque is Qᵢ = (C_Q·D / C_T)·Tᵢ. The slipstream's load on
the wing behind each propeller is φ-theory's propeller–wing interaction term, proportional to
the thrust vector (:func:`stvtol_dynamics.aerodynamics.wash_forces`).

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
