"""6-DOF rigid-body equations of the ST-VTOL with quaternion attitude (kernels; design §5).

State ``[p_NED (3), v_NED (3), q_xyzw (4) body FRD → NED, ω_body = (p, q, r) (3),
T_L, T_R, δ_L, δ_R]``. Thrust unit i sits at r_i = (l_T, ∓y_p, 0) (left at −y) and pushes
F_i = T_i(cos δ_i, 0, −sin δ_i); its propeller's reaction torque is ∓Q_i along the thrust axis
(counter-rotating pair: −Q_L along the left axis, +Q_R along the right one, so it cancels for
symmetric inputs). Equations:

    ṗ = v
    m v̇ = R(q)(F_thrust + F_aero) + m g e_z + m (d_u, 0, d_w)
    q̇_xyzw = ½ q ⊗ (ω, 0)
    I ω̇ = Σ r_i × F_i + Σ τ_Q,i + M_aero − ω × Iω + I_yy (0, d_q, 0)

The aerodynamics are φ-theory's full wrench (:mod:`stvtol_dynamics.kernels.aerodynamics`,
Lustosa 2019): the x–z rows through the same kernel as the 3-DOF model with the 6-DOF
η = √(‖v‖² + μ‖Bω‖²), the side force, roll and yaw rows through ``lateral_loads``. For zero
sideslip, p = r = 0 and equal units the lateral rows vanish and η is the longitudinal one, so
for symmetric inputs and no lateral wind the model reduces to the 3-DOF one.
"""

from __future__ import annotations

import math

import numpy as np

from stvtol_common.compiled import kernel
from stvtol_dynamics.kernels.aerodynamics import dynamic_speed, lateral_loads, longitudinal_loads
from stvtol_dynamics.kernels.constants import Array, VehicleConstants
from stvtol_dynamics.kernels.propulsion import actuator_derivative_row
from stvtol_dynamics.kernels.rotation import quaternion_rate_row, rotation_row, to_body


@kernel
def six_dof_derivative_row(
    c: VehicleConstants,
    state: Array,
    command: Array,
    wind: Array,
    lumped: Array,
    out: Array,
) -> None:
    """ẋ of the 6-DOF state (17,) into ``out`` (17,) (module docstring): ``command``
    [δ_L, δ_R, σ_L, σ_R], NED ``wind`` (3,) [m/s], ``lumped`` d = (d_u, d_w, d_q)."""
    rotation = np.empty((3, 3))
    rotation_row(state[6], state[7], state[8], state[9], rotation)
    thrust_l, thrust_r, defl_l, defl_r = state[13], state[14], state[15], state[16]
    roll_rate, pitch_rate, yaw_rate = state[10], state[11], state[12]
    axial, side, normal = to_body(rotation, state[3] - wind[0], state[4] - wind[1],
                                  state[5] - wind[2])
    eta = dynamic_speed(c, axial, side, normal, roll_rate, pitch_rate, yaw_rate)
    aero_x, aero_z, pitch_moment = longitudinal_loads(
        c, axial, normal, pitch_rate, thrust_l, thrust_r, defl_l, defl_r, eta)
    side_force, roll_moment, yaw_moment = lateral_loads(
        c, side, roll_rate, yaw_rate, thrust_l, thrust_r, defl_l, defl_r, eta)

    # Thrust: forces, lever-arm moments and propeller reaction torques, in body axes.
    cos_l, sin_l = math.cos(defl_l), math.sin(defl_l)
    cos_r, sin_r = math.cos(defl_r), math.sin(defl_r)
    force_x = thrust_l * cos_l + thrust_r * cos_r + aero_x
    force_y = side_force
    force_z = aero_z - (thrust_l * sin_l + thrust_r * sin_r)
    arm, lever = c.propeller_lateral_arm, c.thrust_arm
    torque_l, torque_r = c.torque_per_thrust * thrust_l, c.torque_per_thrust * thrust_r
    moment_x = (arm * (thrust_l * sin_l - thrust_r * sin_r)
                - (torque_l * cos_l - torque_r * cos_r) + roll_moment)
    moment_y = lever * (thrust_l * sin_l + thrust_r * sin_r) + pitch_moment
    moment_z = (arm * (thrust_l * cos_l - thrust_r * cos_r)
                + (torque_l * sin_l - torque_r * sin_r) + yaw_moment)

    for i in range(3):
        out[i] = state[3 + i]
    out[3] = (rotation[0, 0] * force_x + rotation[0, 1] * force_y
              + rotation[0, 2] * force_z) / c.mass + lumped[0]
    out[4] = (rotation[1, 0] * force_x + rotation[1, 1] * force_y
              + rotation[1, 2] * force_z) / c.mass
    out[5] = (rotation[2, 0] * force_x + rotation[2, 1] * force_y
              + rotation[2, 2] * force_z) / c.mass + (c.gravity + lumped[1])
    quaternion_rate_row(state[6:10], state[10:13], out, 6)
    # I ω̇ = M − ω × Iω with I = diag(I_xx, I_yy, I_zz).
    h_x, h_y, h_z = c.inertia_xx * roll_rate, c.inertia_yy * pitch_rate, c.inertia_zz * yaw_rate
    out[10] = (moment_x - (pitch_rate * h_z - yaw_rate * h_y)) / c.inertia_xx
    out[11] = (moment_y - (yaw_rate * h_x - roll_rate * h_z)) / c.inertia_yy + lumped[2]
    out[12] = (moment_z - (roll_rate * h_y - pitch_rate * h_x)) / c.inertia_zz
    actuator_derivative_row(c, thrust_l, thrust_r, defl_l, defl_r, command, out, 13)


@kernel
def six_dof_derivative_rows(
    c: VehicleConstants,
    states: Array,
    commands: Array,
    winds: Array,
    lumpeds: Array,
    out: Array,
) -> None:
    """:func:`six_dof_derivative_row` for each row b of (B, ·) arrays."""
    for b in range(states.shape[0]):
        six_dof_derivative_row(c, states[b], commands[b], winds[b], lumpeds[b], out[b])


@kernel
def normalize_quaternion_row(
    state: Array,
) -> None:
    """Renormalise the attitude quaternion state[6:10] in place (after each RK4 substep)."""
    norm = math.sqrt(state[6] * state[6] + state[7] * state[7] + state[8] * state[8]
                     + state[9] * state[9])
    for i in range(6, 10):
        state[i] = state[i] / norm
