"""Pose estimator: velocity accuracy under the emulator's noise, every bad-input case."""

from __future__ import annotations

import numpy as np
import pytest
from mocap_reference import ReferenceEstimator
from scipy.spatial.transform import Rotation

from stvtol_common.frames import pitch_to_quaternion
from stvtol_mocap_bridge import cv_filter
from stvtol_mocap_bridge.emulator_core import EmulatorConfig, MocapEmulator
from stvtol_mocap_bridge.mocap_frames import ned_to_mocap
from stvtol_mocap_bridge.pose_estimator import EstimatorConfig, MocapPoseEstimator, Verdict

PERIOD_NS = 5_000_000  # 200 Hz
DT = PERIOD_NS / 1e9
HOVER = pitch_to_quaternion(np.pi / 2)


def trajectory(t):
    """Hover manoeuvre: position, NED velocity, attitude, body rate (peak accel ≈ 2 m/s²)."""
    position = np.array([0.2 * np.sin(np.pi * t), 0.1 * np.cos(0.7 * t),
                         -1.0 + 0.1 * np.sin(2.0 * t)])
    velocity = np.array([0.2 * np.pi * np.cos(np.pi * t), -0.07 * np.sin(0.7 * t),
                         0.2 * np.cos(2.0 * t)])
    pitch = np.pi / 2 + 0.1 * np.sin(3.0 * t)
    rate = np.array([0.0, 0.3 * np.cos(3.0 * t), 0.0])
    return position, velocity, pitch_to_quaternion(pitch), rate


def clean_sample(k, position_ned, quaternion=HOVER, frame="enu"):
    p, q = ned_to_mocap(position_ned, quaternion, frame)
    return k * PERIOD_NS, p, q


def feed_line(estimator, ticks, velocity=(0.4, 0.0, -0.2)):
    """Feed clean samples of a constant-velocity hover line; returns the last estimate."""
    estimate = None
    for k in ticks:
        verdict, estimate = estimator.update(*clean_sample(k, np.array(velocity) * k * DT))
        assert verdict.accepted
    return estimate


@pytest.mark.parametrize("frame", ["enu", "yup"])
def test_velocity_error_under_emulator_noise_is_within_bound(frame):
    # Emulator noise σ_p = 1 mm, σ_θ = 2 mrad at 200 Hz, seed 3, 12 s. Stated bounds (RMS per
    # axis after 1 s): velocity ≤ 0.05 m/s (noise alone ≈ 0.034 m/s plus the lag of a
    # ≤ 2 m/s² manoeuvre ≈ 0.014 s·a), body rate ≤ 0.13 rad/s (noise alone ≈ 0.097 rad/s).
    emulator = MocapEmulator(EmulatorConfig(frame=frame), seeds=3)
    estimator = MocapPoseEstimator(EstimatorConfig(frame=frame))
    velocity_errors, rate_errors, fd_errors = [], [], []
    previous = None
    for k in range(2400):
        position, velocity, quaternion, rate = trajectory(k * DT)
        for sample in emulator.step(k, k * PERIOD_NS, position, quaternion):
            verdict, estimate = estimator.update(
                sample.stamp_ns, sample.position[0], sample.quaternion_xyzw[0])
            assert verdict.accepted
            if previous is not None and k >= 200:
                velocity_errors.append(estimate.velocity_ned - velocity)
                rate_errors.append(estimate.angular_rate_body - rate)
                fd_errors.append((estimate.position_ned - previous) / DT - velocity)
            previous = estimate.position_ned
    velocity_rms = np.sqrt(np.mean(np.square(velocity_errors), axis=0))
    rate_rms = np.sqrt(np.mean(np.square(rate_errors), axis=0))
    fd_rms = np.sqrt(np.mean(np.square(fd_errors), axis=0))
    assert np.all(velocity_rms < 0.05), velocity_rms
    assert np.all(rate_rms < 0.13), rate_rms
    assert np.all(fd_rms > 5.0 * velocity_rms)  # why not finite differences
    noise_std, _ = cv_filter.steady_state_error_figures(DT, 0.3, 1e-6)
    assert np.all(velocity_rms > 0.8 * noise_std)  # the bound is not trivially loose


