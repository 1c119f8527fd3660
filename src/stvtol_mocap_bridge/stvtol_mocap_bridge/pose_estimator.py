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

One implementation: the checks, the frame map and both filters are the compiled kernel
``kernels.estimator.update_row``; this class is :class:`~stvtol_mocap_bridge.batch_estimator.
BatchPoseEstimator` at B = 1 (the campaigns' batch rows equal this stream bit for bit), with the
verdicts, counters and estimate in Python objects for the node.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_common.compiled import Specialised
from stvtol_mocap_bridge.batch_estimator import VERDICTS, BatchPoseEstimator
from stvtol_mocap_bridge.estimator_config import (
    NANOSECONDS_PER_SECOND,
    EstimatorConfig,
    Verdict,
)
from stvtol_mocap_bridge.kernels import estimator as kernel
from stvtol_mocap_bridge.kernels.quaternion import scipy_canonical

__all__ = ["NANOSECONDS_PER_SECOND", "EstimatorConfig", "MocapCounters", "MocapPoseEstimator",
           "PoseEstimate", "Verdict"]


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


#: Offsets in the kernel state of the filtered pose's and the twist's diagonal variances:
#: p_vv then p_rr of the position filter (×3) and of the attitude filter (×3).
_FILTER_VARIANCES = np.array(
    [[kernel.POSITION_FILTER + kernel.P_VV_OFFSET] * 3 + [kernel.ATTITUDE_FILTER
                                                        + kernel.P_VV_OFFSET] * 3,
     [kernel.POSITION_FILTER + kernel.P_RR_OFFSET] * 3 + [kernel.ATTITUDE_FILTER
                                                        + kernel.P_RR_OFFSET] * 3])


#: The stamps the kernel's int64 takes [ns].
_INT64_MIN, _INT64_MAX = -(2**63), 2**63 - 1


class MocapPoseEstimator:
    """Validate, convert and filter one mocap pose stream (module docstring)."""

    def __init__(self, config: EstimatorConfig | None = None) -> None:
        self._batch = BatchPoseEstimator(config or EstimatorConfig(), 1)
        self.last_verdict: Verdict | None = None
        # The kernel's per-sample input rows and verdict; the kernel through the
        # specialisation of its arguments, looked up again when the settings' objects among
        # them are replaced (``_kernel_objects``: those of the last lookup).
        self._rows = (np.empty((1, 3)), np.empty((1, 4)), np.empty(1, dtype=np.int64))
        self._kernel = Specialised(kernel.update_rows)
        self._kernel_objects: tuple = ()

    @property
    def config(self) -> EstimatorConfig:
        """The settings; setting them (the bridge's runtime parameters) applies from the next
        sample on."""
        return self._batch.config

    @config.setter
    def config(self, config: EstimatorConfig) -> None:
        self._batch.config = config

    @property
    def counters(self) -> MocapCounters:
        """The stream's running counts (a snapshot)."""
        return MocapCounters(*self._batch.counters[0].tolist())

    @property
    def last_accepted_stamp_ns(self) -> int | None:
        """Stamp of the last accepted sample, or ``None`` before the first."""
        flags = self._batch.flags[0]
        return int(flags[kernel.F_STAMP]) if flags[kernel.F_INITIALISED] else None

    def update(
        self, stamp_ns: int, position_mocap: ArrayLike, quaternion_mocap_xyzw: ArrayLike
    ) -> tuple[Verdict, PoseEstimate | None]:
        """Process one sample; returns the verdict and, when accepted, the estimate."""
        verdict = self.step(stamp_ns, position_mocap, quaternion_mocap_xyzw)
        if not verdict.accepted:
            return verdict, None
        return verdict, self._estimate(reset=verdict is Verdict.RESET)

    def step(self, stamp_ns: int, position_mocap: ArrayLike,
             quaternion_mocap_xyzw: ArrayLike) -> Verdict:
        """:meth:`update` without building the estimate: the verdict. After an accepted sample
        :meth:`odometry_values` reads what the bridge publishes of it."""
        batch = self._batch
        positions, quaternions, verdicts = self._rows
        positions[...] = np.asarray(position_mocap, dtype=np.float64).reshape(1, 3)
        quaternions[...] = np.asarray(quaternion_mocap_xyzw, dtype=np.float64).reshape(1, 4)
        arguments = (batch._constants, batch._world, batch._forward, int(stamp_ns), positions,
                     quaternions, batch._all_present, batch.flags, batch.state, batch.counters,
                     verdicts)
        objects = arguments[:3] + arguments[6:10]  # the others are this estimator's own
        known = self._kernel_objects
        if not (len(known) == len(objects) and all(map(operator.is_, known, objects))):
            self._kernel_objects = objects
            self._kernel.forget()
        if _INT64_MIN <= arguments[3] <= _INT64_MAX:
            self._kernel(*arguments)
        else:  # a stamp the int64 specialisation cannot take: the dispatcher types it
            kernel.update_rows(*arguments)
        verdict = VERDICTS[int(verdicts[0])]
        self.last_verdict = verdict
        return verdict

    def odometry_values(self, filtered: bool) -> tuple[list[float], list[float], list[float],
                                                      list[float], NDArray[np.float64],
                                                      NDArray[np.float64]]:
        """The last accepted sample's odometry, as :class:`PoseEstimate` has it: the measured
        (``filtered`` False) or filtered position [m] and quaternion FRD→NED (x, y, z, w), the
        body velocity [m/s] and rates [rad/s] as floats; that pose's covariance and the twist
        covariance, 36 values each (6×6 row-major)."""
        row = self._batch.state[0]
        covariances = self._covariances(row)
        rate = kernel.ATTITUDE_FILTER + kernel.RATE_OFFSET
        if filtered:
            position = row[kernel.POSITION_FILTER:kernel.POSITION_FILTER + 3].tolist()
            quaternion = list(self._filtered_attitude(row))
            pose_covariance = covariances[1]
        else:
            position = row[kernel.MEASURED_POSITION:kernel.MEASURED_POSITION + 3].tolist()
            quaternion = row[kernel.MEASURED_QUATERNION:kernel.MEASURED_QUATERNION + 4].tolist()
            pose_covariance = covariances[0]
        return (position, quaternion, row[kernel.VELOCITY_BODY:kernel.VELOCITY_BODY + 3].tolist(),
                row[rate:rate + 3].tolist(), pose_covariance, covariances[2])

    def _covariances(self, row: NDArray[np.float64]) -> NDArray[np.float64]:
        """(3, 36): the measured pose's, the filtered pose's and the twist's covariance (6×6
        row-major, diagonal) of a state row. The isotropic velocity covariance is invariant
        under the NED → body rotation."""
        constants = self._batch._constants
        covariances = np.zeros((3, 36))
        covariances[0, ::7] = ((constants.position_variance,) * 3
                               + (constants.attitude_variance,) * 3)
        covariances[1:, ::7] = row[_FILTER_VARIANCES]
        return covariances

    @staticmethod
    def _filtered_attitude(row: NDArray[np.float64]) -> tuple[float, float, float, float]:
        """The filtered attitude of a state row in scipy's canonical form."""
        return scipy_canonical(tuple(row[kernel.ATTITUDE:kernel.ATTITUDE + 4].tolist()))

    def _estimate(self, reset: bool) -> PoseEstimate:
        row = self._batch.state[0].copy()  # the estimate's arrays are views of this copy
        position_filter = row[kernel.POSITION_FILTER:kernel.POSITION_FILTER + 9]
        attitude_filter = row[kernel.ATTITUDE_FILTER:kernel.ATTITUDE_FILTER + 9]
        rate = kernel.RATE_OFFSET
        pose_covariance, filtered_pose_covariance, twist_covariance = (
            self._covariances(row).reshape(3, 6, 6))
        return PoseEstimate(
            stamp_ns=int(self._batch.flags[0, kernel.F_STAMP]),
            position_ned=row[kernel.MEASURED_POSITION:kernel.MEASURED_POSITION + 3],
            quaternion_frd_ned=row[kernel.MEASURED_QUATERNION:kernel.MEASURED_QUATERNION + 4],
            filtered_position_ned=position_filter[:3],
            filtered_quaternion_frd_ned=np.array(self._filtered_attitude(row)),
            velocity_ned=position_filter[rate:rate + 3],
            velocity_body=row[kernel.VELOCITY_BODY:kernel.VELOCITY_BODY + 3],
            angular_rate_body=attitude_filter[rate:rate + 3],
            pose_covariance=pose_covariance,
            filtered_pose_covariance=filtered_pose_covariance,
            twist_covariance=twist_covariance,
            reset=reset,
        )
