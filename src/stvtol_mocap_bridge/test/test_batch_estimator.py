"""The batched bridge estimator equals the single-stream estimator row by row, bit for bit."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from stvtol_mocap_bridge.batch_estimator import VERDICTS, BatchPoseEstimator
from stvtol_mocap_bridge.emulator_core import EmulatorConfig, MocapEmulator
from stvtol_mocap_bridge.pose_estimator import EstimatorConfig, MocapPoseEstimator


def test_batch_rows_match_single_estimators_with_dropouts_outliers_and_resets():
    rows = 4
    config = EstimatorConfig()
    emulator = MocapEmulator(EmulatorConfig(
        latency_ticks=1, dropout_probability=0.05, outlier_probability=0.02,
        dropout_windows_s=((0.5, 0.9),)), list(range(rows)))
    batch = BatchPoseEstimator(config, rows)
    singles = [MocapPoseEstimator(config) for _ in range(rows)]
    verdicts = set()
    for k in range(300):
        t = k * 0.005
        position = np.array([[np.sin(t + i), 0.1 * i, -1.0 + 0.2 * np.cos(2 * t)]
                             for i in range(rows)])
        attitude = Rotation.from_euler("y", [[1.5 + 0.1 * np.sin(3 * t + i)]
                                             for i in range(rows)]).as_quat()
        for sample in emulator.step(k, k * 5_000_000, position, attitude):
            out = batch.update(sample.stamp_ns, sample.position, sample.quaternion_xyzw,
                               sample.delivered)
            for i in range(rows):
                if not sample.delivered[i]:
                    assert out.verdict[i] == -1
                    continue
                verdict, estimate = singles[i].update(sample.stamp_ns, sample.position[i],
                                                      sample.quaternion_xyzw[i])
                assert VERDICTS[out.verdict[i]] == verdict
                verdicts.add(verdict.value)
                assert out.accepted[i] == (estimate is not None)
                if estimate is not None:
                    # One kernel for the batch and the single stream: equal bit for bit.
                    for a, b in ((estimate.position_ned, out.position_ned[i]),
                                 (estimate.velocity_ned, out.velocity_ned[i]),
                                 (estimate.velocity_body, out.velocity_body[i]),
                                 (estimate.angular_rate_body, out.angular_rate_body[i]),
                                 (estimate.quaternion_frd_ned, out.quaternion_frd_ned[i])):
                        assert np.array_equal(a, b)
    # The scenario exercised the reset (after the 0.4 s window), jump and normal paths.
    assert {"accepted", "reset", "jump"} <= verdicts
    for i, single in enumerate(singles):
        counters = single.counters
        for name in ("received", "accepted", "resets", "dropouts", "rejected"):
            assert batch.counts[name][i] == getattr(counters, name), name
