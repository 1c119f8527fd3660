"""The plant as one compiled path: model dispatch, RK4 with substeps, ground truth, specific
force and the true lumped disturbance (docs/design.md §4, §5).

``model`` selects the equations: :data:`THREE_DOF` (state [x, z, u, w, θ, q, T_L, T_R, δ_L,
δ_R]) or :data:`SIX_DOF` (state [p (3), v (3), q_xyzw (4), ω (3), T_L, T_R, δ_L, δ_R]).
Every ``*_rows`` kernel loops over the rows of (B, ·) float64 arrays and calls the row kernel,
so a batch row and the same run alone are the same code and equal bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from stvtol_common.compiled import kernel
from stvtol_dynamics.kernels.constants import Array, VehicleConstants
from stvtol_dynamics.kernels.longitudinal import longitudinal_derivative_row
from stvtol_dynamics.kernels.nominal import nominal_accelerations
from stvtol_dynamics.kernels.rotation import rotation_row, to_body
from stvtol_dynamics.kernels.six_dof import normalize_quaternion_row, six_dof_derivative_row

THREE_DOF = 0
SIX_DOF = 1


@kernel
def derivative_row(
    model: int,
    c: VehicleConstants,
    state: Array,
    command: Array,
    wind: Array,
    lumped: Array,
    out: Array,
) -> None:
    """ẋ of ``model``'s equations into ``out``."""
    if model == THREE_DOF:
        longitudinal_derivative_row(c, state, command, wind, lumped, out)
    else:
        six_dof_derivative_row(c, state, command, wind, lumped, out)


@kernel
def derivative_rows(
    model: int,
    c: VehicleConstants,
    states: Array,
    commands: Array,
    winds: Array,
    lumpeds: Array,
    out: Array,
) -> None:
    """:func:`derivative_row` for each row b of (B, ·) arrays."""
    for b in range(states.shape[0]):
        derivative_row(model, c, states[b], commands[b], winds[b], lumpeds[b], out[b])


@kernel
def normalize_rows(
    model: int,
    states: Array,
) -> None:
    """Project each row back onto its manifold in place (6-DOF: unit quaternion)."""
    if model == SIX_DOF:
        for b in range(states.shape[0]):
            normalize_quaternion_row(states[b])


