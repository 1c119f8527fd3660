"""The compiled lockstep tick: B runs stepped in the graph's order in one Numba loop.

:func:`run_ticks` is the body of :func:`stvtol_campaign.loop.run_batch` (its docstring gives
the tick order, docs/design.md §4) for a chunk of ticks, compiled with the project's kernel
options (``stvtol_common.compiled``). It calls the same rows kernels the nodes and the core
classes call — the plant's derivative, RK4, ground truth, true disturbance and checks; the
fan-array jets and the Dryden step; the mocap capture model and the bridge's estimator; the
observer update; the controller's law and finish kernels — on the classes' own state arrays,
which it updates in place. What does not depend on the vehicle's state is prepared in Python
per chunk by the same objects that the nodes use, in the order they draw it: the setpoint of
each tick, the fan outlet speeds, the lumped disturbance, the IMU noise, each capture's draws
and schedule, the Dryden normals.

Rows must stay in step on the timing decisions (odometry present, stale, safe output), as in
the Python loop: a chunk stops with :data:`OUT_OF_STEP` where they would not, and the caller
re-runs the rows one by one. Failures a node would report (a singular ESMC input matrix, a
non-finite estimate or command in a live row, a zero quaternion) stop the chunk with their code
and the tick, and the caller raises the same error the classes raise.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from stvtol_common.compiled import kernel
from stvtol_control.kernels.controller import controller_finish_rows, controller_law_rows
from stvtol_control.kernels.observers import observer_rows
from stvtol_dynamics.kernels import (
    derivative_rows,
    ground_truth_rows,
    rk4_rows,
    run_check_rows,
    true_disturbance_rows,
)
from stvtol_mocap_bridge.kernels import estimator as E
from stvtol_mocap_bridge.kernels.emulator import capture_rows
from stvtol_mocap_bridge.kernels.quaternion import normalised, quaternion_to_matrix
from stvtol_wind.kernels.dryden import dryden_inputs_rows, dryden_step_rows
from stvtol_wind.kernels.fawg import jet_wind_rows

#: Chunk status codes (:func:`run_ticks` returns one with the tick it stopped at).
DONE = 0
OUT_OF_STEP = 1
ESTIMATE_NOT_FINITE = 2
COMMAND_NOT_FINITE = 3
SINGULAR_INPUT_MATRIX = 4
ZERO_QUATERNION = 5

#: ``lateral_inputs`` of the setup as the kernel takes it.
LATERAL_NONE, LATERAL_SIX_DOF = 0, 2


class TickSettings(NamedTuple):
    """The run's fixed numbers: timing [ns, s], plant model and limits, input checks."""

    period_ns: int
    dt: float
    substeps: int
    model: int
    servo_limit: float  # [rad]
    max_wind_speed: float  # [m/s]
    max_lumped: float  # [m/s², rad/s²]
    odom_timeout_s: float
    lateral: int
    esmc: bool
    min_det: float
    max_condition: float
    ground_z: float
    has_wall: bool
    wall_north: float
    wall_east: float
    wall_x: float
    max_distance: float
    max_tilt: float
    max_rate: float
    has_fawg: bool
    has_dryden: bool
    has_lumped: bool
    has_observer: bool
    rate_divisor: int
    latency_ticks: int


@kernel
def _checked(sample: np.ndarray, limit: float, held: np.ndarray) -> None:
    """The plant's input check in place: a sample with a non-finite component or one beyond
    ``limit`` is replaced by the last valid one (``held``), else becomes it."""
    ok = True
    for i in range(3):
        value = sample[i]
        if not math.isfinite(value) or abs(value) > limit:
            ok = False
    for i in range(3):
        if ok:
            held[i] = sample[i]
        sample[i] = held[i]


