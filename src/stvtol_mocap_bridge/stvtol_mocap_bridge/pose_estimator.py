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

Speed: a sample is handled in Python floats (validation, frame maps, the filters'
:class:`~stvtol_mocap_bridge.cv_filter.AxesFilter`, the closed-form quaternion product); scipy's
``Rotation`` does the rotation maps in two two-row ``Rotation`` objects per sample — Log of the
innovation with R_{N←F} of the measurement (``as_rotvec``, ``as_matrix``), and Exp of the
correction δθ with Exp(ω⁺Δt) of the next prediction (``from_rotvec``; the next sample uses it
when its gap equals this one, as in lockstep, and builds its own otherwise) — where the
straightforward composition of ``Rotation`` objects takes nine (≈ 0.1 ms).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from stvtol_mocap_bridge.cv_filter import AxesFilter
from stvtol_mocap_bridge.mocap_frames import (
    MocapFrame,
    mocap_to_ned_components,
    normalised_quaternion,
    quaternion_product,
)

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
    position: AxesFilter  # NED position; NED velocity
    attitude: tuple[float, float, float, float]  # FRD → NED (x, y, z, w), filtered, unit
    attitude_filter: AxesFilter  # error angle (0 after injection); body FRD rate
    measured_position: tuple[float, float, float]  # NED [m]
    measured_quaternion: tuple[float, float, float, float]  # FRD → NED, canonical
    measured_matrix: list[list[float]]  # R_{N←F} of the measured quaternion
    #: (Δt, Exp(ω Δt)) for the next prediction, computed with the last injection on the guess
    #: that the next gap equals the last one (always so in lockstep); None after a (re)start.
    next_rate_step: tuple[float, list[float]] | None = None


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
        position = np.asarray(position_mocap, dtype=float).reshape(3).tolist()
        quaternion = np.asarray(quaternion_mocap_xyzw, dtype=float).reshape(4).tolist()
        if not all(map(math.isfinite, position + quaternion)):
            return self._reject(Verdict.NON_FINITE)
        x, y, z, w = quaternion
        norm = math.sqrt(x * x + y * y + z * z + w * w)
        if norm == 0.0 or abs(norm - 1.0) > config.quaternion_norm_tolerance:
            return self._reject(Verdict.BAD_QUATERNION)
        if abs(norm - 1.0) > 1e-9:
            self.counters.normalised += 1
        position_ned, quaternion_ned = mocap_to_ned_components(
            position, [c / norm for c in quaternion], config.frame)

        if state is None:
            return self._initialise(stamp_ns, position_ned, quaternion_ned)
        gap_ns = stamp_ns - state.stamp_ns
        dt = gap_ns / NANOSECONDS_PER_SECOND
        if dt > config.reset_gap_s:
            return self._initialise(stamp_ns, position_ned, quaternion_ned)
        displacement = math.sqrt(sum((a - b) ** 2 for a, b in zip(
            position_ned, state.measured_position, strict=True)))
        # Rotation angle between unit quaternions: 2·arccos|⟨q₁, q₂⟩|.
        dot = sum(a * b for a, b in zip(state.measured_quaternion, quaternion_ned, strict=True))
        rotation_angle = 2.0 * math.acos(min(1.0, abs(dot)))
        if (displacement > config.max_speed_mps * dt + config.jump_margin_m
                or rotation_angle > config.max_angular_rate_radps * dt + config.jump_margin_rad):
            return self._reject(Verdict.JUMP)
        return self._filter(stamp_ns, dt, position_ned, quaternion_ned)

    def _missing(self, gap_ns: int) -> int:
        period = self.config.expected_period_ns
        return round(gap_ns / period) - 1 if gap_ns > 1.5 * period else 0

    def _count_dropouts(self, gap_ns: int) -> None:
        missing = self._missing(gap_ns)
        if missing > 0:
            self.counters.dropouts += missing
            self.counters.gaps += 1

    def _initialise(
        self, stamp_ns: int, position_ned: tuple[float, float, float],
        quaternion_ned: tuple[float, float, float, float],
    ) -> tuple[Verdict, PoseEstimate]:
        config = self.config
        self.counters.accepted += 1
        self.counters.resets += 1
        measured = Rotation.from_quat(quaternion_ned)
        self._state = _FilterState(
            stamp_ns=stamp_ns,
            position=AxesFilter(position_ned, config.position_noise_m**2,
                                config.initial_velocity_std_mps),
            attitude=tuple(measured.as_quat().tolist()),  # type: ignore[arg-type]
            attitude_filter=AxesFilter((0.0, 0.0, 0.0), config.attitude_noise_rad**2,
                                       config.initial_angular_rate_std_radps),
            measured_position=position_ned,
            measured_quaternion=quaternion_ned,
            measured_matrix=measured.as_matrix().tolist(),
        )
        return Verdict.RESET, self._estimate(reset=True)

    def _filter(
        self, stamp_ns: int, dt: float, position_ned: tuple[float, float, float],
        quaternion_ned: tuple[float, float, float, float],
    ) -> tuple[Verdict, PoseEstimate]:
        config = self.config
        state = self._state
        assert state is not None
        # Position: linear constant-velocity filter.
        position = state.position
        position.predict(dt, config.acceleration_psd)
        position.update([z - v for z, v in zip(position_ned, position.value, strict=True)],
                        config.position_noise_m**2)
        # Attitude: multiplicative constant-rate filter on the body-frame error angle.
        # q⁻ = q ⊗ Exp(ω Δt), normalised as scipy's composition is.
        attitude = state.attitude_filter
        if state.next_rate_step is not None and state.next_rate_step[0] == dt:
            rate_step = state.next_rate_step[1]
        else:
            rate_step = Rotation.from_rotvec([r * dt for r in attitude.rate]).as_quat().tolist()
        predicted = normalised_quaternion(quaternion_product(state.attitude, rate_step))
        # The nominal attitude already carries ω·Δt, so the error-state prior is (0, ω).
        attitude.predict(dt, config.angular_acceleration_psd)
        attitude.value = [0.0, 0.0, 0.0]
        # r = Log(q⁻⁻¹ ⊗ q_meas) (q⁻ is unit: q⁻⁻¹ = (−x, −y, −z, w)); the measured R_{N←F} from
        # the same two-row Rotation.
        x, y, z, w = predicted
        rotations = Rotation.from_quat(
            [quaternion_product((-x, -y, -z, w), quaternion_ned), quaternion_ned])
        innovation = rotations.as_rotvec()[0].tolist()
        attitude.update(innovation, config.attitude_noise_rad**2)
        # q ← q⁻ ⊗ Exp(δθ); the error angle is 0 again after the injection. The same two-row
        # Rotation gives Exp(ω⁺ Δt) for the next sample (used if its gap is Δt too).
        correction, next_rate_step = Rotation.from_rotvec(
            [attitude.value, [r * dt for r in attitude.rate]]).as_quat().tolist()
        state.next_rate_step = (dt, next_rate_step)
        state.attitude = normalised_quaternion(quaternion_product(predicted, correction))
        attitude.value = [0.0, 0.0, 0.0]
        state.stamp_ns = stamp_ns
        state.measured_position = position_ned
        state.measured_quaternion = quaternion_ned
        state.measured_matrix = rotations.as_matrix()[1].tolist()
        self.counters.accepted += 1
        return Verdict.ACCEPTED, self._estimate(reset=False)

    def _estimate(self, reset: bool) -> PoseEstimate:
        config = self.config
        state = self._state
        assert state is not None
        position, attitude = state.position, state.attitude_filter
        velocity_ned = position.rate
        # R_{N←F}ᵀ v_ned: column j of R dotted with v.
        velocity_body = [sum(row[j] * v for row, v in zip(state.measured_matrix, velocity_ned,
                                                          strict=True)) for j in range(3)]
        measured_variances = [config.position_noise_m**2] * 3 + [config.attitude_noise_rad**2] * 3
        # Isotropic velocity covariance is invariant under the NED → body rotation.
        return PoseEstimate(
            stamp_ns=state.stamp_ns,
            position_ned=np.array(state.measured_position),
            quaternion_frd_ned=np.array(state.measured_quaternion),
            filtered_position_ned=np.array(position.value),
            filtered_quaternion_frd_ned=np.array(_scipy_canonical(state.attitude)),
            velocity_ned=np.array(velocity_ned),
            velocity_body=np.array(velocity_body),
            angular_rate_body=np.array(attitude.rate),
            pose_covariance=_diagonal(measured_variances),
            filtered_pose_covariance=_diagonal([position.p_vv] * 3 + [attitude.p_vv] * 3),
            twist_covariance=_diagonal([position.p_rr] * 3 + [attitude.p_rr] * 3),
            reset=reset,
        )


def _diagonal(values: Sequence[float]) -> NDArray[np.float64]:
    """diag(values) as a fresh 6×6 array."""
    matrix = np.zeros((6, 6))
    matrix.flat[::7] = values
    return matrix


def _scipy_canonical(q: Sequence[float]) -> tuple[float, ...]:
    """q or −q, whichever scipy's ``as_quat(canonical=True)`` returns: −q when w < 0, or when
    w = 0 and the first nonzero of x, y, z is negative."""
    x, y, z, w = q
    first_nonzero = next((c for c in (w, x, y, z) if c != 0.0), 0.0)
    return tuple(-c for c in q) if first_nonzero < 0.0 else tuple(q)
