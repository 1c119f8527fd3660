"""Index layout of commands, disturbances and model states (shared by all models).

Command vector (the order of ``/stvtol/actuators/command`` joint names, docs/design.md §3):
``[left_servo (rad), right_servo (rad), left_motor (throttle 0..1), right_motor (throttle 0..1)]``.

Lumped disturbance vector: ``[d_u (m/s²), d_w (m/s²), d_q (rad/s²)]`` — added to u̇ = ẍ, ẇ = z̈
(NED) and to the body pitch acceleration q̇.

Every model state ends with the four actuator states ``[T_L, T_R, δ_L, δ_R]`` (thrust [N],
deflection [rad]).
"""

from __future__ import annotations

JOINT_NAMES = ("left_servo", "right_servo", "left_motor", "right_motor")
LEFT_SERVO, RIGHT_SERVO, LEFT_MOTOR, RIGHT_MOTOR = range(4)
COMMAND_SIZE = 4

D_U, D_W, D_Q = range(3)
DISTURBANCE_SIZE = 3

ACTUATOR_SIZE = 4
#: Offsets of [T_L, T_R, δ_L, δ_R] counted from the start of the actuator block.
THRUST_L, THRUST_R, DEFLECTION_L, DEFLECTION_R = range(4)

# 3-DOF longitudinal state: [x, z, u, w, θ, q, T_L, T_R, δ_L, δ_R]
LON_X, LON_Z, LON_U, LON_W, LON_PITCH, LON_PITCH_RATE = range(6)
LON_RIGID_SIZE = 6
LON_SIZE = LON_RIGID_SIZE + ACTUATOR_SIZE

# 6-DOF state: [p_N, p_E, p_D, v_N, v_E, v_D, q_x, q_y, q_z, q_w, p, q, r, T_L, T_R, δ_L, δ_R]
SIX_POSITION = slice(0, 3)
SIX_VELOCITY = slice(3, 6)
SIX_QUATERNION = slice(6, 10)
SIX_RATES = slice(10, 13)
SIX_RIGID_SIZE = 13
SIX_SIZE = SIX_RIGID_SIZE + ACTUATOR_SIZE
