"""The nominal longitudinal model of observers and controllers (kernels; docs/design.md §5, §7).

The 3-DOF equations in still air, with no disturbance and the commanded inputs taken as
achieved (no motor or servo lag): virtual inputs u = (δ, σ_T), T_L = T_R = σ_T·T_max and
δ_L = δ_R = δ.
"""

from __future__ import annotations

from stvtol_common.compiled import kernel
from stvtol_dynamics.kernels.constants import Array, VehicleConstants
from stvtol_dynamics.kernels.limits import clip
from stvtol_dynamics.kernels.longitudinal import longitudinal_accelerations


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


@kernel
def nominal_accelerations_rows(
    c: VehicleConstants,
    states: Array,
    inputs: Array,
    out: Array,
) -> None:
    """:func:`nominal_accelerations` of each row: ``states`` (B, 6) (x, z, u, w, θ, q),
    ``inputs`` (B, 2) (δ, σ_T), ``out`` (B, 3) (u̇, ẇ, q̇)."""
    for b in range(states.shape[0]):
        x = states[b]
        out[b, 0], out[b, 1], out[b, 2] = nominal_accelerations(
            c, x[2], x[3], x[4], x[5], inputs[b, 0], inputs[b, 1])
