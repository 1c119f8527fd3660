"""The bridge's pose estimator for one stream sample, compiled (``pose_estimator`` docstring).

One call handles one sample of one stream: the checks in order (duplicate / older stamp,
dropout count from the stamp gap, non-finite, non-unit quaternion, jump gate), the frame map
to NED/FRD, and the filters — the constant-velocity position filter and the multiplicative
constant-rate attitude filter:

    q⁻ = q ⊗ Exp(ω Δt),  r = Log(q⁻⁻¹ ⊗ q_meas),  (δθ, ω) ← CV update with r,  q ← q⁻ ⊗ Exp(δθ)

(error-state Kalman filter, Solà, *Quaternion kinematics for the error-state Kalman filter*,
2017, §7; body FRD rates). It returns a verdict code and keeps the stream's state in arrays:

* ``flags`` (4 int64): initialised, last accepted stamp [ns], seen, newest stamp seen [ns];
* ``state`` (:data:`STATE_SIZE` floats, offsets below): the position filter block and the
  attitude-error filter block (``kernels.cv_filter`` layout), the filtered attitude, the last
  accepted measurement (NED position, FRD→NED quaternion, its R_{N←F} row-major) and the body
  velocity R_{N←F}ᵀ v_ned of the odometry twist;
* ``counters`` (:data:`COUNTERS` int64, the order of ``pose_estimator.MocapCounters``).

A rejected or absent sample leaves ``state`` untouched ("reject and hold").
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from stvtol_common.compiled import kernel
from stvtol_mocap_bridge.kernels.cv_filter import (
    BLOCK_SIZE,
    P_RR,
    P_VV,
    RATE,
    VALUE,
    cv_initialise,
    cv_predict,
    cv_update,
)
from stvtol_mocap_bridge.kernels.frames import constant_matrix, map_quaternion, map_vector
from stvtol_mocap_bridge.kernels.quaternion import (
    normalised,
    quaternion_product,
    quaternion_to_matrix,
    quaternion_to_rotvec,
    rotvec_to_quaternion,
)

NANOSECONDS_PER_SECOND = 1e9

#: Verdict codes: the index in ``tuple(pose_estimator.Verdict)``; NO_SAMPLE for an absent row.
NO_SAMPLE, ACCEPTED, RESET, DUPLICATE_STAMP, OUT_OF_ORDER, NON_FINITE, BAD_QUATERNION, JUMP = (
    -1, 0, 1, 2, 3, 4, 5, 6)

#: Offsets in ``flags``.
F_INITIALISED, F_STAMP, F_SEEN, F_LAST_SEEN = 0, 1, 2, 3
FLAGS = 4

#: Offsets in ``counters`` (``MocapCounters`` field order).
(C_RECEIVED, C_ACCEPTED, C_RESETS, C_NORMALISED, C_DROPOUTS, C_GAPS, C_DUPLICATE_STAMP,
 C_OUT_OF_ORDER, C_NON_FINITE, C_BAD_QUATERNION, C_JUMP) = range(11)
COUNTERS = 11

#: Offsets in ``state``: position filter (NED position, NED velocity, P), attitude-error filter
#: (error angle, body rates, P), filtered attitude, measured position, measured quaternion,
#: measured R_{N←F} (row-major), body velocity.
POSITION_FILTER = 0
ATTITUDE_FILTER = POSITION_FILTER + BLOCK_SIZE
ATTITUDE = ATTITUDE_FILTER + BLOCK_SIZE
MEASURED_POSITION = ATTITUDE + 4
MEASURED_QUATERNION = MEASURED_POSITION + 3
MEASURED_MATRIX = MEASURED_QUATERNION + 4
VELOCITY_BODY = MEASURED_MATRIX + 9
STATE_SIZE = VELOCITY_BODY + 3
#: Offsets inside a filter block (``kernels.cv_filter``): value, rate, p_vv, p_rr.
VALUE_OFFSET, RATE_OFFSET, P_VV_OFFSET, P_RR_OFFSET = VALUE, RATE, P_VV, P_RR

#: A quaternion whose norm is off 1 by more than this is counted as renormalised.
NORMALISED_EPSILON = 1e-9


class EstimatorConstants(NamedTuple):
    """The numbers of ``EstimatorConfig`` the kernel uses (SI units, variances squared once)."""

    position_variance: float  # [m²]
    attitude_variance: float  # [rad²]
    acceleration_psd: float  # [m²/s³]
    angular_acceleration_psd: float  # [rad²/s³]
    initial_velocity_variance: float  # [m²/s²]
    initial_angular_rate_variance: float  # [rad²/s²]
    max_speed_mps: float
    max_angular_rate_radps: float
    jump_margin_m: float
    jump_margin_rad: float
    quaternion_norm_tolerance: float
    reset_gap_s: float
    expected_period_ns: int


@kernel
def _store_measurement(state: np.ndarray, position: tuple, quaternion: tuple) -> None:
    """Keep the accepted measurement, its R_{N←F} (of q/‖q‖, as scipy's ``from_quat``) and the
    body velocity R_{N←F}ᵀ v_ned (column j of R dotted with v)."""
    matrix = quaternion_to_matrix(normalised(quaternion))
    for i in range(3):
        state[MEASURED_POSITION + i] = position[i]
    for i in range(4):
        state[MEASURED_QUATERNION + i] = quaternion[i]
    for i in range(9):
        state[MEASURED_MATRIX + i] = matrix[i]
    v = POSITION_FILTER + RATE
    for j in range(3):
        state[VELOCITY_BODY + j] = (0.0 + matrix[j] * state[v] + matrix[3 + j] * state[v + 1]
                                    + matrix[6 + j] * state[v + 2])


@kernel
def _initialise(c: EstimatorConstants, state: np.ndarray, position: tuple,
                quaternion: tuple) -> None:
    """(Re)start both filters from one measurement: rates 0, P = diag(r, σ_rate²)."""
    cv_initialise(state[POSITION_FILTER:POSITION_FILTER + BLOCK_SIZE], position,
                  c.position_variance, c.initial_velocity_variance)
    cv_initialise(state[ATTITUDE_FILTER:ATTITUDE_FILTER + BLOCK_SIZE], (0.0, 0.0, 0.0),
                  c.attitude_variance, c.initial_angular_rate_variance)
    attitude = normalised(quaternion)
    for i in range(4):
        state[ATTITUDE + i] = attitude[i]
    _store_measurement(state, position, quaternion)


@kernel
def _filter(c: EstimatorConstants, state: np.ndarray, dt: float, position: tuple,
            quaternion: tuple) -> None:
    """Both filters over Δt [s] with the measurement (module docstring)."""
    block = state[POSITION_FILTER:POSITION_FILTER + BLOCK_SIZE]
    cv_predict(block, dt, c.acceleration_psd)
    cv_update(block, (position[0] - block[VALUE], position[1] - block[VALUE + 1],
                      position[2] - block[VALUE + 2]), c.position_variance)
    # q⁻ = q ⊗ Exp(ω Δt), normalised as scipy's composition is.
    errors = state[ATTITUDE_FILTER:ATTITUDE_FILTER + BLOCK_SIZE]
    rate_step = rotvec_to_quaternion((errors[RATE] * dt, errors[RATE + 1] * dt,
                                      errors[RATE + 2] * dt))
    attitude = (state[ATTITUDE], state[ATTITUDE + 1], state[ATTITUDE + 2], state[ATTITUDE + 3])
    x, y, z, w = normalised(quaternion_product(attitude, rate_step))
    # The nominal attitude already carries ω·Δt, so the error-state prior is (0, ω).
    cv_predict(errors, dt, c.angular_acceleration_psd)
    for i in range(3):
        errors[VALUE + i] = 0.0
    # r = Log(q⁻⁻¹ ⊗ q_meas) (q⁻ is unit: q⁻⁻¹ = (−x, −y, −z, w)).
    innovation = quaternion_to_rotvec(normalised(quaternion_product((-x, -y, -z, w),
                                                                    quaternion)))
    cv_update(errors, innovation, c.attitude_variance)
    # q ← q⁻ ⊗ Exp(δθ); the error angle is 0 again after the injection.
    correction = rotvec_to_quaternion((errors[VALUE], errors[VALUE + 1], errors[VALUE + 2]))
    corrected = normalised(quaternion_product((x, y, z, w), correction))
    for i in range(4):
        state[ATTITUDE + i] = corrected[i]
    for i in range(3):
        errors[VALUE + i] = 0.0
    _store_measurement(state, position, quaternion)


@kernel
def update_row(c: EstimatorConstants, world: np.ndarray, forward: np.ndarray, stamp_ns: int,
               position_mocap: np.ndarray, quaternion_mocap: np.ndarray, present: bool,
               flags: np.ndarray, state: np.ndarray, counters: np.ndarray) -> int:
    """One sample (mocap position (3) [m], quaternion (4) x, y, z, w) of one stream; returns the
    verdict code (module docstring). ``world``/``forward``: the mocap → NED maps."""
    if not present:
        return NO_SAMPLE
    counters[C_RECEIVED] += 1
    initialised = flags[F_INITIALISED] != 0
    if initialised:
        if stamp_ns == flags[F_STAMP]:
            counters[C_DUPLICATE_STAMP] += 1
            return DUPLICATE_STAMP
        if stamp_ns < flags[F_STAMP]:
            counters[C_OUT_OF_ORDER] += 1
            return OUT_OF_ORDER
    # Dropouts from the gap to the newest stamp seen (rejected samples included): a gap g over
    # 1.5 expected periods T misses round(g/T) − 1 samples.
    seen = flags[F_SEEN] != 0
    if seen and stamp_ns > flags[F_LAST_SEEN]:
        gap_ns = stamp_ns - flags[F_LAST_SEEN]
        period = c.expected_period_ns
        if gap_ns > 1.5 * period:
            missing = np.int64(np.rint(gap_ns / period)) - 1
            if missing > 0:
                counters[C_DROPOUTS] += missing
                counters[C_GAPS] += 1
    if not seen or stamp_ns > flags[F_LAST_SEEN]:
        flags[F_SEEN] = 1
        flags[F_LAST_SEEN] = stamp_ns
    px, py, pz = position_mocap[0], position_mocap[1], position_mocap[2]
    qx, qy, qz, qw = quaternion_mocap[0], quaternion_mocap[1], quaternion_mocap[2], \
        quaternion_mocap[3]
    if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(pz)
            and math.isfinite(qx) and math.isfinite(qy) and math.isfinite(qz)
            and math.isfinite(qw)):
        counters[C_NON_FINITE] += 1
        return NON_FINITE
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if norm == 0.0 or abs(norm - 1.0) > c.quaternion_norm_tolerance:
        counters[C_BAD_QUATERNION] += 1
        return BAD_QUATERNION
    if abs(norm - 1.0) > NORMALISED_EPSILON:
        counters[C_NORMALISED] += 1
    position = map_vector(world, (px, py, pz))
    quaternion = map_quaternion(forward, (qx / norm, qy / norm, qz / norm, qw / norm))
    dt = (stamp_ns - flags[F_STAMP]) / NANOSECONDS_PER_SECOND
    if not initialised or dt > c.reset_gap_s:
        # First sample, or a long gap: the last pose says nothing reliable about this one, so
        # the filters restart and the jump gate is skipped.
        _initialise(c, state, position, quaternion)
        flags[F_INITIALISED] = 1
        flags[F_STAMP] = stamp_ns
        counters[C_ACCEPTED] += 1
        counters[C_RESETS] += 1
        return RESET
    # Jump gate: ‖Δp‖ > v_max·Δt + margin, or the rotation angle 2·arccos|⟨q₁, q₂⟩| between the
    # unit quaternions > ω_max·Δt + margin.
    m = MEASURED_POSITION
    displacement = math.sqrt((position[0] - state[m]) ** 2 + (position[1] - state[m + 1]) ** 2
                             + (position[2] - state[m + 2]) ** 2)
    m = MEASURED_QUATERNION
    dot = abs(state[m] * quaternion[0] + state[m + 1] * quaternion[1]
              + state[m + 2] * quaternion[2] + state[m + 3] * quaternion[3])
    rotation_angle = 2.0 * math.acos(dot if dot < 1.0 else 1.0)
    if (displacement > c.max_speed_mps * dt + c.jump_margin_m
            or rotation_angle > c.max_angular_rate_radps * dt + c.jump_margin_rad):
        counters[C_JUMP] += 1
        return JUMP
    _filter(c, state, dt, position, quaternion)
    flags[F_STAMP] = stamp_ns
    counters[C_ACCEPTED] += 1
    return ACCEPTED


@kernel
def update_rows(c: EstimatorConstants, world: np.ndarray, forward: np.ndarray, stamp_ns: int,
                positions: np.ndarray, quaternions: np.ndarray, present: np.ndarray,
                flags: np.ndarray, state: np.ndarray, counters: np.ndarray,
                verdicts: np.ndarray) -> None:
    """:func:`update_row` for each of B streams sharing one stamp: (B, 3), (B, 4), (B,) bool
    in; (B, 4) flags, (B, STATE_SIZE) state, (B, COUNTERS) counters in place; (B,) verdicts."""
    for b in range(positions.shape[0]):
        verdicts[b] = update_row(c, world, forward, stamp_ns, positions[b], quaternions[b],
                                 present[b], flags[b], state[b], counters[b])


def initial_state(batch: int) -> np.ndarray:
    """(B, STATE_SIZE) state before the first sample: NaN measured position, identity
    attitudes and R, zero filters and velocities."""
    state = np.zeros((batch, STATE_SIZE))
    state[:, ATTITUDE + 3] = 1.0
    state[:, MEASURED_POSITION:MEASURED_POSITION + 3] = np.nan
    state[:, MEASURED_QUATERNION + 3] = 1.0
    state[:, MEASURED_MATRIX:MEASURED_MATRIX + 9] = np.eye(3).ravel()
    return state


def warm() -> None:
    """Compile :func:`update_rows` for the types ``BatchPoseEstimator`` passes."""
    constants = EstimatorConstants(1e-6, 4e-6, 0.3, 3.0, 1.0, 1.0, 15.0, 20.0, 0.02, 0.05,
                                   0.01, 0.25, 5_000_000)
    flags = np.zeros((1, FLAGS), dtype=np.int64)
    state = initial_state(1)
    counters = np.zeros((1, COUNTERS), dtype=np.int64)
    verdicts = np.empty(1, dtype=np.int64)
    for stamp in (0, 5_000_000):
        update_rows(constants, constant_matrix(3), constant_matrix(4), stamp, np.zeros((1, 3)),
                    np.array([[0.0, 0.0, 0.0, 1.0]]), np.ones(1, dtype=np.bool_), flags, state,
                    counters, verdicts)
