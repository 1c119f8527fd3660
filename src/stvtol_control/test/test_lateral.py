"""6-DOF lateral path (issue 8; docs/design.md §5, §8): roll/yaw hold, y loop, allocation priority.

Closed loops run on the real 6-DOF plant core (:mod:`stvtol_control.crosswind_sim`, noise-free
unless stated, fixed seeds). They are short (1–3 s of sim time: the 6-DOF plant costs a few ms
per tick) and every bound is stated next to its reason.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stvtol_control.allocation import ActuatorLimits, allocate, longitudinal_of
from stvtol_control.controller import ControllerConfig, ControllerInputs, FlightController
from stvtol_control.crosswind_sim import CrosswindRun, fly, wind_from
from stvtol_control.lateral import (
    LateralPositionGains,
    LateralPositionLoop,
    attitude_with_roll_yaw,
    roll_yaw_errors,
)
from stvtol_control.model import ChannelModel
from stvtol_dynamics.parameters import load_vehicle_parameters
from stvtol_dynamics.simulator import PlantSimulator


@pytest.fixture(scope="module")
def params():
    return load_vehicle_parameters()


@pytest.mark.parametrize("law", ["pid", "esmc"])
def test_symmetric_inputs_keep_the_lateral_states_at_zero(params, law):
    # A head-on (β = 0) wind ramp and a longitudinal manoeuvre: the 6-DOF model reduces exactly
    # to the 3-DOF one for symmetric inputs (docs/design.md §5), so the controller must never
    # produce an asymmetric command and φ, ψ, y, v must stay 0 up to round-off. Bound 1e-9 (rad, m):
    # round-off of the quaternion integration is ~1e-15 per step; any lateral command —
    # even from a sign slip on a zero error — would show at ≥ 1e-6 within 1 s.
    r = fly(CrosswindRun(duration=1.0, wind=wind_from(3.0, 0.0), wind_ramp_s=1.0,
                         controller=ControllerConfig(law=law)), params)
    assert r.diverged is None
    assert np.max(np.abs(r.position[..., 0])) > 1e-3  # the wind does push the vehicle in x
    assert np.max(np.abs(r.roll_yaw)) < 1e-9
    assert np.max(np.abs(r.position[..., 1])) < 1e-9
    np.testing.assert_array_equal(r.command[..., 0], r.command[..., 1])  # δ_L = δ_R
    np.testing.assert_array_equal(r.command[..., 2], r.command[..., 3])  # σ_L = σ_R
    assert np.max(np.abs(r.lateral_reference[..., 2])) < 1e-9  # ψ_r = 0


def _trim_plant(params):
    model = ChannelModel(params)
    trim = model.trim
    plant = PlantSimulator(params, "6dof")
    plant.reset(trim.longitudinal_state(), trim.actuator_state(params))
    return plant, trim


def test_roll_yaw_disturbance_is_rejected(params):
    # Start 0.1 rad off in roll and −0.1 in yaw with a constant trim error on the left servo
    # (+0.04 rad: the wash on the wing takes back ¾ of a tilted jet's roll moment) and left motor
    # (+0.02 throttle): a step disturbance moment the hold's
    # integral must work off (y loop off: this is the hold alone, ψ_r = 0). The disturbance
    # d (angular acceleration about body x, z) is computed from the plant at trim with the
    # biased actuators settled. Linear design (lateral.py), per axis: e⃛ + 2ζωë + ω²ė + k_i e = ḋ,
    # ω = 8, ζ = 0.9, k_i = 10: fast poles near −7 ± 4j, a slow integral pole ≈ −k_i/ω² =
    # −0.16 /s, so the error settles to the proportional offset e_p = |d|/ω² and then creeps
    # to 0 at that slow rate. Bounds: after 0.5 s |e| ≤ 1.3·e_p + 0.01 rad (fast-pole residue
    # 0.1·e^{−3.5} ≈ 3 mrad, 30 % for the roll–yaw coupling of the propeller torques); in the
    # last 0.5 s |e| ≤ 0.9·e_p (a hold without a working integral stays at e_p; the slow pole
    # predicts ≈ 0.73·e_p by then); and |e(3 s)| < |e(1.5 s)|.
    plant, trim = _trim_plant(params)
    settled = plant.state.copy()
    settled[13] += 0.02 * params.max_thrust_per_unit  # left thrust
    settled[15] += 0.04  # left deflection
    base = plant.derivative(trim.command(), np.zeros(3), np.zeros(3))[10:13]
    plant.set_state(settled)
    biased = plant.derivative(trim.command() + [0.04, 0.0, 0.02, 0.0], np.zeros(3),
                              np.zeros(3))[10:13]
    disturbance = (biased - base)[[0, 2]]
    offset = np.abs(disturbance) / 8.0**2
    assert np.all(offset > 0.005)  # a real disturbance on both axes

    r = fly(CrosswindRun(duration=3.0, initial_roll_yaw=(0.1, -0.1),
                         command_bias=(0.04, 0.0, 0.02, 0.0), lateral_position=False), params)
    assert r.diverged is None
    angles = r.roll_yaw[:, 0]
    assert np.all(np.abs(angles[0]) > 0.09)
    after = r.time >= 0.5
    assert np.all(np.max(np.abs(angles[after]), axis=0) <= 1.3 * offset + 0.01)
    tail = r.time >= 2.5
    assert np.all(np.max(np.abs(angles[tail]), axis=0) <= 0.9 * offset)
    k15 = int(round(1.5 / 0.005))
    assert np.all(np.abs(angles[-1]) < np.abs(angles[k15]))
    assert np.abs(r.position[-1, 0, 2]) < 0.1  # altitude held meanwhile
    print(f"roll/yaw: e_p {offset.round(4)}, max after 0.5 s "
          f"{np.max(np.abs(angles[after]), axis=0).round(4)}, at 3 s {angles[-1].round(4)}")


def test_lateral_position_loop_holds_y_in_a_crosswind(params):
    # A 4 m/s wind from 45° ramped over 2 s, PID, 4 s. The side acceleration a of that wind on
    # the trimmed vehicle is taken from the plant. Without the y loop (docs/design.md §8's literal
    # "hold ψ = 0") nothing opposes it. The side force grows with the square of the wind
    # (φ-theory: ½ρSη·C_y0·v, η ∝ |v|), so over the linear 2 s ramp it grows as a(t/2)²:
    # y(2 s) = a·2²/12, v(2 s) = a·2/3, then constant a: y(4 s) ≈ a·(1/3 + 4/3 + 2) = 3.67·a
    # — asserted ≥ 0.5 of that (drag of the drift slows it). With the y loop the
    # proportional offset is a/k_y (k_y = 1 /s²); the loop (ω ≈ 1 rad/s, ζ ≈ 0.8) plus the
    # inner hold's lag may overshoot it: bound 1.5·a/k_y. ψ_r must lean against the push
    # (the wind blows toward −y, so ψ_r > 0).
    plant, trim = _trim_plant(params)
    side = abs(plant.derivative(trim.command(), np.array(wind_from(4.0, 45.0)),
                                np.zeros(3))[4])
    common = dict(duration=4.0, wind=wind_from(4.0, 45.0), wind_ramp_s=2.0)
    held = fly(CrosswindRun(**common), params)
    drift = fly(CrosswindRun(**common, lateral_position=False), params)
    assert held.diverged is None and drift.diverged is None
    y_held = np.max(np.abs(held.position[:, 0, 1]))
    y_drift = np.max(np.abs(drift.position[:, 0, 1]))
    assert y_held < 1.5 * side / 1.0
    assert y_drift > 0.5 * 3.67 * side
    assert y_drift > 2.0 * y_held
    assert held.lateral_reference[-1, 0, 2] > 0.0
    print(f"45° 4 m/s: side accel {side:.3f} m/s²; max |y| with the y loop {y_held:.3f} m, "
          f"without {y_drift:.3f} m")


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
    controller = FlightController(model, ControllerConfig(law="pid"))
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
