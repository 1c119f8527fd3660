"""Mocap pose stream → validated NED/FRD pose with estimated velocity and angular rate.

One :class:`MocapPoseEstimator` serves one rigid-body stream. Each sample (stamp, position,
quaternion in the mocap convention) goes through these checks, in order; the first that fails
decides the verdict, is counted, and the filter is left untouched ("reject and hold": the
previous estimate stays, the next accepted sample predicts across the gap):

1. stamp equal to the last accepted stamp → ``DUPLICATE_STAMP``; older → ``OUT_OF_ORDER``;
2. any NaN/Inf in position or quaternion → ``NON_FINITE``;
3. quaternion norm off 1 by more than ``quaternion_norm_tolerance`` (or zero) →
   ``BAD_QUATERNION``; smaller deviations are renormalised and counted (``normalised``);
4. physically impossible jump since the last accepted sample (Δt = stamp gap):
   ‖Δp‖ > v_max·Δt + jump_margin_m or rotation angle > ω_max·Δt + jump_margin_rad →
   ``JUMP`` (marker swap, ghost body).

Dropouts are counted from the stamp gaps between consecutive newest samples received (rejected
ones included, so a rejected sample is not also a dropout): a gap g above 1.5 expected periods
T counts round(g/T) − 1 missing samples. When the gap since the last
accepted sample exceeds ``reset_gap_s`` the filter is re-initialised from the new sample
(velocity and rate zero with their initial standard deviations) and the jump check is skipped
(verdict ``RESET``): after a long gap the last pose says nothing reliable about the new one.

Filters (``cv_filter``): position — the constant-velocity filter on the NED position;
attitude — a multiplicative (error-state) constant-rate filter: prediction
q⁻ = q ⊗ Exp(ω Δt) (body FRD rates), innovation r = Log(q⁻⁻¹ ⊗ q_meas) (body frame),
correction (δθ, ω) ← K r, injection q ← q⁻ ⊗ Exp(δθ). The twist is in the child frame
``base_link_frd`` (REP-105): v_body = R_{N←F}ᵀ v_ned.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from stvtol_mocap_bridge import cv_filter
from stvtol_mocap_bridge.mocap_frames import MocapFrame, mocap_to_ned

NANOSECONDS_PER_SECOND = 1_000_000_000


class Verdict(StrEnum):
    """What happened to one mocap sample."""

    ACCEPTED = "accepted"
    RESET = "reset"  # accepted, filter re-initialised (first sample or after a long gap)
    DUPLICATE_STAMP = "duplicate_stamp"
    OUT_OF_ORDER = "out_of_order"
    NON_FINITE = "non_finite"
    BAD_QUATERNION = "bad_quaternion"
    JUMP = "jump"

    @property
    def accepted(self) -> bool:
        """True for the verdicts that produce an estimate."""
        return self in (Verdict.ACCEPTED, Verdict.RESET)


@dataclass(frozen=True)
class EstimatorConfig:
    """Settings of :class:`MocapPoseEstimator` (units in the names; README has the table)."""

    frame: MocapFrame = MocapFrame.ENU
    expected_rate_hz: float = 200.0
    position_noise_m: float = 0.001
    attitude_noise_rad: float = 0.002
    acceleration_psd: float = 0.3  # m²/s³
    angular_acceleration_psd: float = 3.0  # rad²/s³
    initial_velocity_std_mps: float = 1.0
    initial_angular_rate_std_radps: float = 1.0
    max_speed_mps: float = 15.0
    max_angular_rate_radps: float = 20.0
    jump_margin_m: float = 0.02
    jump_margin_rad: float = 0.05
    quaternion_norm_tolerance: float = 0.01
    reset_gap_s: float = 0.25

    def __post_init__(self) -> None:
        object.__setattr__(self, "frame", MocapFrame(self.frame))
        positive = (
            "expected_rate_hz", "position_noise_m", "attitude_noise_rad", "acceleration_psd",
            "angular_acceleration_psd", "initial_velocity_std_mps",
            "initial_angular_rate_std_radps", "max_speed_mps", "max_angular_rate_radps",
            "reset_gap_s",
        )
        for name in positive:
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"estimator setting '{name}' = {value} must be finite and > 0")
        for name in ("jump_margin_m", "jump_margin_rad", "quaternion_norm_tolerance"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"estimator setting '{name}' = {value} must be finite and >= 0")
        if self.reset_gap_s * self.expected_rate_hz < 2.0:
            raise ValueError(
                f"estimator setting 'reset_gap_s' = {self.reset_gap_s} must span at least two "
                f"expected periods (1/{self.expected_rate_hz} s)"
            )

    @property
    def expected_period_ns(self) -> int:
        """Nominal sample period [ns]."""
        return round(NANOSECONDS_PER_SECOND / self.expected_rate_hz)


@dataclass
class MocapCounters:
    """Running counts of one stream (all reported in the diagnostics)."""

    received: int = 0
    accepted: int = 0
    resets: int = 0
    normalised: int = 0
    dropouts: int = 0  # missing samples inferred from stamp gaps
    gaps: int = 0  # gap events (one gap can miss many samples)
    duplicate_stamp: int = 0
    out_of_order: int = 0
    non_finite: int = 0
    bad_quaternion: int = 0
    jump: int = 0

    @property
    def rejected(self) -> int:
        """All rejected samples."""
        return (self.duplicate_stamp + self.out_of_order + self.non_finite
                + self.bad_quaternion + self.jump)

    def as_dict(self) -> dict[str, int]:
        """Counts by name, plus ``rejected``."""
        values = {f.name: int(getattr(self, f.name)) for f in fields(self)}
        values["rejected"] = self.rejected
        return values


@dataclass(frozen=True)
class PoseEstimate:
    """Bridge output for one accepted sample (NED/FRD, SI units).

    Covariances are 6×6 in the ``nav_msgs/Odometry`` order (x, y, z, rot x, rot y, rot z):
    ``pose_covariance`` of the measured pose (position in NED, attitude error about the body
    axes), ``twist_covariance`` of the body-frame twist from the filters.
    """

    stamp_ns: int
    position_ned: NDArray[np.float64]
    quaternion_frd_ned: NDArray[np.float64]
    filtered_position_ned: NDArray[np.float64]
    filtered_quaternion_frd_ned: NDArray[np.float64]
    velocity_ned: NDArray[np.float64]
    velocity_body: NDArray[np.float64]
    angular_rate_body: NDArray[np.float64]
    pose_covariance: NDArray[np.float64]
    filtered_pose_covariance: NDArray[np.float64]
    twist_covariance: NDArray[np.float64]
    reset: bool


@dataclass
class _FilterState:
    stamp_ns: int
    position: NDArray[np.float64]  # (2, 3): NED position; NED velocity
    position_cov: NDArray[np.float64]  # (2, 2)
    attitude: Rotation  # FRD → NED, filtered
    attitude_state: NDArray[np.float64]  # (2, 3): error angle (0 after injection); body rate
    attitude_cov: NDArray[np.float64]  # (2, 2)
    measured_position: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    measured_quaternion: NDArray[np.float64] = field(
        default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))
    measured_matrix: NDArray[np.float64] = field(default_factory=lambda: np.eye(3))


class MocapPoseEstimator:
    """Validate, convert and filter one mocap pose stream (module docstring)."""

    def __init__(self, config: EstimatorConfig | None = None) -> None:
        self.config = config or EstimatorConfig()
        self.counters = MocapCounters()
        self._state: _FilterState | None = None
        self._last_seen_stamp_ns: int | None = None
        self.last_verdict: Verdict | None = None

    @property
    def last_accepted_stamp_ns(self) -> int | None:
        """Stamp of the last accepted sample, or ``None`` before the first."""
        return None if self._state is None else self._state.stamp_ns

    def update(
        self, stamp_ns: int, position_mocap: ArrayLike, quaternion_mocap_xyzw: ArrayLike
    ) -> tuple[Verdict, PoseEstimate | None]:
        """Process one sample; returns the verdict and, when accepted, the estimate."""
        verdict, estimate = self._process(int(stamp_ns), position_mocap, quaternion_mocap_xyzw)
        self.last_verdict = verdict
        return verdict, estimate

    def _reject(self, verdict: Verdict) -> tuple[Verdict, None]:
        counter = verdict.value
        setattr(self.counters, counter, getattr(self.counters, counter) + 1)
        return verdict, None

    def _process(
        self, stamp_ns: int, position_mocap: ArrayLike, quaternion_mocap_xyzw: ArrayLike
    ) -> tuple[Verdict, PoseEstimate | None]:
        config = self.config
        self.counters.received += 1
        state = self._state
        if state is not None:
            if stamp_ns == state.stamp_ns:
                return self._reject(Verdict.DUPLICATE_STAMP)
            if stamp_ns < state.stamp_ns:
                return self._reject(Verdict.OUT_OF_ORDER)
        if self._last_seen_stamp_ns is not None and stamp_ns > self._last_seen_stamp_ns:
            self._count_dropouts(stamp_ns - self._last_seen_stamp_ns)
        if self._last_seen_stamp_ns is None or stamp_ns > self._last_seen_stamp_ns:
            self._last_seen_stamp_ns = stamp_ns
        position = np.asarray(position_mocap, dtype=float).reshape(3)
        quaternion = np.asarray(quaternion_mocap_xyzw, dtype=float).reshape(4)
        if not (np.all(np.isfinite(position)) and np.all(np.isfinite(quaternion))):
            return self._reject(Verdict.NON_FINITE)
        norm = float(np.linalg.norm(quaternion))
        if norm == 0.0 or abs(norm - 1.0) > config.quaternion_norm_tolerance:
            return self._reject(Verdict.BAD_QUATERNION)
        if abs(norm - 1.0) > 1e-9:
            self.counters.normalised += 1
        position_ned, quaternion_ned = mocap_to_ned(position, quaternion / norm, config.frame)
        measured = Rotation.from_quat(quaternion_ned)

        if state is None:
            return self._initialise(stamp_ns, position_ned, quaternion_ned, measured)
        gap_ns = stamp_ns - state.stamp_ns
        dt = gap_ns / NANOSECONDS_PER_SECOND
        if dt > config.reset_gap_s:
            return self._initialise(stamp_ns, position_ned, quaternion_ned, measured)
        displacement = float(np.linalg.norm(position_ned - state.measured_position))
        # Rotation angle between unit quaternions: 2·arccos|⟨q₁, q₂⟩|.
        rotation_angle = 2.0 * float(np.arccos(min(1.0, abs(float(np.dot(
            state.measured_quaternion, quaternion_ned))))))
        if (displacement > config.max_speed_mps * dt + config.jump_margin_m
                or rotation_angle > config.max_angular_rate_radps * dt + config.jump_margin_rad):
            return self._reject(Verdict.JUMP)
        return self._filter(stamp_ns, dt, position_ned, quaternion_ned, measured)

    def _missing(self, gap_ns: int) -> int:
        period = self.config.expected_period_ns
        return round(gap_ns / period) - 1 if gap_ns > 1.5 * period else 0

    def _count_dropouts(self, gap_ns: int) -> None:
        missing = self._missing(gap_ns)
        if missing > 0:
            self.counters.dropouts += missing
            self.counters.gaps += 1

    def _initialise(
        self, stamp_ns: int, position_ned: NDArray[np.float64],
        quaternion_ned: NDArray[np.float64], measured: Rotation,
    ) -> tuple[Verdict, PoseEstimate]:
        config = self.config
        self.counters.accepted += 1
        self.counters.resets += 1
        self._state = _FilterState(
            stamp_ns=stamp_ns,
            position=np.vstack([position_ned, np.zeros(3)]),
            position_cov=cv_filter.initial_covariance(
                config.position_noise_m**2, config.initial_velocity_std_mps),
            attitude=measured,
            attitude_state=np.zeros((2, 3)),
            attitude_cov=cv_filter.initial_covariance(
                config.attitude_noise_rad**2, config.initial_angular_rate_std_radps),
            measured_position=position_ned,
            measured_quaternion=quaternion_ned,
            measured_matrix=measured.as_matrix(),
        )
        return Verdict.RESET, self._estimate(reset=True)

    def _filter(
        self, stamp_ns: int, dt: float, position_ned: NDArray[np.float64],
        quaternion_ned: NDArray[np.float64], measured: Rotation,
    ) -> tuple[Verdict, PoseEstimate]:
        config = self.config
        state = self._state
        assert state is not None
        # Position: linear constant-velocity filter.
        prior, prior_cov = cv_filter.predict(
            state.position, state.position_cov, dt, config.acceleration_psd)
        state.position, state.position_cov = cv_filter.update(
            prior, prior_cov, position_ned - prior[0], config.position_noise_m**2)
        # Attitude: multiplicative constant-rate filter on the body-frame error angle.
        rate = state.attitude_state[1]
        predicted_attitude = state.attitude * Rotation.from_rotvec(rate * dt)
        # The nominal attitude already carries ω·Δt, so the error-state prior is (0, ω).
        _, prior_att_cov = cv_filter.predict(
            state.attitude_state, state.attitude_cov, dt, config.angular_acceleration_psd)
        prior_att = np.vstack([np.zeros(3), rate])
        innovation = (predicted_attitude.inv() * measured).as_rotvec()
        posterior_att, state.attitude_cov = cv_filter.update(
            prior_att, prior_att_cov, innovation, config.attitude_noise_rad**2)
        state.attitude = predicted_attitude * Rotation.from_rotvec(posterior_att[0])
        state.attitude_state = np.vstack([np.zeros(3), posterior_att[1]])
        state.stamp_ns = stamp_ns
        state.measured_position = position_ned
        state.measured_quaternion = quaternion_ned
        state.measured_matrix = measured.as_matrix()
        self.counters.accepted += 1
        return Verdict.ACCEPTED, self._estimate(reset=False)

    def _estimate(self, reset: bool) -> PoseEstimate:
        config = self.config
        state = self._state
        assert state is not None
        velocity_ned = state.position[1].copy()
        velocity_body = state.measured_matrix.T @ velocity_ned  # R_{N←F}ᵀ v_ned
        pose_cov = np.diag([config.position_noise_m**2] * 3 + [config.attitude_noise_rad**2] * 3)
        filtered_cov = np.diag([state.position_cov[0, 0]] * 3 + [state.attitude_cov[0, 0]] * 3)
        # Isotropic velocity covariance is invariant under the NED → body rotation.
        twist_cov = np.diag([state.position_cov[1, 1]] * 3 + [state.attitude_cov[1, 1]] * 3)
        return PoseEstimate(
            stamp_ns=state.stamp_ns,
            position_ned=state.measured_position.copy(),
            quaternion_frd_ned=state.measured_quaternion.copy(),
            filtered_position_ned=state.position[0].copy(),
            filtered_quaternion_frd_ned=state.attitude.as_quat(canonical=True),
            velocity_ned=velocity_ned,
            velocity_body=velocity_body,
            angular_rate_body=state.attitude_state[1].copy(),
            pose_covariance=pose_cov,
            filtered_pose_covariance=filtered_cov,
            twist_covariance=twist_cov,
            reset=reset,
        )
