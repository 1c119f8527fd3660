"""The bridge's pose estimator over a batch of runs (Monte Carlo campaigns, docs/design.md §2).

:class:`BatchPoseEstimator` runs B independent streams through the bridge's estimator
(``pose_estimator`` docstring: the checks in order, the constant-velocity position filter and the
multiplicative attitude filter) — the compiled rows kernel ``kernels.estimator.update_rows``,
which the single-stream :class:`~stvtol_mocap_bridge.pose_estimator.MocapPoseEstimator` calls at
B = 1, so row i is the stream of run i alone bit for bit. All rows share one sample stamp per
call (the lockstep mocap captures every run at the same tick); a row may be absent (dropped
capture) and each row has its own verdict, filter state and counters. The state of a row that
is absent or rejected is left untouched ("reject and hold").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_mocap_bridge.arrays import kernel_array
from stvtol_mocap_bridge.estimator_config import EstimatorConfig, Verdict
from stvtol_mocap_bridge.kernels import estimator as kernel
from stvtol_mocap_bridge.mocap_frames import frame_maps

Array = NDArray[np.float64]

#: Verdict codes of :attr:`BatchUpdate.verdict` (index into this tuple); -1 = no sample.
VERDICTS: tuple[Verdict, ...] = tuple(Verdict)

#: The counters of :attr:`BatchPoseEstimator.counts` (``rejected``: all rejected samples).
COUNT_NAMES = ("received", "accepted", "resets", "dropouts", "rejected")
_REJECTED = slice(kernel.C_DUPLICATE_STAMP, kernel.C_JUMP + 1)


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
    """B mocap pose streams through the bridge's estimator (module docstring).

    The per-row state is the kernel's (``kernels.estimator``): :attr:`flags` (B, 4) int64,
    :attr:`state` (B, STATE_SIZE) float64 and :attr:`counters` (B, 11) int64.
    """

    def __init__(self, config: EstimatorConfig, batch_size: int) -> None:
        if batch_size < 1:
            raise ValueError(f"batch_size {batch_size} must be ≥ 1")
        b = int(batch_size)
        self.batch_size = b
        self.config = config
        self.flags = np.zeros((b, kernel.FLAGS), dtype=np.int64)
        self.state = kernel.initial_state(b)
        self.counters = np.zeros((b, kernel.COUNTERS), dtype=np.int64)
        self._all_present = np.ones(b, dtype=np.bool_)

    @property
    def config(self) -> EstimatorConfig:
        """The settings; setting them (the bridge's runtime parameters) applies from the next
        sample on."""
        return self._config

    @config.setter
    def config(self, config: EstimatorConfig) -> None:
        self._config = config
        self._constants = config.constants()
        maps = frame_maps(config.frame)
        self._world, self._forward = maps.world, maps.forward

    @property
    def counts(self) -> dict[str, NDArray[np.int64]]:
        """Per-row counts (B,) by name (:data:`COUNT_NAMES`)."""
        c = self.counters
        return {"received": c[:, kernel.C_RECEIVED].copy(),
                "accepted": c[:, kernel.C_ACCEPTED].copy(),
                "resets": c[:, kernel.C_RESETS].copy(),
                "dropouts": c[:, kernel.C_DROPOUTS].copy(),
                "rejected": c[:, _REJECTED].sum(axis=1)}

    def step(self, stamp_ns: int, position_mocap: ArrayLike, quaternion_mocap_xyzw: ArrayLike,
             present: ArrayLike | None = None) -> NDArray[np.int64]:
        """Process one sample per row (module docstring); returns the (B,) verdict codes
        (index into :data:`VERDICTS`, -1 where ``present`` is False) and updates the state."""
        b = self.batch_size
        positions = kernel_array(position_mocap, (b, 3))
        quaternions = kernel_array(quaternion_mocap_xyzw, (b, 4))
        rows_present = (self._all_present if present is None
                        else kernel_array(present, (b,), np.bool_))
        verdicts = np.empty(b, dtype=np.int64)
        kernel.update_rows(self._constants, self._world, self._forward, int(stamp_ns),
                           positions, quaternions, rows_present, self.flags, self.state,
                           self.counters, verdicts)
        return verdicts

    def update(self, stamp_ns: int, position_mocap: ArrayLike, quaternion_mocap_xyzw: ArrayLike,
               present: ArrayLike | None = None) -> BatchUpdate:
        """Process one sample per row (positions (B, 3), quaternions (B, 4) in the mocap
        convention, all stamped ``stamp_ns``); rows with ``present`` False got no sample."""
        verdicts = self.step(stamp_ns, position_mocap, quaternion_mocap_xyzw, present)
        accepted = (verdicts == kernel.ACCEPTED) | (verdicts == kernel.RESET)
        state = self.state
        return BatchUpdate(
            accepted, verdicts,
            state[:, _span(kernel.MEASURED_POSITION, 3)].copy(),
            state[:, _span(kernel.MEASURED_QUATERNION, 4)].copy(),
            state[:, _span(kernel.POSITION_FILTER + kernel.RATE_OFFSET, 3)].copy(),
            state[:, _span(kernel.VELOCITY_BODY, 3)].copy(),
            state[:, _span(kernel.ATTITUDE_FILTER + kernel.RATE_OFFSET, 3)].copy())


def _span(start: int, width: int) -> slice:
    return slice(start, start + width)

