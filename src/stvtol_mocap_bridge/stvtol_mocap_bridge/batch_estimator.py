"""The bridge's pose estimator over a batch of runs (Monte Carlo campaigns, docs/design.md §2).

:class:`BatchPoseEstimator` applies the rules of
:class:`~stvtol_mocap_bridge.pose_estimator.MocapPoseEstimator` (same checks in the same order,
same constant-velocity position filter and multiplicative attitude filter, same outputs) to B
independent streams at once. All rows share one sample stamp per call (the lockstep mocap
captures every run at the same tick); a row may be absent (dropped capture) and each row has
its own verdict, filter state and counters, so row i is the stream of run i alone.

Rows never interact: every operation is elementwise over the batch axis, and the state of a
row that is absent or rejected is left untouched ("reject and hold").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from stvtol_mocap_bridge import cv_filter
from stvtol_mocap_bridge.mocap_frames import mocap_to_ned
from stvtol_mocap_bridge.pose_estimator import NANOSECONDS_PER_SECOND, EstimatorConfig, Verdict

Array = NDArray[np.float64]

#: Verdict codes of :attr:`BatchUpdate.verdict` (index into this tuple); -1 = no sample.
VERDICTS: tuple[Verdict, ...] = tuple(Verdict)


@dataclass(frozen=True)
class BatchUpdate:
    """Outcome of one :meth:`BatchPoseEstimator.update` (NED/FRD, SI units, shapes (B, …)).

    Rows where ``accepted`` is False hold the previous values (NaN before the first sample).
    """

    accepted: NDArray[np.bool_]
    verdict: NDArray[np.int64]  # index into VERDICTS, -1 where no sample was given
    position_ned: Array  # measured position [m]
    quaternion_frd_ned: Array  # measured attitude (x, y, z, w)
    velocity_ned: Array  # filtered velocity [m/s]
    velocity_body: Array  # R_{N←F}ᵀ v_ned [m/s] (the odometry twist)
    angular_rate_body: Array  # filtered body rates [rad/s]


class BatchPoseEstimator:
    """B mocap pose streams through the bridge's estimator (module docstring)."""

    def __init__(self, config: EstimatorConfig, batch_size: int) -> None:
        if batch_size < 1:
            raise ValueError(f"batch_size {batch_size} must be ≥ 1")
        self.config = config
        b = int(batch_size)
        self.batch_size = b
        self.initialised = np.zeros(b, dtype=bool)
        self.stamp_ns = np.zeros(b, dtype=np.int64)
        self.last_seen_ns = np.full(b, -1, dtype=np.int64)
        self.position = np.zeros((b, 2, 3))
        self.position_cov = np.zeros((b, 2, 2))
        self.attitude = Rotation.identity(b)
        self.rate = np.zeros((b, 3))
        self.attitude_cov = np.zeros((b, 2, 2))
        self.measured_position = np.full((b, 3), np.nan)
        self.measured_quaternion = np.tile([0.0, 0.0, 0.0, 1.0], (b, 1))
        self.measured_matrix = np.tile(np.eye(3), (b, 1, 1))
        self.counts = {name: np.zeros(b, dtype=np.int64)
                       for name in ("received", "accepted", "resets", "dropouts", "rejected")}

    def _dropouts(self, gap_ns: NDArray[np.int64]) -> NDArray[np.int64]:
        period = self.config.expected_period_ns
        missing = np.rint(gap_ns / period).astype(np.int64) - 1
        return np.where(gap_ns > 1.5 * period, missing, 0)

    def update(self, stamp_ns: int, position_mocap: ArrayLike, quaternion_mocap_xyzw: ArrayLike,
               present: ArrayLike | None = None) -> BatchUpdate:
        """Process one sample per row (positions (B, 3), quaternions (B, 4) in the mocap
        convention, all stamped ``stamp_ns``); rows with ``present`` False got no sample."""
        config = self.config
        b = self.batch_size
        stamp = int(stamp_ns)
        present = np.ones(b, dtype=bool) if present is None else np.asarray(present, bool)
        position = np.broadcast_to(np.asarray(position_mocap, dtype=float), (b, 3))
        quaternion = np.broadcast_to(np.asarray(quaternion_mocap_xyzw, dtype=float), (b, 4))
        verdict = np.full(b, -1, dtype=np.int64)
        self.counts["received"] += present
        code = {v: i for i, v in enumerate(VERDICTS)}
        # 1. stamps against the last accepted sample
        duplicate = present & self.initialised & (stamp == self.stamp_ns)
        older = present & self.initialised & (stamp < self.stamp_ns)
        verdict[duplicate] = code[Verdict.DUPLICATE_STAMP]
        verdict[older] = code[Verdict.OUT_OF_ORDER]
        live = present & ~duplicate & ~older
        seen = self.last_seen_ns >= 0
        newer = live & (~seen | (stamp > self.last_seen_ns))
        gap = np.where(seen, stamp - self.last_seen_ns, 0)
        self.counts["dropouts"] += np.where(live & seen & (stamp > self.last_seen_ns),
                                            self._dropouts(gap), 0)
        self.last_seen_ns = np.where(newer, stamp, self.last_seen_ns)
        # 2.–3. finiteness and unit quaternion
        finite = np.all(np.isfinite(position), axis=1) & np.all(np.isfinite(quaternion), axis=1)
        non_finite = live & ~finite
        verdict[non_finite] = code[Verdict.NON_FINITE]
        live &= finite
        norm = np.linalg.norm(np.where(finite[:, None], quaternion, 1.0), axis=1)
        bad = live & ((norm == 0.0) | (np.abs(norm - 1.0) > config.quaternion_norm_tolerance))
        verdict[bad] = code[Verdict.BAD_QUATERNION]
        live &= ~bad
        safe_norm = np.where(norm == 0.0, 1.0, norm)
        unit = np.where(live[:, None], quaternion / safe_norm[:, None], [0.0, 0.0, 0.0, 1.0])
        position_ned, quaternion_ned = mocap_to_ned(np.where(live[:, None], position, 0.0),
                                                    unit, config.frame)
        # 4. (re)initialise or gate jumps, then filter
        dt = (stamp - self.stamp_ns) / NANOSECONDS_PER_SECOND
        reset = live & (~self.initialised | (dt > config.reset_gap_s))
        continuing = live & ~reset
        displacement = np.linalg.norm(position_ned - np.nan_to_num(self.measured_position),
                                      axis=1)
        dot = np.abs(np.sum(self.measured_quaternion * quaternion_ned, axis=1))
        angle = 2.0 * np.arccos(np.minimum(1.0, dot))
        jump = continuing & ((displacement > config.max_speed_mps * dt + config.jump_margin_m)
                             | (angle > config.max_angular_rate_radps * dt
                                + config.jump_margin_rad))
        verdict[jump] = code[Verdict.JUMP]
        filtered = continuing & ~jump
        measured = Rotation.from_quat(quaternion_ned)
        if np.any(reset):
            self._initialise(reset, position_ned, measured)
            verdict[reset] = code[Verdict.RESET]
        if np.any(filtered):
            self._filter(filtered, np.where(filtered, dt, 0.0), position_ned, measured)
            verdict[filtered] = code[Verdict.ACCEPTED]
        accepted = reset | filtered
        self.stamp_ns = np.where(accepted, stamp, self.stamp_ns)
        self.measured_position = np.where(accepted[:, None], position_ned,
                                          self.measured_position)
        self.measured_quaternion = np.where(accepted[:, None], quaternion_ned,
                                            self.measured_quaternion)
        self.measured_matrix = np.where(accepted[:, None, None], measured.as_matrix(),
                                        self.measured_matrix)
        self.counts["accepted"] += accepted
        self.counts["resets"] += reset
        self.counts["rejected"] += present & ~accepted
        velocity_ned = self.position[:, 1, :].copy()
        velocity_body = np.einsum("bji,bj->bi", self.measured_matrix, velocity_ned)
        return BatchUpdate(accepted, verdict, self.measured_position.copy(),
                           self.measured_quaternion.copy(), velocity_ned, velocity_body,
                           self.rate.copy())

    def _initialise(self, rows: NDArray[np.bool_], position_ned: Array,
                    measured: Rotation) -> None:
        config = self.config
        self.initialised |= rows
        start = np.zeros((self.batch_size, 2, 3))
        start[:, 0, :] = position_ned
        self.position = np.where(rows[:, None, None], start, self.position)
        self.position_cov = np.where(
            rows[:, None, None], cv_filter.initial_covariance(
                config.position_noise_m**2, config.initial_velocity_std_mps), self.position_cov)
        self.attitude[rows] = measured[rows]
        self.rate = np.where(rows[:, None], 0.0, self.rate)
        self.attitude_cov = np.where(
            rows[:, None, None], cv_filter.initial_covariance(
                config.attitude_noise_rad**2, config.initial_angular_rate_std_radps),
            self.attitude_cov)

    def _filter(self, rows: NDArray[np.bool_], dt: Array, position_ned: Array,
                measured: Rotation) -> None:
        config = self.config
        prior, prior_cov = cv_filter.predict(self.position, self.position_cov, dt,
                                             config.acceleration_psd)
        state, cov = cv_filter.update(prior, prior_cov, position_ned - prior[:, 0, :],
                                      config.position_noise_m**2)
        self.position = np.where(rows[:, None, None], state, self.position)
        self.position_cov = np.where(rows[:, None, None], cov, self.position_cov)
        predicted = self.attitude * Rotation.from_rotvec(self.rate * dt[:, None])
        _, prior_att_cov = cv_filter.predict(np.stack([np.zeros_like(self.rate), self.rate], 1),
                                             self.attitude_cov, dt,
                                             config.angular_acceleration_psd)
        prior_att = np.stack([np.zeros_like(self.rate), self.rate], axis=1)
        innovation = (predicted.inv() * measured).as_rotvec()
        posterior, att_cov = cv_filter.update(prior_att, prior_att_cov, innovation,
                                              config.attitude_noise_rad**2)
        corrected = predicted * Rotation.from_rotvec(posterior[:, 0, :])
        self.attitude[rows] = corrected[rows]
        self.rate = np.where(rows[:, None], posterior[:, 1, :], self.rate)
        self.attitude_cov = np.where(rows[:, None, None], att_cov, self.attitude_cov)
