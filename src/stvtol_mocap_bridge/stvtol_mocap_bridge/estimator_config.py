"""Settings and verdicts of the bridge's pose estimator (rules: ``pose_estimator`` docstring).

Shared by the single-stream :class:`~stvtol_mocap_bridge.pose_estimator.MocapPoseEstimator` and
the batch :class:`~stvtol_mocap_bridge.batch_estimator.BatchPoseEstimator`, which run the same
compiled kernel (``kernels.estimator``); the settings are validated here, in Python, with
messages that name the key.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from stvtol_mocap_bridge.kernels.estimator import EstimatorConstants
from stvtol_mocap_bridge.mocap_frames import MocapFrame

NANOSECONDS_PER_SECOND = 1_000_000_000


class Verdict(StrEnum):
    """What happened to one mocap sample; the kernel's verdict code is the index in this order
    (``kernels.estimator``: ACCEPTED = 0 … JUMP = 6)."""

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
    """Settings of the bridge's estimator, single-stream and batch (units in the names; README
    has the table)."""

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

    def constants(self) -> EstimatorConstants:
        """The numbers the estimator kernel uses (variances squared here, once)."""
        return EstimatorConstants(
            position_variance=float(self.position_noise_m) ** 2,
            attitude_variance=float(self.attitude_noise_rad) ** 2,
            acceleration_psd=float(self.acceleration_psd),
            angular_acceleration_psd=float(self.angular_acceleration_psd),
            initial_velocity_variance=float(self.initial_velocity_std_mps) ** 2,
            initial_angular_rate_variance=float(self.initial_angular_rate_std_radps) ** 2,
            max_speed_mps=float(self.max_speed_mps),
            max_angular_rate_radps=float(self.max_angular_rate_radps),
            jump_margin_m=float(self.jump_margin_m),
            jump_margin_rad=float(self.jump_margin_rad),
            quaternion_norm_tolerance=float(self.quaternion_norm_tolerance),
            reset_gap_s=float(self.reset_gap_s),
            expected_period_ns=int(self.expected_period_ns),
        )

