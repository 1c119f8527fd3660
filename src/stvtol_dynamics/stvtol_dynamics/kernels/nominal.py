"""The nominal longitudinal model of observers and controllers (kernels; docs/design.md §5, §7).

The 3-DOF equations in still air, with no disturbance and the commanded inputs taken as
achieved (no motor or servo lag): virtual inputs u = (δ, σ_T), T_L = T_R = σ_T·T_max and
δ_L = δ_R = δ.
"""

from __future__ import annotations

from stvtol_common.compiled import kernel
from stvtol_dynamics.kernels.constants import VehicleConstants
from stvtol_dynamics.kernels.longitudinal import longitudinal_accelerations


@kernel
def clip(
    value: float,
    low: float,
    high: float,
) -> float:
    """``value`` limited to [low, high]; NaN passes through (as ``np.clip``)."""
    if value < low:
        return low
    if value > high:
        return high
    return value


@kernel
def nominal_accelerations(
    c: VehicleConstants,
    velocity_x: float,
    velocity_z: float,
    pitch: float,
    pitch_rate: float,
    deflection: float,
    throttle: float,
) -> tuple[float, float, float]:
    """(u̇, ẇ, q̇) [m/s², m/s², rad/s²] of the nominal model for state (u, w, θ, q) and
    inputs (δ [rad], σ_T [0..1]).

    δ is clipped to ±δ_max and σ_T to [0, 1] (NaN passes through), T = σ_T·T_max on both
    units, still air; the position (x, z) does not enter.
    """
    limit = c.servo_max_deflection
    deflection = clip(deflection, -limit, limit)
    thrust = clip(throttle, 0.0, 1.0) * c.max_thrust_per_unit
    return longitudinal_accelerations(c, velocity_x, velocity_z, pitch, pitch_rate, thrust,
                                      thrust, deflection, deflection, 0.0, 0.0)