@kernel
def _add_checked(samples: np.ndarray, limit: float, held: np.ndarray,
                 total: np.ndarray) -> None:
    """:func:`_checked` on each row's sample (B, 3), then added into ``total`` (B, 3)."""
    for b in range(samples.shape[0]):
        _checked(samples[b], limit, held[b])
        for j in range(3):
            total[b, j] = total[b, j] + samples[b, j]


@kernel
def _pitch_of_matrix(m: tuple) -> float:
    """θ = atan2(−n_z, n_x) of the nose axis n = R e_x [rad] (``stvtol_common.frames``)."""
    return math.atan2(-m[6], m[0])


@kernel
def _message_pitch(pitch: float) -> float:
    """θ as a subscriber decodes it from the pitch-only quaternion it was sent as [rad]."""
    half = 0.5 * pitch
    return _pitch_of_matrix(quaternion_to_matrix(normalised((0.0, math.sin(half), 0.0,
                                                             math.cos(half)))))


@kernel
def run_ticks(  # noqa: C901 — one tick of the graph, in order
    s: TickSettings, first_tick: int, count: int,
    # plant
    vehicle: tuple, nominal: tuple, state: np.ndarray, parked: np.ndarray, applied: np.ndarray,
    alive: np.ndarray, stop_code: np.ndarray, stop_value: np.ndarray, stop_tick: np.ndarray,
    stop_position: np.ndarray, gyro_bias: np.ndarray, gyro_noise: np.ndarray,
    # setpoint and wind
    targets: np.ndarray, jets: tuple, center_y: np.ndarray, center_z: np.ndarray,
    fan_speeds: np.ndarray, dryden: tuple, dryden_state: np.ndarray, dryden_sigmas: np.ndarray,
    dryden_normals: np.ndarray, lumped_values: np.ndarray, held: np.ndarray,
    # mocap emulator and bridge
    emulator: tuple, world_inverse: np.ndarray, backward: np.ndarray, capture_normals: np.ndarray,
    capture_uniforms: np.ndarray, capture_drop: np.ndarray, capture_outlier: np.ndarray,
    pending_position: np.ndarray, pending_quaternion: np.ndarray, pending_delivered: np.ndarray,
    estimator: tuple, world: np.ndarray, forward: np.ndarray, bridge_flags: np.ndarray,
    bridge_state: np.ndarray, bridge_counters: np.ndarray,
    # odometry as the observer and the controller decode it
    odom_have: np.ndarray, odom_stamp: np.ndarray, odom_position: np.ndarray,
    odom_quaternion: np.ndarray, odom_pitch: np.ndarray, odom_velocity: np.ndarray,
    odom_rates: np.ndarray,
    # observer
    observer_prefix: tuple, observer_states: tuple, observer_z: np.ndarray,
    observer_horizontal: np.ndarray, observer_f: np.ndarray, observer_lag: np.ndarray,
    used_stamp: np.ndarray,
    # controller
    law_prefix: tuple, law_states: tuple, finish_prefix: tuple, finish_states: tuple,
    previous_input: np.ndarray, controller_actuators: np.ndarray, last_command: np.ndarray,
    published: np.ndarray,
    # traces (N, B, ·), written at the global tick
    truth: np.ndarray, reference: np.ndarray, estimate: np.ndarray,
    true_disturbance: np.ndarray, estimated_disturbance: np.ndarray, position: np.ndarray,
    target: np.ndarray, command: np.ndarray, attitude: np.ndarray, sliding_trace: np.ndarray,
    ticks: np.ndarray,
    safe_ticks: np.ndarray, live_ticks: np.ndarray, check: np.ndarray,
) -> tuple[int, int]:
    """Step ``count`` ticks from global tick ``first_tick``; returns (status, tick): DONE and
    the next tick, or the failure code and the tick it happened at (module docstring). Arrays
    are (B, ·) per row; per-tick inputs are (count, B, ·) indexed from the chunk's start."""
    batch = state.shape[0]
    nan = math.nan
    ground_position = np.empty((batch, 3))
    ground_quaternion = np.empty((batch, 4))
    velocity_ned = np.empty((batch, 3))
    velocity_body = np.empty((batch, 3))
    body_rates = np.empty((batch, 3))
    longitudinal = np.empty((batch, 6))
    gyro = np.empty((batch, 3))
    wind = np.empty((batch, 3))
    lumped_input = np.empty((batch, 3))
    sample = np.empty((batch, 3))
    altitude = np.empty(batch)
    airspeed = np.empty(batch)
    dryden_dt = np.empty(batch)
    turbulence = np.empty((batch, 3))
    quaternion = np.empty((batch, 4))
    delivered = np.empty(batch, dtype=np.bool_)
    outlier = np.empty(batch, dtype=np.bool_)
    verdicts = np.empty(batch, dtype=np.int64)
    y = np.empty((batch, 2))
    u_previous = np.empty((batch, 2))
    rates = np.empty((batch, 2))
    estimate_msg = np.empty((batch, 4))
    disturbance_msg = np.empty((batch, 2))
    setpoint = np.empty((batch, 2))
    in_position = np.empty((batch, 2))
    in_velocity = np.empty((batch, 2))
    in_pitch = np.empty(batch)
    in_pitch_rate = np.empty(batch)
    in_quaternion = np.empty((batch, 4))
    in_rates = np.empty((batch, 3))
    in_lateral = np.empty((batch, 2))
    in_lateral_setpoint = np.empty(batch)
    theta_d = np.zeros(batch)
    u_lon = np.empty((batch, 2))
    sliding = np.empty((batch, 2))
    ref = np.empty((batch, 6))
    new_command = np.empty((batch, 4))
    new_longitudinal = np.empty((batch, 2))
    flags = np.empty((batch, 4))
    lateral_reference = np.zeros((batch, 3))
    rate = np.empty_like(state)
    disturbance = np.empty((batch, 3))
    new_state = np.empty_like(state)
    codes = np.empty(batch, dtype=np.int64)
    values = np.empty(batch)
    slots = pending_position.shape[0]
    position_at = E.MEASURED_POSITION
    quaternion_at = E.MEASURED_QUATERNION
    velocity_at = E.VELOCITY_BODY
    rate_at = E.ATTITUDE_FILTER + E.RATE_OFFSET
    for i in range(count):
        k = first_tick + i
        t_ns = k * s.period_ns
        # 1. plant: ground truth and IMU
        ground_truth_rows(s.model, state, ground_position, ground_quaternion, velocity_ned,
                          velocity_body, body_rates, longitudinal)
        for b in range(batch):
            for j in range(3):
                gyro[b, j] = body_rates[b, j] + gyro_bias[b, j] + gyro_noise[i, b, j]
        # 2. winds answer the tick's truth
        wind[:] = 0.0
        lumped_input[:] = 0.0
        for b in range(batch):
            q = normalised((ground_quaternion[b, 0], ground_quaternion[b, 1],
                            ground_quaternion[b, 2], ground_quaternion[b, 3]))
            for j in range(4):
                quaternion[b, j] = q[j]
        if s.has_fawg:
            jet_wind_rows(jets, center_y, center_z, ground_position, fan_speeds[i], sample)
            _add_checked(sample, s.max_wind_speed, held[0], wind)
        if s.has_dryden:
            for b in range(batch):
                q = quaternion[b]
                m = quaternion_to_matrix((q[0], q[1], q[2], q[3]))
                vb = velocity_body[b]
                for j in range(3):
                    sample[b, j] = m[3 * j] * vb[0] + m[3 * j + 1] * vb[1] + m[3 * j + 2] * vb[2]
                dryden_dt[b] = 0.0 if k == 0 else s.dt
            dryden_inputs_rows(dryden, ground_position, sample, altitude, airspeed)
            dryden_step_rows(dryden, dryden_state, dryden_dt, altitude, airspeed,
                             dryden_normals[i], dryden_sigmas, turbulence, sample)
            _add_checked(sample, s.max_wind_speed, held[1], wind)
        if s.has_lumped:
            for b in range(batch):
                sample[b, 0] = 0.0
                sample[b, 1] = lumped_values[i, b, 1]
                sample[b, 2] = lumped_values[i, b, 0]
            _add_checked(sample, s.max_lumped, held[2], lumped_input)
        # 3. mocap emulator → bridge → odometry (the quaternion normalised above)
        if k % s.rate_divisor == 0:
            slot = (k // s.rate_divisor) % slots
            capture_rows(emulator, world_inverse, backward, ground_position, quaternion,
                         capture_normals[i], capture_uniforms[i], capture_drop[i],
                         capture_outlier[i], pending_position[slot], pending_quaternion[slot],
                         pending_delivered[slot], outlier)
        released = k - s.latency_ticks
        if released >= 0 and released % s.rate_divisor == 0:
            slot = (released // s.rate_divisor) % slots
            stamp = released * s.period_ns
            delivered[:] = pending_delivered[slot]
            E.update_rows(estimator, world, forward, stamp, pending_position[slot],
                        pending_quaternion[slot], delivered, bridge_flags, bridge_state,
                        bridge_counters, verdicts)
            for b in range(batch):
                if not (verdicts[b] == E.ACCEPTED or verdicts[b] == E.RESET):
                    continue
                if stamp <= odom_stamp[b]:
                    continue
                st = bridge_state[b]
                q = normalised((st[quaternion_at], st[quaternion_at + 1], st[quaternion_at + 2],
                                st[quaternion_at + 3]))
                m = quaternion_to_matrix(q)
                odom_have[b] = True
                odom_stamp[b] = stamp
                for j in range(3):
                    odom_position[b, j] = st[position_at + j]
                    odom_rates[b, j] = st[rate_at + j]
                    odom_velocity[b, j] = (m[3 * j] * st[velocity_at]
                                           + m[3 * j + 1] * st[velocity_at + 1]
                                           + m[3 * j + 2] * st[velocity_at + 2])
                for j in range(4):
                    odom_quaternion[b, j] = q[j]
                odom_pitch[b] = _pitch_of_matrix(m)
        # 4. observer: previous command, newest odometry not yet used
        for b in range(batch):
            u_previous[b, 0] = 0.5 * (published[b, 0] + published[b, 1])
            u_previous[b, 1] = 0.5 * (published[b, 2] + published[b, 3])
        if s.has_observer:
            for b in range(batch):
                have = odom_have[b]
                fresh = have and odom_stamp[b] > used_stamp[b] and odom_stamp[b] <= t_ns
                if fresh:
                    y[b, 0], y[b, 1] = odom_pitch[b], odom_position[b, 2]
                    used_stamp[b] = odom_stamp[b]
                else:
                    y[b, 0], y[b, 1] = nan, nan
                if have:
                    observer_horizontal[b, 0] = odom_position[b, 0]
                    observer_horizontal[b, 1] = odom_velocity[b, 0]
                rates[b, 0], rates[b, 1] = odom_rates[b, 1], odom_velocity[b, 2]
            observer_rows(*observer_prefix, s.dt, y, u_previous, rates, *observer_states)
            for b in range(batch):
                z = observer_z[b]
                pitch_msg = _message_pitch(z[0])
                estimate_msg[b, 0], estimate_msg[b, 1] = pitch_msg, z[1]
                estimate_msg[b, 2], estimate_msg[b, 3] = z[2], z[3]
                for c in range(2):
                    disturbance_msg[b, c] = z[4 + c] - observer_f[b, c] + observer_lag[b, c]
                if alive[b]:
                    estimate[k, b, 0] = observer_horizontal[b, 0]
                    estimate[k, b, 1] = observer_horizontal[b, 1]
                    estimate[k, b, 2] = pitch_msg
                    estimate[k, b, 3] = z[2]
                    estimate[k, b, 4] = z[1]
                    estimate[k, b, 5] = z[3]
                    estimated_disturbance[k, b, 0] = 0.0
                    estimated_disturbance[k, b, 1] = disturbance_msg[b, 0]
                    estimated_disturbance[k, b, 2] = disturbance_msg[b, 1]
        # 5. controller: the core steps on fresh odometry, else holds its last command
        # rows in step on freshness: the live rows (all rows once none is live)
        fresh_rows, live, fresh_all = 0, 0, 0
        for b in range(batch):
            fresh = odom_have[b] and (t_ns - odom_stamp[b]) * 1e-9 <= s.odom_timeout_s
            fresh_all += fresh
            if alive[b]:
                live += 1
                fresh_rows += fresh
        if live == 0:
            fresh_rows, live = fresh_all, batch
        if fresh_rows != 0 and fresh_rows != live:
            return OUT_OF_STEP, k
        if fresh_rows == live:
            if s.esmc:
                for b in range(batch):
                    if not alive[b]:
                        continue
                    for j in range(4):
                        if not math.isfinite(estimate_msg[b, j]):
                            return ESTIMATE_NOT_FINITE, k
                    for j in range(2):
                        if not math.isfinite(disturbance_msg[b, j]):
                            return ESTIMATE_NOT_FINITE, k
            for b in range(batch):
                setpoint[b, 0], setpoint[b, 1] = targets[i, 0], targets[i, 2]
                in_position[b, 0], in_position[b, 1] = odom_position[b, 0], odom_position[b, 2]
                in_velocity[b, 0], in_velocity[b, 1] = odom_velocity[b, 0], odom_velocity[b, 2]
                in_pitch[b] = odom_pitch[b]
                in_pitch_rate[b] = gyro[b, 1]  # each law uses the gyro's q or not
                for j in range(4):
                    in_quaternion[b, j] = odom_quaternion[b, j] if s.lateral != LATERAL_NONE \
                        else 1.0
                for j in range(3):
                    in_rates[b, j] = gyro[b, j] if s.lateral == LATERAL_SIX_DOF else 0.0
                if s.lateral == LATERAL_SIX_DOF:
                    in_lateral[b, 0], in_lateral[b, 1] = odom_position[b, 1], odom_velocity[b, 1]
                    in_lateral_setpoint[b] = targets[i, 1]
                else:
                    in_lateral[b, 0], in_lateral[b, 1] = 0.0, 0.0
                    in_lateral_setpoint[b] = 0.0
            if not s.has_observer:
                estimate_msg[:] = 0.0
                disturbance_msg[:] = 0.0
            controller_law_rows(*law_prefix, 1, setpoint, in_position, in_velocity, in_pitch,
                                in_pitch_rate, estimate_msg, disturbance_msg, *law_states, 0,
                                theta_d, u_lon, sliding, ref, check)
            if s.esmc:
                for b in range(batch):
                    det, cond = check[b, 0], check[b, 1]
                    if not math.isfinite(det) or abs(det) < s.min_det \
                            or not cond < s.max_condition:
                        return SINGULAR_INPUT_MATRIX, k
            if s.lateral != LATERAL_NONE:
                for b in range(batch):
                    largest = 0.0
                    for j in range(4):
                        value = abs(in_quaternion[b, j])
                        if not value <= largest:
                            largest = value
                    if not largest > 0.0:
                        return ZERO_QUATERNION, k
            controller_finish_rows(*finish_prefix, 1, int(s.lateral != LATERAL_NONE),
                                   int(s.lateral == LATERAL_SIX_DOF), in_quaternion, in_rates,
                                   in_lateral, in_lateral_setpoint, *finish_states, u_lon,
                                   controller_actuators, new_command, new_longitudinal, flags,
                                   lateral_reference)
            for b in range(batch):
                if alive[b]:
                    for j in range(4):
                        if not math.isfinite(new_command[b, j]):
                            return COMMAND_NOT_FINITE, k
            for b in range(batch):
                for j in range(2):
                    previous_input[b, j] = new_longitudinal[b, j]
                for j in range(4):
                    last_command[b, j] = new_command[b, j]
                    published[b, j] = new_command[b, j]
                if alive[b]:
                    reference[k, b, 0], reference[k, b, 1] = ref[b, 0], ref[b, 2]
                    reference[k, b, 2] = _message_pitch(ref[b, 4])
                    reference[k, b, 3], reference[k, b, 4] = ref[b, 5], ref[b, 1]
                    reference[k, b, 5] = ref[b, 3]
                    sliding_trace[k, b, 0], sliding_trace[k, b, 1] = sliding[b, 0], sliding[b, 1]
        else:
            for b in range(batch):
                for j in range(4):
                    published[b, j] = last_command[b, j]
            safe_ticks[0] += 1
        # 6. plant: sanitise, record, integrate, check
        for b in range(batch):
            finite = True
            for j in range(4):
                if not math.isfinite(published[b, j]):
                    finite = False
            if finite:
                for j in range(2):
                    applied[b, j] = min(max(published[b, j], -s.servo_limit), s.servo_limit)
                for j in range(2, 4):
                    applied[b, j] = min(max(published[b, j], 0.0), 1.0)
        derivative_rows(s.model, vehicle, state, applied, wind, lumped_input, rate)
        true_disturbance_rows(s.model, nominal, state, rate, applied, disturbance)
        for b in range(batch):
            if not alive[b]:
                continue
            q = quaternion[b]
            m = quaternion_to_matrix((q[0], q[1], q[2], q[3]))
            truth[k, b, 0], truth[k, b, 1] = ground_position[b, 0], velocity_ned[b, 0]
            truth[k, b, 2], truth[k, b, 3] = _pitch_of_matrix(m), body_rates[b, 1]
            truth[k, b, 4], truth[k, b, 5] = ground_position[b, 2], velocity_ned[b, 2]
            true_disturbance[k, b, 0] = disturbance[b, 0]
            true_disturbance[k, b, 1] = disturbance[b, 2]
            true_disturbance[k, b, 2] = disturbance[b, 1]
            for j in range(3):
                position[k, b, j] = ground_position[b, j]
                target[k, b, j] = targets[i, j]
            for j in range(4):
                command[k, b, j] = published[b, j]
                attitude[k, b, j] = q[j]
            ticks[b] = k + 1
        rk4_rows(s.model, vehicle, state, applied, wind, lumped_input, s.dt, s.substeps, rate,
                 True, new_state)
        state[:] = new_state
        ground_truth_rows(s.model, state, ground_position, ground_quaternion, velocity_ned,
                          velocity_body, body_rates, longitudinal)
        run_check_rows(state, ground_position, ground_quaternion, body_rates, s.ground_z,
                       s.has_wall, s.wall_north, s.wall_east, s.wall_x, s.max_distance,
                       s.max_tilt, s.max_rate, codes, values)
        any_alive = False
        for b in range(batch):
            if codes[b] != 0 and alive[b]:
                alive[b] = False
                stop_code[b], stop_value[b], stop_tick[b] = codes[b], values[b], k
                for j in range(3):
                    stop_position[b, j] = ground_position[b, j]
            if not alive[b]:
                state[b] = parked[b]
            else:
                live_ticks[0] += 1
            any_alive = any_alive or alive[b]
        if not any_alive:
            return DONE, k + 1
    return DONE, first_tick + count


def warm() -> None:
    """Compile :func:`run_ticks` (one signature serves every setup: absent parts get zero
    constants of the same types) by flying two ticks of ``paper_fawg_hover``."""
    from stvtol_campaign.loop import run_batch
    from stvtol_campaign.planning import setup_for

    run_batch(setup_for("paper_fawg_hover", "ssmc", "scfo", {}, duration_s=0.01), [1])
