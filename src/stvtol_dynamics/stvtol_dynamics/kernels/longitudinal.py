"""3-DOF longitudinal rigid-body equations of the ST-VTOL (kernels; docs/design.md §5).

Per thrust unit i the body force is Tᵢ(cos δᵢ, −sin δᵢ) applied l_T ahead of the CG, so in NED

    m u̇ = Σ Tᵢ cos(θ + δᵢ) + X_a + m d_u
    m ẇ = −Σ Tᵢ sin(θ + δᵢ) + m g + Z_a + m d_w
    θ̇  = q
    I_yy q̇ = l_T Σ Tᵢ sin δᵢ + M_a + I_yy d_q

which is docs/design.md §5's form with T = ΣTᵢ and δ = mean δᵢ for symmetric inputs. (X_a, Z_a,
M_a) are the φ-theory wing loads (:func:`~stvtol_dynamics.kernels.aerodynamics.longitudinal_loads`,
free stream and propeller wash, Lustosa 2019), the forces rotated from body to NED; the
air-relative velocity is v − v_wind.
"""

from __future__ import annotations

import math

from stvtol_common.compiled import kernel
from stvtol_dynamics.kernels.aerodynamics import longitudinal_dynamic_speed, longitudinal_loads
from stvtol_dynamics.kernels.constants import Array, VehicleConstants
from stvtol_dynamics.kernels.propulsion import actuator_derivative_row


@kernel
def longitudinal_accelerations(
    c: VehicleConstants,
    velocity_x: float,
    velocity_z: float,
    pitch: float,
    pitch_rate: float,
    thrust_left: float,
    thrust_right: float,
    deflection_left: float,
    deflection_right: float,
    wind_x: float,
    wind_z: float,
) -> tuple[float, float, float]:
    """(u̇, ẇ, q̇) [m/s², m/s², rad/s²] of the undisturbed 3-DOF equations (no d terms).

    NED velocity (u, w) [m/s], pitch θ [rad] (0 = nose horizontal), pitch rate q [rad/s],
    thrust Tᵢ [N] and tilt δᵢ [rad] of each unit, NED wind (x, z) [m/s].
    """
    cos_pitch, sin_pitch = math.cos(pitch), math.sin(pitch)
    air_x, air_z = velocity_x - wind_x, velocity_z - wind_z
    axial = cos_pitch * air_x - sin_pitch * air_z  # body u_b
    normal = sin_pitch * air_x + cos_pitch * air_z  # body w_b
    eta = longitudinal_dynamic_speed(c, axial, normal, pitch_rate)
    aero_x, aero_z, aero_moment = longitudinal_loads(
        c, axial, normal, pitch_rate, thrust_left, thrust_right, deflection_left,
        deflection_right, eta,
    )
    thrust_x = thrust_left * math.cos(pitch + deflection_left) + thrust_right * math.cos(
        pitch + deflection_right
    )
    thrust_z = -(
        thrust_left * math.sin(pitch + deflection_left)
        + thrust_right * math.sin(pitch + deflection_right)
    )
    force_x = thrust_x + cos_pitch * aero_x + sin_pitch * aero_z
    force_z = thrust_z - sin_pitch * aero_x + cos_pitch * aero_z
    thrust_moment = c.thrust_arm * (
        thrust_left * math.sin(deflection_left) + thrust_right * math.sin(deflection_right)
    )
    return (
        force_x / c.mass,
        force_z / c.mass + c.gravity,
        (thrust_moment + aero_moment) / c.inertia_yy,
    )


@kernel
def longitudinal_derivative_row(
    c: VehicleConstants,
    state: Array,
    command: Array,
    wind: Array,
    lumped: Array,
    out: Array,
) -> None:
    """ẋ of the 3-DOF state [x, z, u, w, θ, q, T_L, T_R, δ_L, δ_R] into ``out`` (10,).

    ``command`` [δ_L, δ_R, σ_L, σ_R], NED ``wind`` (3,) [m/s], ``lumped`` d = (d_u, d_w, d_q)
    added to u̇, ẇ, q̇ (module docstring); the actuators follow the motor lags and the
    rate-limited servos (:mod:`stvtol_dynamics.kernels.propulsion`).
    """
    thrust_l, thrust_r, defl_l, defl_r = state[6], state[7], state[8], state[9]
    u_dot, w_dot, q_dot = longitudinal_accelerations(
        c, state[2], state[3], state[4], state[5], thrust_l, thrust_r, defl_l, defl_r,
        wind[0], wind[2],
    )
    out[0] = state[2]
    out[1] = state[3]
    out[2] = u_dot + lumped[0]
    out[3] = w_dot + lumped[1]
    out[4] = state[5]
    out[5] = q_dot + lumped[2]
    actuator_derivative_row(c, thrust_l, thrust_r, defl_l, defl_r, command, out, 6)


@kernel
def longitudinal_derivative_rows(
    c: VehicleConstants,
    states: Array,
    commands: Array,
    winds: Array,
    lumpeds: Array,
    out: Array,
) -> None:
    """:func:`longitudinal_derivative_row` for each row b of (B, ·) arrays."""
    for b in range(states.shape[0]):
        longitudinal_derivative_row(c, states[b], commands[b], winds[b], lumpeds[b], out[b])


@kernel
def longitudinal_accelerations_rows(
    c: VehicleConstants,
    inputs: Array,
    out: Array,
) -> None:
    """:func:`longitudinal_accelerations` of each row of ``inputs`` (B, 10) = (u, w, θ, q,
    T_L, T_R, δ_L, δ_R, wind_x, wind_z) into ``out`` (B, 3)."""
    for b in range(inputs.shape[0]):
        row = inputs[b]
        out[b, 0], out[b, 1], out[b, 2] = longitudinal_accelerations(
            c, row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7], row[8], row[9])