def test_body_frame_twist_of_hover_moving_north():
    # Hover (belly north) moving north at 1 m/s: body FRD velocity is +z (out of the belly).
    estimator = MocapPoseEstimator()
    estimate = feed_line(estimator, range(400), velocity=(1.0, 0.0, 0.0))
    np.testing.assert_allclose(estimate.velocity_ned, [1.0, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(estimate.velocity_body, [0.0, 0.0, 1.0], atol=1e-6)
    np.testing.assert_allclose(estimate.angular_rate_body, 0.0, atol=1e-9)


def test_constant_yaw_rate_is_estimated_in_body_frame():
    estimator = MocapPoseEstimator()
    for k in range(400):
        # Body-frame rate 0.5 rad/s about FRD z (right multiplication: q ⊗ Exp(ω t)).
        attitude = Rotation.from_quat(HOVER) * Rotation.from_rotvec([0.0, 0.0, 0.5 * k * DT])
        verdict, estimate = estimator.update(*clean_sample(k, np.zeros(3), attitude.as_quat()))
    np.testing.assert_allclose(estimate.angular_rate_body, [0.0, 0.0, 0.5], atol=1e-6)


def test_first_sample_initialises_with_zero_velocity_and_initial_covariance():
    config = EstimatorConfig(initial_velocity_std_mps=2.0)
    estimator = MocapPoseEstimator(config)
    verdict, estimate = estimator.update(*clean_sample(0, np.array([1.0, 2.0, -3.0])))
    assert verdict is Verdict.RESET and estimate.reset
    np.testing.assert_allclose(estimate.position_ned, [1.0, 2.0, -3.0], atol=1e-12)
    np.testing.assert_allclose(estimate.velocity_ned, 0.0)
    assert estimate.twist_covariance[0, 0] == pytest.approx(4.0)
    assert estimate.pose_covariance[0, 0] == pytest.approx(1e-6)


@pytest.mark.parametrize(
    ("name", "make_bad", "verdict", "counter"),
    [
        ("duplicate", lambda k, p, q: (k - 1, p, q), Verdict.DUPLICATE_STAMP, "duplicate_stamp"),
        ("older", lambda k, p, q: (k - 3, p, q), Verdict.OUT_OF_ORDER, "out_of_order"),
        ("nan position", lambda k, p, q: (k, [np.nan, p[1], p[2]], q), Verdict.NON_FINITE,
         "non_finite"),
        ("inf quaternion", lambda k, p, q: (k, p, [np.inf, 0, 0, 1]), Verdict.NON_FINITE,
         "non_finite"),
        ("long quaternion", lambda k, p, q: (k, p, 1.5 * np.asarray(q)), Verdict.BAD_QUATERNION,
         "bad_quaternion"),
        ("zero quaternion", lambda k, p, q: (k, p, [0, 0, 0, 0]), Verdict.BAD_QUATERNION,
         "bad_quaternion"),
        ("marker swap", lambda k, p, q: (k, np.asarray(p) + [0.3, 0, 0], q), Verdict.JUMP,
         "jump"),
        ("attitude flip", lambda k, p, q: (
            k, p, (Rotation.from_quat(q) * Rotation.from_euler("x", 90, degrees=True)).as_quat()),
         Verdict.JUMP, "jump"),
    ],
)
def test_bad_sample_is_rejected_counted_and_filter_holds(name, make_bad, verdict, counter):
    velocity = np.array([0.4, 0.0, -0.2])
    estimator = MocapPoseEstimator()
    feed_line(estimator, range(200), velocity)
    k = 200
    _, p, q = clean_sample(k, velocity * k * DT)
    bad_tick, bad_p, bad_q = make_bad(k, p, q)
    got, estimate = estimator.update(bad_tick * PERIOD_NS, bad_p, bad_q)
    assert got is verdict and estimate is None
    counts = estimator.counters.as_dict()
    assert counts[counter] == 1 and counts["rejected"] == 1
    assert counts["dropouts"] == 0 and counts["resets"] == 1  # no reset, no phantom dropout
    # Hold: the next good sample continues the track with the right velocity.
    estimate = feed_line(estimator, [k + 1], velocity)
    assert not estimate.reset
    np.testing.assert_allclose(estimate.velocity_ned, velocity, atol=1e-3)
    assert estimator.counters.accepted == 201


def test_slightly_non_unit_quaternion_is_renormalised_and_counted():
    estimator = MocapPoseEstimator()
    feed_line(estimator, range(10), velocity=(0, 0, 0))
    stamp, p, q = clean_sample(10, np.zeros(3))
    verdict, estimate = estimator.update(stamp, p, 1.005 * q)
    assert verdict is Verdict.ACCEPTED
    assert estimator.counters.normalised == 1
    assert np.linalg.norm(estimate.quaternion_frd_ned) == pytest.approx(1.0, abs=1e-12)


def test_short_dropout_is_counted_and_bridged_without_reset():
    velocity = np.array([0.4, 0.0, -0.2])
    estimator = MocapPoseEstimator()
    feed_line(estimator, range(100), velocity)
    estimate = feed_line(estimator, [106, 107], velocity)  # ticks 100..105 lost
    counts = estimator.counters
    assert (counts.dropouts, counts.gaps, counts.resets) == (6, 1, 1)
    assert not estimate.reset
    np.testing.assert_allclose(estimate.velocity_ned, velocity, atol=1e-3)


def test_long_gap_resets_the_filter_even_across_a_jump():
    config = EstimatorConfig(reset_gap_s=0.25)
    estimator = MocapPoseEstimator(config)
    feed_line(estimator, range(100), velocity=(0.0, 0.0, 0.0))
    # 0.5 s later the body is 2 m away (it was carried, or the markers were re-assigned):
    # the jump gate is skipped after a long gap and the filter starts afresh.
    verdict, estimate = estimator.update(*clean_sample(200, np.array([2.0, 0.0, 0.0])))
    assert verdict is Verdict.RESET and estimate.reset
    assert estimator.counters.resets == 2 and estimator.counters.dropouts == 100
    np.testing.assert_allclose(estimate.velocity_ned, 0.0)
    assert estimate.twist_covariance[0, 0] == pytest.approx(config.initial_velocity_std_mps**2)


def test_jump_gate_grows_with_elapsed_time():
    # 0.1 m in 10 ms is 10 m/s: possible under v_max = 15 m/s; in 5 ms it is not.
    estimator = MocapPoseEstimator(EstimatorConfig(max_speed_mps=15.0, jump_margin_m=0.0))
    feed_line(estimator, range(10), velocity=(0, 0, 0))
    assert estimator.update(*clean_sample(10, np.array([0.1, 0, 0])))[0] is Verdict.JUMP
    assert estimator.update(*clean_sample(11, np.array([0.1, 0, 0])))[0] is Verdict.ACCEPTED


@pytest.mark.parametrize(
    ("key", "value"),
    [("position_noise_m", -1.0), ("reset_gap_s", 0.001), ("jump_margin_m", np.nan),
     ("frame", "zup")],
)
def test_invalid_settings_name_the_key(key, value):
    with pytest.raises(ValueError, match=key if key != "frame" else "zup"):
        EstimatorConfig(**{key: value})


@pytest.mark.parametrize("frame", ["enu", "yup"])
def test_estimates_equal_the_straightforward_scipy_computation(frame):
    # The estimator is the compiled kernel (closed-form quaternion product, Exp/Log, the written
    # out filter); the reference (mocap_reference.py, no shared code) composes scipy Rotation
    # objects and runs the matrix-form Kalman filter as the equations read. Random motion (up
    # to ±1.5 rad, rates to 3 rad/s) with emulator noise, random dropouts (irregular gaps),
    # non-unit input quaternions and a long gap (reset). Tolerance 1e-12 absolute: rounding
    # only (the largest differences, ≈ 5e-14, are in the rates, where the filter gain amplifies
    # rounding).
    rng = np.random.default_rng(5)
    config = EstimatorConfig(frame=frame, max_angular_rate_radps=50.0)
    estimator, reference = MocapPoseEstimator(config), ReferenceEstimator(config)
    emulator = MocapEmulator(EmulatorConfig(frame=frame, dropout_probability=0.1), seeds=6)
    phases = rng.uniform(0.0, 2 * np.pi, 6)
    largest = 0.0
    for k in [*range(600), *range(700, 800)]:  # 0.5 s gap → reset
        t = k * DT
        position = np.sin(t + phases[:3]) * [0.5, 0.3, 0.2]
        attitude = Rotation.from_rotvec(1.5 * np.sin(2.0 * t + phases[3:]))
        for sample in emulator.step(k, k * PERIOD_NS, position, attitude.as_quat()):
            if not sample.delivered[0]:
                continue
            quaternion = sample.quaternion_xyzw[0] * (1.004 if k % 50 == 7 else 1.0)
            verdict, estimate = estimator.update(sample.stamp_ns, sample.position[0], quaternion)
            assert verdict.accepted
            for name, expected in reference.update(sample.stamp_ns, sample.position[0],
                                                   quaternion).items():
                largest = max(largest, float(np.max(np.abs(getattr(estimate, name) - expected))))
    assert estimator.counters.resets == 2 and estimator.counters.gaps > 20
    assert largest < 1e-12, largest


def test_kernel_verdict_codes_are_the_verdict_order():
    # The kernel returns ints; the Python layer reads them as indices into tuple(Verdict).
    from stvtol_mocap_bridge.kernels import estimator as kernel

    codes = {Verdict.ACCEPTED: kernel.ACCEPTED, Verdict.RESET: kernel.RESET,
             Verdict.DUPLICATE_STAMP: kernel.DUPLICATE_STAMP,
             Verdict.OUT_OF_ORDER: kernel.OUT_OF_ORDER, Verdict.NON_FINITE: kernel.NON_FINITE,
             Verdict.BAD_QUATERNION: kernel.BAD_QUATERNION, Verdict.JUMP: kernel.JUMP}
    assert [codes[v] for v in Verdict] == list(range(len(Verdict)))


def test_step_and_odometry_values_are_the_estimate_also_after_a_settings_change():
    # The bridge's path: step (the kernel's specialisation, looked up again when the settings
    # change) and odometry_values give what update's PoseEstimate holds, in both pose modes;
    # a batch of one (the dispatcher) sees the same verdicts.
    from stvtol_mocap_bridge.batch_estimator import VERDICTS, BatchPoseEstimator

    rng = np.random.default_rng(8)
    plain, fast = MocapPoseEstimator(), MocapPoseEstimator()
    batch = BatchPoseEstimator(EstimatorConfig(), 1)
    for k in range(300):
        if k == 150:
            changed = EstimatorConfig(max_speed_mps=9.0, jump_margin_m=0.03)
            plain.config = fast.config = batch.config = changed
        position, _, attitude, _ = trajectory(k * DT)
        noisy = position + 0.001 * rng.standard_normal(3) + (0.5 if k % 37 == 5 else 0.0)
        stamp, p, q = clean_sample(k + (40 if k >= 200 else 0) * (k % 2), noisy, attitude)
        verdict, estimate = plain.update(stamp, p, q)
        assert fast.step(stamp, p, q) is verdict
        assert VERDICTS[int(batch.step(stamp, p, q)[0])] is verdict
        if estimate is None:
            continue
        for filtered in (False, True):
            values = fast.odometry_values(filtered)
            expected = ((estimate.filtered_position_ned, estimate.filtered_quaternion_frd_ned,
                         estimate.filtered_pose_covariance) if filtered else
                        (estimate.position_ned, estimate.quaternion_frd_ned,
                         estimate.pose_covariance))
            assert values[0] == expected[0].tolist() and values[1] == expected[1].tolist()
            assert values[2] == estimate.velocity_body.tolist()
            assert values[3] == estimate.angular_rate_body.tolist()
            assert values[4].tolist() == expected[2].ravel().tolist()
            assert values[5].tolist() == estimate.twist_covariance.ravel().tolist()
    np.testing.assert_array_equal(fast._batch.state, batch.state)
    assert fast.counters == plain.counters and fast.counters.jump > 0
    assert fast._kernel.specialised
