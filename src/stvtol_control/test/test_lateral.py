"""6-DOF lateral path (issue 8; docs/design.md §5, §8): roll/yaw hold, y loop, allocation priority.

The cores here; the closed loops (symmetric inputs, the hold and the y loop in a crosswind) run
on the engine: src/stvtol_campaign/test/test_closed_loops.py. Every bound is stated next to its
reason.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stvtol_control.allocation import ActuatorLimits, allocate, longitudinal_of
from stvtol_control.controller import ControllerConfig, ControllerInputs, FlightController
from stvtol_control.lateral import (
    LateralPositionGains,
    LateralPositionLoop,
    attitude_with_roll_yaw,
    roll_yaw_errors,
)
from stvtol_control.model import ChannelModel
from stvtol_dynamics.parameters import load_vehicle_parameters


@pytest.fixture(scope="module")
def params():
    return load_vehicle_parameters()


def test_allocation_saturation_protects_the_longitudinal_command(params):
    # Longitudinal commands inside the limits with arbitrary (often huge) lateral demands: the
    # common parts of the allocated command equal (δ, σ_T) to round-off (1e-12) and every
    # actuator stays in its range; lateral terms are cut to the headroom, never the reverse.
    limits = ActuatorLimits(params.servo_max_deflection, 0.05, 1.0)
    rng = np.random.default_rng(11)
    n = 2000
    lon = np.column_stack([rng.uniform(-limits.max_deflection, limits.max_deflection, n),
                           rng.uniform(limits.min_throttle, limits.max_throttle, n)])
    lat = rng.normal(0.0, 1.0, (n, 2)) * rng.choice([0.01, 1.0, 100.0], (n, 1))
    result = allocate(lon, lat, limits)
    np.testing.assert_allclose(longitudinal_of(result.command), lon, atol=1e-12)
    assert not np.any(result.saturated)
    assert np.all(np.abs(result.command[:, :2]) <= limits.max_deflection)
    assert np.all((result.command[:, 2:] >= limits.min_throttle)
                  & (result.command[:, 2:] <= limits.max_throttle))
    roll = 0.5 * (result.command[:, 0] - result.command[:, 1])
    room = limits.max_deflection - np.abs(lon[:, 0])
    assert np.all(np.abs(roll) <= room + 1e-12)
    small = np.all(np.abs(lat) < 1e-3, axis=1) & (room > 1e-3)
    np.testing.assert_allclose(roll[small], lat[small, 0], atol=1e-12)  # untouched when it fits
    assert np.mean(result.lateral_limited[:, 0]) > 0.3  # the huge demands were cut
    # Longitudinal beyond the limits: clipped first, and nothing is left for roll/yaw.
    over = allocate([[1.0, 1.5]], [[0.2, 0.3]], limits)
    np.testing.assert_allclose(over.command, [[limits.max_deflection, limits.max_deflection,
                                               1.0, 1.0]])
    assert np.all(over.saturated) and np.all(over.lateral_limited)


def test_flight_controller_keeps_the_longitudinal_channel_under_a_huge_lateral_error(params):
    # Same property through the whole controller: a 1 rad roll/yaw error asks for far more
    # than the actuators have; the longitudinal part of the output equals what the law asked
    # for (clipped to its own limits only).
    model = ChannelModel(params)
    controller = FlightController(model, ControllerConfig(law="pid", pid_vertical_rate="odometry"))
    trim = model.trim
    controller.reset([0.0, 0.0], trim.pitch, command=trim.command())
    quaternion = attitude_with_roll_yaw(trim.pitch, 0.0, -1.0)  # ψ = −1 rad
    quaternion = (Rotation.from_quat(quaternion) * Rotation.from_rotvec([1.0, 0.0, 0.0])
                  ).as_quat()  # and φ ≈ 1 rad
    out = controller.step(ControllerInputs(
        setpoint=[0.0, 0.0], position=[0.0, 0.0], velocity=[0.0, 0.0], pitch=trim.pitch,
        pitch_rate=0.0, quaternion=quaternion, body_rates=[10.0, 0.0, -10.0],
        lateral_position=[0.0, 0.0]))
    limits = controller.config.limits
    expected = np.clip(out.longitudinal_unsaturated, [-limits.max_deflection,
                                                      limits.min_throttle],
                       [limits.max_deflection, limits.max_throttle])
    np.testing.assert_allclose(longitudinal_of(out.command), expected, atol=1e-12)
    assert np.all(out.lateral_limited)
    assert out.command[0] != out.command[1] and out.command[2] != out.command[3]


def test_attitude_reference_inverts_the_roll_yaw_split():
    # Exact when one of φ, ψ is zero (the controller's reference has φ_r = 0): then the nose
    # pitch of R_y(θ)·Exp(·) is θ again. With both non-zero the nose gains a vertical part
    # (1 − cos|v|)φψ/|v|², so the split is not exactly invertible — documented, not used.
    rng = np.random.default_rng(5)
    pitch = rng.uniform(0.6, 1.6, 50)
    angle = rng.uniform(-0.4, 0.4, 50)
    zero = np.zeros(50)
    for roll, yaw in ((zero, angle), (angle, zero)):
        back = roll_yaw_errors(attitude_with_roll_yaw(pitch, roll, yaw))
        np.testing.assert_allclose(back, np.column_stack([roll, yaw]), atol=1e-12)


def test_lateral_position_loop_sign_saturation_and_off_switch():
    loop = LateralPositionLoop(LateralPositionGains(tilt_limit=np.radians(30.0)))
    # Vehicle at y = −0.5 m (west of the target): tilt the nose east, ψ_r > 0 (= k_y e_y / g).
    assert loop.step(-0.5, 0.0, 0.0, 0.005) == pytest.approx(0.5 / 9.81, rel=1e-3)
    assert loop.step(-100.0, 0.0, 0.0, 0.005) == pytest.approx(np.radians(30.0))  # limited
    off = LateralPositionLoop(LateralPositionGains(enabled=False))
    assert off.step(-0.5, 0.0, 0.0, 0.005) == 0.0
