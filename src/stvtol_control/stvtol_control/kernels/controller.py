"""One tick of the flight controller core (docs/design.md §8), composed of the other kernels.

:func:`controller_law_rows` (per row): the position prefilter (x, z) → (x_r, u_r, ẍ_r),
(z_r, w_r, ẇ_r); the horizontal loop → θ_d; the pitch prefilter → (θ_r, q_r, q̇_r); then the
inner law — ESMC on the observer estimate (:mod:`.esmc`), or the PID on the measurement with
the scheduled gain b = diag B(x, u_p) kept at least 0.1·|b_hover| from zero (sign of the hover
gain) — giving u before saturation and s (for the PID s = λ∘(x₁ − x₁ᵣ) + (x₂ − x₂ᵣ)).

:func:`controller_finish_rows` (per row): the roll/yaw hold when an attitude is given (errors
(φ, ψ − ψ_r), ψ_r from the lateral y loop through the yaw prefilter when the lateral position is
given, r − ψ̇_r), the allocation with longitudinal priority, the PID's saturation note, and the
actuator model stepped with the saturated (δ, σ_T).

The Python layer checks the ESMC's B and the attitude between the two (the kernels never raise).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stvtol_common.compiled import kernel
from stvtol_control.kernels.actuators import ActuatorConstants, actuator_row
from stvtol_control.kernels.allocation import LimitConstants, allocate_row
from stvtol_control.kernels.attitude import roll_yaw_row
from stvtol_control.kernels.esmc import EsmcConstants, esmc_row
from stvtol_control.kernels.lateral import LateralConstants, lateral_row
from stvtol_control.kernels.model import (
    ChannelConstants,
    channel_accelerations,
    input_matrix_row,
    interior_input,
)
from stvtol_control.kernels.pid import PidConstants, pid_row
from stvtol_control.kernels.position_loop import PositionConstants, position_loop_row
from stvtol_control.kernels.prefilter import prefilter_row
from stvtol_control.kernels.scalar import sign
from stvtol_control.rows import Array, IntArray
from stvtol_dynamics.kernels import nominal_accelerations

#: Inner laws as the kernels number them.
ESMC, PID = 0, 1


class ControllerConstants(NamedTuple):
    """Period Δt [s], the PID's hover input gains (B₀₀, B₁₁) at the trim, whether the
    lateral y loop is on (1/0), and the loop-shaping terms of both laws (docs/design.md §8):
    the actuator lead gains g_δ, g_σ (1: off), the ESMC's disturbance low-pass decays
    e^(−ω_d Δt) per channel (0: no filter), its pitch-rate source (1: the measured q, 0: q̂),
    the thrust-vector feed-forward (1/0) with its washout decay e^(−ω_x Δt), and the PID's
    altitude-rate source (1: the observer's ŵ, 0: the measured w)."""

    dt: float
    hover_gain_pitch: float
    hover_gain_altitude: float
    lateral_position_enabled: int
    servo_lead: float
    motor_lead: float
    disturbance_decay_pitch: float
    disturbance_decay_altitude: float
    esmc_measured_pitch_rate: int
    thrust_feedforward: int
    washout_decay: float
    pid_observer_w: int


@kernel
def thrust_tilt_row(m: ChannelConstants, gravity: float, washout_decay: float, velocity_x: float,
                    velocity_z: float, pitch: float, previous: Array, motor_state: float,
                    shaping: Array) -> float:
    """Thrust-vector feed-forward Δθ_d [rad] = k (σ_a − σ̄), k = (∂u̇/∂σ_T)/g of the nominal
    model at (u, w, θ, q = 0) and u_p: the tilt whose ẍ = g·tilt cancels the horizontal
    acceleration the throttle's change makes. σ̄ (``shaping[2]``) is σ_a low-passed at ω_x
    (σ̄ ← σ_a + (σ̄ − σ_a)·e^(−ω_x Δt)), so only the change passes."""
    shaping[2] = motor_state + (shaping[2] - motor_state) * washout_decay
    d, s = interior_input(m, previous[0], previous[1])
    h = m.throttle_step
    up, _, _ = nominal_accelerations(m.vehicle, velocity_x, velocity_z, pitch, 0.0, d, s + h)
    down, _, _ = nominal_accelerations(m.vehicle, velocity_x, velocity_z, pitch, 0.0, d, s - h)
    return (up - down) / (2.0 * h) / gravity * (motor_state - shaping[2])


@kernel
def filtered_disturbance_row(m: ChannelConstants, decay: tuple[float, float], estimate: Array,
                             velocity_x: float, disturbance: Array, previous: Array,
                             actuators: Array, shaping: Array, out: Array) -> None:
    """The ESMC's d̂ = Δa + d̂_ext,f: Δa = a(x̂, u_a) − a(x̂, u_p) is the modelled actuator-lag
    part of the published d̂ (the observer adds it back, :mod:`.observers`), d̂_ext = d̂ − Δa
    the external part, low-passed per channel (d_f ← d̂_ext + (d_f − d̂_ext)·e^(−ω_d Δt),
    state ``shaping[0:2]``; both decays 0 pass d̂ unchanged)."""
    if decay[0] == 0.0 and decay[1] == 0.0:
        out[0], out[1] = disturbance[0], disturbance[1]
        return
    a_q, a_w = channel_accelerations(m, velocity_x, estimate[3], estimate[0], estimate[2],
                                     actuators[0], actuators[1])
    p_q, p_w = channel_accelerations(m, velocity_x, estimate[3], estimate[0], estimate[2],
                                     previous[0], previous[1])
    lag = (a_q - p_q, a_w - p_w)
    for c in range(2):
        external = disturbance[c] - lag[c]
        shaping[c] = external + (shaping[c] - external) * decay[c]
        out[c] = lag[c] + shaping[c]


@kernel
def controller_law_rows(m: ChannelConstants, e: EsmcConstants, p: PidConstants,
                        x: PositionConstants, k: ControllerConstants, law: int, integrate: int,
                        setpoint: Array, position: Array, velocity: Array, pitch: Array,
                        pitch_rate: Array, estimate: Array, disturbance: Array, pos_phi: Array,
                        pos_gamma: Array, pos_omega: Array, pos_state: Array, pitch_phi: Array,
                        pitch_gamma: Array, pitch_omega: Array, pitch_state: Array,
                        position_integral: Array, pid_integral: Array,
                        pid_last_saturated: IntArray, pid_last_direction: Array, previous: Array,
                        actuators: Array, shaping: Array, break_pitch: int, pitch_command: Array,
                        u_lon: Array, sliding: Array, reference: Array, check: Array) -> None:
    """References and inner law of each row (module docstring), states in place. Shapes:
    (B, 2) setpoint (x_d, z_d), position (x, z), velocity (u, w); (B,) θ, q; (B, 4) x̂, (B, 2)
    d̂ (ESMC); prefilter Φ, Γ, ω, state per channel ((2B, ·) position, (B, ·) pitch); outputs
    u (B, 2), s (B, 2), reference (B, 6) = (x_r, z_r, u_r, w_r, θ_r, q_r), check (B, 2) =
    (det B, cond B) of the ESMC (0, 1 for the PID). ``shaping`` (B, 3): the filtered external
    disturbance (d_q, d_w) and the throttle's washout state σ̄. ``pitch_command`` (B,): with
    ``break_pitch`` ≠ 0 the pitch prefilter receives it instead of θ_d (loop breaking); it is
    overwritten with the outer loop's θ_d."""
    dt = k.dt
    x1_ref = np.empty(2)
    x2_ref = np.empty(2)
    x2_ref_rate = np.empty(2)
    horizontal = np.empty(2)
    measured_x1 = np.empty(2)
    measured_x2 = np.empty(2)
    gain = np.empty(2)
    shaped_estimate = np.empty(4)
    shaped_disturbance = np.empty(2)
    decay = (k.disturbance_decay_pitch, k.disturbance_decay_altitude)
    lead = (k.servo_lead, k.motor_lead)
    hover = (k.hover_gain_pitch, k.hover_gain_altitude)
    lam = (e.lam_pitch, e.lam_altitude)
    for b in range(setpoint.shape[0]):
        x_r, u_r, _ = prefilter_row(pos_phi[2 * b], pos_gamma[2 * b], pos_omega[2 * b],
                                    pos_state[2 * b], setpoint[b, 0])
        z_r, w_r, w_dot_r = prefilter_row(pos_phi[2 * b + 1], pos_gamma[2 * b + 1],
                                          pos_omega[2 * b + 1], pos_state[2 * b + 1],
                                          setpoint[b, 1])
        theta_d, _, position_integral[b] = position_loop_row(
            x, position[b, 0], velocity[b, 0], x_r, u_r, dt, integrate, position_integral[b])
        if k.thrust_feedforward != 0:
            theta_d += thrust_tilt_row(m, x.gravity, k.washout_decay, velocity[b, 0],
                                       velocity[b, 1], pitch[b], previous[b], actuators[b, 1],
                                       shaping[b])
        pitch_target = pitch_command[b] if break_pitch != 0 else theta_d
        pitch_command[b] = theta_d
        theta_r, q_r, q_dot_r = prefilter_row(pitch_phi[b], pitch_gamma[b], pitch_omega[b],
                                              pitch_state[b], pitch_target)
        x1_ref[0], x1_ref[1] = theta_r, z_r
        x2_ref[0], x2_ref[1] = q_r, w_r
        x2_ref_rate[0], x2_ref_rate[1] = q_dot_r, w_dot_r
        horizontal[0], horizontal[1] = position[b, 0], velocity[b, 0]
        measured_x1[0], measured_x1[1] = pitch[b], position[b, 1]
        measured_x2[0], measured_x2[1] = pitch_rate[b], velocity[b, 1]
        if law == ESMC:
            for j in range(4):
                shaped_estimate[j] = estimate[b, j]
            if k.esmc_measured_pitch_rate != 0:
                shaped_estimate[2] = pitch_rate[b]
            # Δa at the observer's own point (x̂ with q̂), as the observer added it to d̂
            filtered_disturbance_row(m, decay, estimate[b], velocity[b, 0], disturbance[b],
                                     previous[b], actuators[b], shaping[b], shaped_disturbance)
            esmc_row(m, e, shaped_estimate, shaped_disturbance, x1_ref, x2_ref, x2_ref_rate,
                     previous[b], horizontal, actuators[b], u_lon[b], sliding[b], check[b])
        else:
            if k.pid_observer_w != 0:
                measured_x2[1] = estimate[b, 3]
            d, s = interior_input(m, previous[b, 0], previous[b, 1])
            b00, _, _, b11 = input_matrix_row(m, velocity[b, 0], velocity[b, 1], pitch[b],
                                              pitch_rate[b], d, s)
            gain[0], gain[1] = b00, b11
            for c in range(2):
                floor = 0.1 * abs(hover[c])
                if abs(gain[c]) < floor:
                    gain[c] = sign(hover[c]) * floor
            pid_row(p, measured_x1, measured_x2, x1_ref, x2_ref, gain, dt, integrate,
                    pid_integral[b], pid_last_saturated[b], pid_last_direction[b], u_lon[b])
            for c in range(2):
                sliding[b, c] = lam[c] * (measured_x1[c] - x1_ref[c]) + (measured_x2[c]
                                                                           - x2_ref[c])
            check[b, 0], check[b, 1] = 0.0, 1.0
        for c in range(2):
            if lead[c] != 1.0:
                u_lon[b, c] = actuators[b, c] + (u_lon[b, c] - actuators[b, c]) * lead[c]
        reference[b, 0], reference[b, 1] = x_r, z_r
        reference[b, 2], reference[b, 3] = u_r, w_r
        reference[b, 4], reference[b, 5] = theta_r, q_r


@kernel
def controller_finish_rows(la: LateralConstants, yl: PositionConstants, lim: LimitConstants,
                           act: ActuatorConstants, k: ControllerConstants, law: int,
                           integrate: int, has_lateral: int, has_lateral_position: int,
                           quaternion: Array, body_rates: Array, lateral_position: Array,
                           lateral_setpoint: Array, yaw_phi: Array, yaw_gamma: Array,
                           yaw_omega: Array, yaw_state: Array, lateral_integral: Array,
                           lateral_position_integral: Array, pid_last_saturated: IntArray,
                           pid_last_direction: Array, u_lon: Array, actuators: Array,
                           command: Array, longitudinal: Array, flags: Array,
                           lateral_reference: Array) -> None:
    """Roll/yaw hold, allocation and bookkeeping of each row (module docstring). Shapes: (B, 4)
    quaternion (x, y, z, w), (B, 3) body rates (p, q, r), (B, 2) lateral position (y, v_y),
    (B,) y_d; outputs command (B, 4), saturated (δ, σ_T) (B, 2), flags (B, 4) = [δ, σ_T
    clipped, δ_roll, Δσ_yaw cut], lateral reference (B, 3) = (y_d, φ_r, ψ_r)."""
    dt = k.dt
    errors = np.empty(2)
    rates = np.empty(2)
    lateral = np.zeros(2)
    for b in range(u_lon.shape[0]):
        lateral[0], lateral[1] = 0.0, 0.0
        if has_lateral != 0:
            roll, yaw = roll_yaw_row(quaternion[b, 0], quaternion[b, 1], quaternion[b, 2],
                                     quaternion[b, 3])
            rates[0], rates[1] = body_rates[b, 0], body_rates[b, 2]
            y_d = 0.0
            yaw_r = 0.0
            if has_lateral_position != 0:
                y_d = lateral_setpoint[b]
                yaw_d = 0.0
                if k.lateral_position_enabled != 0:
                    negative, _, lateral_position_integral[b] = position_loop_row(
                        yl, lateral_position[b, 0], lateral_position[b, 1], y_d, 0.0, dt,
                        integrate, lateral_position_integral[b])
                    yaw_d = -negative
                yaw_r, yaw_rate_r, _ = prefilter_row(yaw_phi[b], yaw_gamma[b], yaw_omega[b],
                                                     yaw_state[b], yaw_d)
                rates[1] = rates[1] - yaw_rate_r
            errors[0], errors[1] = roll - 0.0, yaw - yaw_r
            lateral_row(la, errors, rates, dt, integrate, lateral_integral[b], lateral)
            lateral_reference[b, 0] = y_d
            lateral_reference[b, 1] = 0.0
            lateral_reference[b, 2] = yaw_r
        allocate_row(lim, u_lon[b], lateral, command[b], longitudinal[b], flags[b])
        if law == PID:
            for c in range(2):
                cut = u_lon[b, c] != longitudinal[b, c]
                pid_last_saturated[b, c] = 1 if cut else 0
                pid_last_direction[b, c] = sign(u_lon[b, c] - longitudinal[b, c])
        actuator_row(act, longitudinal[b], actuators[b])