@kernel
def rk4_row(
    model: int,
    c: VehicleConstants,
    state: Array,
    command: Array,
    wind: Array,
    lumped: Array,
    duration: float,
    substeps: int,
    first_rate: Array,
    has_first_rate: bool,
    out: Array,
) -> None:
    """Classical RK4: advance ``state`` by ``duration`` [s] in ``substeps`` steps into ``out``.

    Inputs held over the step (zero-order hold); h = duration/substeps,
    x ← normalize(x + h/6 (k₁ + 2k₂ + 2k₃ + k₄)). ``first_rate``: k₁ of the first substep,
    when ``has_first_rate`` (the caller already evaluated f(state)).
    """
    n = state.shape[0]
    h = duration / substeps
    k1, k2, k3, k4 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    stage = np.empty(n)
    out[:] = state
    for substep in range(substeps):
        if substep == 0 and has_first_rate:
            k1[:] = first_rate
        else:
            derivative_row(model, c, out, command, wind, lumped, k1)
        for i in range(n):
            stage[i] = out[i] + 0.5 * h * k1[i]
        derivative_row(model, c, stage, command, wind, lumped, k2)
        for i in range(n):
            stage[i] = out[i] + 0.5 * h * k2[i]
        derivative_row(model, c, stage, command, wind, lumped, k3)
        for i in range(n):
            stage[i] = out[i] + h * k3[i]
        derivative_row(model, c, stage, command, wind, lumped, k4)
        for i in range(n):
            out[i] = out[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if model == SIX_DOF:
            normalize_quaternion_row(out)


@kernel
def rk4_rows(
    model: int,
    c: VehicleConstants,
    states: Array,
    commands: Array,
    winds: Array,
    lumpeds: Array,
    duration: float,
    substeps: int,
    first_rates: Array,
    has_first_rate: bool,
    out: Array,
) -> None:
    """:func:`rk4_row` for each row b (``first_rates`` (B, n), read when ``has_first_rate``)."""
    for b in range(states.shape[0]):
        rk4_row(model, c, states[b], commands[b], winds[b], lumpeds[b], duration, substeps,
                first_rates[b], has_first_rate, out[b])


@kernel
def longitudinal_state_row(
    model: int,
    state: Array,
    out: Array,
) -> None:
    """(x, z, u, w, θ, q) of the state into ``out`` (6,); 6-DOF: θ = atan2(−n_z, n_x) of the
    nose n = R e_x (the rest read off: x = p_N, z = p_D, u = v_N, w = v_D, q = ω_y)."""
    if model == THREE_DOF:
        for i in range(6):
            out[i] = state[i]
        return
    x, y, z, w = state[6], state[7], state[8], state[9]
    nose_x = 1 - 2 * (y * y + z * z)
    nose_z = 2 * (x * z - w * y)
    out[0] = state[0]
    out[1] = state[2]
    out[2] = state[3]
    out[3] = state[5]
    out[4] = math.atan2(-nose_z, nose_x)
    out[5] = state[11]


@kernel
def ground_truth_rows(
    model: int,
    states: Array,
    position: Array,
    quaternion: Array,
    velocity_ned: Array,
    velocity_body: Array,
    body_rates: Array,
    longitudinal: Array,
) -> None:
    """Ground truth of each row: NED position (B, 3) [m], attitude quaternion (B, 4) body FRD →
    NED (x, y, z, w), NED and body velocity (B, 3) [m/s] (v_body = Rᵀ v), body rates (B, 3)
    [rad/s] and the longitudinal state (B, 6). 3-DOF: y = v_E = p = r = 0 and the pitch-only
    quaternion (0, sin θ/2, 0, cos θ/2)."""
    rotation = np.empty((3, 3))
    for b in range(states.shape[0]):
        s = states[b]
        if model == THREE_DOF:
            half = 0.5 * s[4]
            quaternion[b, 0] = 0.0
            quaternion[b, 1] = math.sin(half)
            quaternion[b, 2] = 0.0
            quaternion[b, 3] = math.cos(half)
            position[b, 0], position[b, 1], position[b, 2] = s[0], 0.0, s[1]
            velocity_ned[b, 0], velocity_ned[b, 1], velocity_ned[b, 2] = s[2], 0.0, s[3]
            body_rates[b, 0], body_rates[b, 1], body_rates[b, 2] = 0.0, s[5], 0.0
        else:
            for i in range(3):
                position[b, i] = s[i]
                velocity_ned[b, i] = s[3 + i]
                body_rates[b, i] = s[10 + i]
            for i in range(4):
                quaternion[b, i] = s[6 + i]
        q = quaternion[b]
        rotation_row(q[0], q[1], q[2], q[3], rotation)
        velocity_body[b, 0], velocity_body[b, 1], velocity_body[b, 2] = to_body(
            rotation, velocity_ned[b, 0], velocity_ned[b, 1], velocity_ned[b, 2])
        longitudinal_state_row(model, s, longitudinal[b])


@kernel
def specific_force_rows(
    model: int,
    gravity: float,
    rates: Array,
    quaternions: Array,
    out: Array,
) -> None:
    """Accelerometer truth R(q)ᵀ(v̇ − g e_z) [m/s²] in body FRD of each row, from the state
    derivative ``rates`` (B, n) and the attitude ``quaternions`` (B, 4)."""
    rotation = np.empty((3, 3))
    for b in range(rates.shape[0]):
        r = rates[b]
        if model == THREE_DOF:
            north, east, down = r[2], 0.0, r[3]
        else:
            north, east, down = r[3], r[4], r[5]
        q = quaternions[b]
        rotation_row(q[0], q[1], q[2], q[3], rotation)
        out[b, 0], out[b, 1], out[b, 2] = to_body(rotation, north, east, down - gravity)


@kernel
def true_disturbance_rows(
    model: int,
    nominal: VehicleConstants,
    states: Array,
    rates: Array,
    commands: Array,
    out: Array,
) -> None:
    """d = (d_u, d_w, d_q) [m/s², m/s², rad/s²] of each row: the actual (u̇, ẇ, q̇) read from
    the state derivative ``rates`` minus the nominal model's for the longitudinal state and the
    commanded inputs δ = mean servo command, σ_T = mean throttle (docs/design.md §5)."""
    longitudinal = np.empty(6)
    for b in range(states.shape[0]):
        r, command = rates[b], commands[b]
        longitudinal_state_row(model, states[b], longitudinal)
        u_dot, w_dot, q_dot = nominal_accelerations(
            nominal, longitudinal[2], longitudinal[3], longitudinal[4], longitudinal[5],
            0.5 * (command[0] + command[1]), 0.5 * (command[2] + command[3]))
        if model == THREE_DOF:
            out[b, 0], out[b, 1], out[b, 2] = r[2] - u_dot, r[3] - w_dot, r[5] - q_dot
        else:
            out[b, 0], out[b, 1], out[b, 2] = r[3] - u_dot, r[5] - w_dot, r[11] - q_dot


@kernel
def longitudinal_state_rows(
    model: int,
    states: Array,
    out: Array,
) -> None:
    """:func:`longitudinal_state_row` of each row: ``states`` (B, n), ``out`` (B, 6)."""
    for b in range(states.shape[0]):
        longitudinal_state_row(model, states[b], out[b])
