"""Mocap emulator core: timing, noise statistics, faults, seeding and batch equivalence."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stvtol_common.frames import pitch_to_quaternion
from stvtol_mocap_bridge.emulator_core import (
    EmulatorConfig,
    MocapEmulator,
    dropout_windows_from_flat,
)
from stvtol_mocap_bridge.mocap_frames import mocap_to_ned

PERIOD_NS = 5_000_000
HOVER = pitch_to_quaternion(np.pi / 2)
POSITION = np.array([0.5, -0.2, -1.0])


def run(config, seeds, ticks, position=POSITION, quaternion=HOVER):
    emulator = MocapEmulator(config, seeds)
    released = []
    for k in range(ticks):
        for sample in emulator.step(k, k * PERIOD_NS, position, quaternion):
            released.append((k, sample))
    return released


def test_rate_divisor_and_latency_in_ticks():
    released = run(EmulatorConfig(rate_divisor=4, latency_ticks=3), 0, 40)
    ticks = [k for k, _ in released]
    captures = [s.capture_tick for _, s in released]
    assert captures == list(range(0, 37, 4))
    assert ticks == [c + 3 for c in captures]  # at tick k the capture of tick k − 3
    assert [s.stamp_ns for _, s in released] == [c * PERIOD_NS for c in captures]


def test_noise_free_capture_converts_back_exactly():
    config = EmulatorConfig(frame="yup", position_noise_m=0.0, attitude_noise_rad=0.0)
    (_, sample), = run(config, 0, 1)
    p, q = mocap_to_ned(sample.position[0], sample.quaternion_xyzw[0], "yup")
    np.testing.assert_allclose(p, POSITION, atol=1e-12)
    assert abs(np.dot(q, HOVER)) == pytest.approx(1.0, abs=1e-12)


def test_noise_statistics_match_the_settings():
    # A batch of 40 seeded runs × 100 captures × 3 axes: the sample std has a relative standard
    # error ≈ 0.6 %; tolerance 4 %.
    config = EmulatorConfig(position_noise_m=0.001, attitude_noise_rad=0.002)
    released = run(config, list(range(40)), 100)
    positions, quaternions = zip(*(mocap_to_ned(s.position, s.quaternion_xyzw, "enu")
                                   for _, s in released), strict=True)
    errors = np.concatenate(positions) - POSITION
    assert np.std(errors) == pytest.approx(0.001, rel=0.04)
    assert np.all(np.abs(np.mean(errors, axis=0)) < 4 * 0.001 / np.sqrt(len(errors)))
    attitudes = Rotation.from_quat(np.concatenate(quaternions))
    body_errors = (Rotation.from_quat(HOVER).inv() * attitudes).as_rotvec()
    assert np.std(body_errors) == pytest.approx(0.002, rel=0.04)


def test_same_seed_same_stream_and_batch_row_equals_single_run():
    config = EmulatorConfig(dropout_probability=0.1, outlier_probability=0.05,
                            latency_ticks=2, rate_divisor=2)
    batch = run(config, [11, 12, 13], 200)
    for row, seed in enumerate([11, 12, 13]):
        single = run(config, seed, 200)
        assert len(single) == len(batch)
        for (_, a), (_, b) in zip(single, batch, strict=True):
            np.testing.assert_array_equal(a.position[0], b.position[row])
            np.testing.assert_array_equal(a.quaternion_xyzw[0], b.quaternion_xyzw[row])
            assert a.delivered[0] == b.delivered[row] and a.outlier[0] == b.outlier[row]
    other = run(config, 99, 200)
    assert not np.array_equal(other[0][1].position[0], batch[0][1].position[0])


def test_scheduled_dropout_window_and_random_dropout_rate():
    config = EmulatorConfig(dropout_windows_s=((0.5, 1.0),))
    released = run(config, 0, 400)
    for _, s in released:
        inside = 500_000_000 <= s.stamp_ns < 1_000_000_000
        assert s.delivered[0] == (not inside)
    # Random: 40 runs × 100 captures at p = 0.2; binomial std = √(n p (1−p)) ≈ 25; 4 std.
    released = run(EmulatorConfig(dropout_probability=0.2), list(range(40)), 100)
    dropped = sum(int(np.sum(~s.delivered)) for _, s in released)
    assert abs(dropped - 800) < 4 * np.sqrt(4000 * 0.2 * 0.8)


def test_outliers_scheduled_and_random():
    config = EmulatorConfig(position_noise_m=0.0, outlier_times_s=(0.1, 0.1025),
                            outlier_magnitude_m=0.3)
    released = run(config, 0, 100)
    flagged = [s.capture_tick for _, s in released if s.outlier[0]]
    assert flagged == [20, 21]  # first capture at or after each time
    for _, s in released:
        p, _ = mocap_to_ned(s.position[0], s.quaternion_xyzw[0], "enu")
        offset = np.linalg.norm(p - POSITION)
        assert offset == pytest.approx(0.3 if s.outlier[0] else 0.0, abs=1e-12)
    released = run(EmulatorConfig(outlier_probability=0.1), list(range(20)), 100)
    outliers = sum(int(np.sum(s.outlier)) for _, s in released)
    assert abs(outliers - 200) < 4 * np.sqrt(2000 * 0.1 * 0.9)


def test_flat_dropout_windows():
    assert dropout_windows_from_flat([0.0, 0.0]) == ()
    assert dropout_windows_from_flat([1.0, 2.0, 3.0, 3.5]) == ((1.0, 2.0), (3.0, 3.5))
    with pytest.raises(ValueError, match="pairs"):
        dropout_windows_from_flat([1.0, 2.0, 3.0])


@pytest.mark.parametrize(
    ("key", "value"),
    [("rate_divisor", 0), ("latency_ticks", -1), ("position_noise_m", -0.1),
     ("dropout_probability", 1.5), ("outlier_probability", -0.1),
     ("dropout_windows_s", ((2.0, 1.0),))],
)
def test_invalid_settings_name_the_key(key, value):
    with pytest.raises(ValueError, match=key):
        EmulatorConfig(**{key: value})


@pytest.mark.parametrize("bad", [0.0, np.nan, np.inf])
@pytest.mark.parametrize("seeds", [0, [0, 1]])
def test_a_zero_nan_or_inf_true_attitude_is_refused(bad, seeds):
    """As scipy's Rotation.from_quat refused it on the array path: a clear ValueError, not NaN
    samples."""
    quaternion = np.array([0.0, 0.0, 0.0, 0.0]) if bad == 0.0 else np.array([bad, 0.0, 0.0, 1.0])
    if seeds != 0:
        quaternion = np.stack([HOVER, quaternion])
    emulator = MocapEmulator(EmulatorConfig(), seeds)
    with pytest.raises(ValueError, match="quaternion"):
        emulator.step(0, 0, POSITION, quaternion)


def test_capture_draws_are_numpys_own_stream() -> None:
    """The compiled draw gives, per capture, the 9 normals and 2 uniforms NumPy's Generator
    gives for standard_normal(9) then random(2), and leaves the generator where NumPy would."""
    from stvtol_mocap_bridge.kernels.emulator import draw_captures

    compiled, reference = np.random.default_rng(11), np.random.default_rng(11)
    normals, uniforms = np.empty((50, 9)), np.empty((50, 2))
    draw_captures(compiled, normals, uniforms)
    for c in range(50):
        assert np.array_equal(normals[c], reference.standard_normal(9))
        assert np.array_equal(uniforms[c], reference.random(2))
    assert compiled.random() == reference.random()


def test_a_chunk_of_captures_plans_what_captures_one_by_one_plan() -> None:
    """plan_captures over a chunk (the batch engine's path) equals plan_capture per capture:
    the same variates per row and the same dropout/outlier schedule."""
    config = EmulatorConfig(dropout_windows_s=((0.02, 0.04),), outlier_times_s=(0.03, 0.06))
    stamps = [i * 5_000_000 for i in range(20)]
    chunk, single = MocapEmulator(config, [3, 4, 5]), MocapEmulator(config, [3, 4, 5])
    normals, uniforms, drop, outlier = chunk.plan_captures(stamps)
    for c, stamp in enumerate(stamps):
        n, u, d, o = single.plan_capture(stamp)
        assert np.array_equal(normals[c], n) and np.array_equal(uniforms[c], u)
        assert (drop[c], outlier[c]) == (d, o)
    assert drop.any() and outlier.sum() == 2
