"""Controller cores: allocation/saturation, ESMC B check, PID matching rule, outer loop, prefilter,
setpoints; and closed loops on the plant core (no ROS)."""

import numpy as np
import pytest

from stvtol_control.allocation import ActuatorLimits, allocate, longitudinal_of
from stvtol_control.controller import ControllerConfig
from stvtol_control.esmc import ESMC, EsmcGains, SingularInputMatrixError, check_input_matrix
from stvtol_control.lateral import roll_yaw_errors
from stvtol_control.model import full_state
from stvtol_control.observers import ObserverConfig
from stvtol_control.pid import PidGains
from stvtol_control.position_loop import HorizontalPositionLoop, PositionLoopGains
from stvtol_control.reference import SecondOrderPrefilter
from stvtol_control.setpoints import Setpoint, load_waypoints
from stvtol_control.simulation import MeasurementNoise, Scenario, run
from stvtol_wind.lumped import LumpedDrydenParameters

LIMITS = ActuatorLimits(np.radians(30.0), 0.05, 1.0)


def test_allocation_protects_the_longitudinal_channel_and_respects_limits():
    lon = np.array([[0.4, 0.5], [0.1, 0.98], [-0.7, 1.4], [0.0, 0.5]])
    lat = np.array([[0.3, 0.0], [0.0, 0.1], [0.2, 0.3], [0.05, -0.02]])
    a = allocate(lon, lat, LIMITS)
    assert np.all(np.abs(a.command[:, :2]) <= LIMITS.max_deflection)
    assert np.all((a.command[:, 2:] >= 0.05) & (a.command[:, 2:] <= 1.0))
    # Row 0: δ = 0.4 < δ_max keeps its value; roll gets only the 0.1236 rad left.
    np.testing.assert_allclose(longitudinal_of(a.command)[0], [0.4, 0.5])
    assert a.lateral_limited[0, 0] and not a.saturated[0, 0]
    # Row 1: σ_T = 0.98 leaves ±0.02 for yaw.
    np.testing.assert_allclose(a.command[1, 2:], [1.0, 0.96])
    # Row 2: both longitudinal inputs clipped, nothing left for roll or yaw.
    assert np.all(a.saturated[2]) and np.allclose(a.command[2], [-LIMITS.max_deflection] * 2
                                                  + [1.0, 1.0])
    # Row 3: unsaturated → exact superposition.
    np.testing.assert_allclose(a.command[3], [0.05, -0.05, 0.48, 0.52])


def test_input_matrix_check_names_the_singular_row():
    good = np.eye(2)
    singular = np.array([[1.0, 2.0], [2.0, 4.0]])
    ill = np.array([[1.0, 0.0], [0.0, 1e-8]])
    check_input_matrix(np.stack([good, good]), 1e-6, 1e6)  # no error
    with pytest.raises(SingularInputMatrixError, match=r"batch row \(1,\): det B = 0"):
        check_input_matrix(np.stack([good, singular]), 1e-6, 1e6)
    with pytest.raises(SingularInputMatrixError, match="cond B = 1e"):
        check_input_matrix(ill, 1e-12, 1e6)


def test_esmc_refuses_to_invert_b_at_a_singular_operating_point(model):
    # Near-zero thrust: deflection has (almost) no effect, |det B| ≈ 0.06 ≪ a 1.0 floor.
    esmc = ESMC(model, EsmcGains(min_det=1.0))
    x = np.array([model.trim.pitch, 0.0, 0.0, 0.0])
    with pytest.raises(SingularInputMatrixError, match="singular"):
        esmc.control(x, np.zeros(2), x[:2], x[2:], np.zeros(2), np.array([0.0, 0.0]))
    # At the hover trim the same check passes (|det B| ≈ 3.7e3).
    esmc.control(x, np.zeros(2), x[:2], x[2:], np.zeros(2), model.reference_input)


def test_esmc_cancels_the_nominal_dynamics(model):
    """On the nominal model the ESMC input gives ṡ = −K tanh(s/ε) − (d̂ − d) exactly to first
    order in the Newton step; at the trim, with no error and d̂ = 0, u = u_trim."""
    esmc = ESMC(model, EsmcGains())
    x = np.array([model.trim.pitch, 0.0, 0.0, 0.0])
    u, s = esmc.control(x, np.zeros(2), x[:2], x[2:], np.zeros(2), model.reference_input)
    np.testing.assert_allclose(s, 0.0)
    np.testing.assert_allclose(u, model.reference_input, atol=1e-6)
    # A pitch error of +0.05 rad: s = λ e₁, and the commanded acceleration is −λ e₂ − K tanh.
    x_err = x + np.array([0.05, 0.0, 0.0, 0.0])
    u, s = esmc.control(x_err, np.zeros(2), x[:2], x[2:], np.zeros(2), model.reference_input)
    state = full_state(x_err[:2], x_err[2:])
    accel = model.accelerations(state, u)
    expected = -np.array(EsmcGains().switching) * np.tanh(s / np.array(EsmcGains().boundary))
    np.testing.assert_allclose(accel, expected, atol=0.05 * np.abs(expected).max())


def test_pid_matching_rule_has_the_esmc_poles():
    esmc = EsmcGains(lam=(8.0, 3.0), switching=(4.0, 1.0), boundary=(0.4, 0.2))
    gains = PidGains.matched_to(esmc)
    for c, (lam, ks) in enumerate([(8.0, 10.0), (3.0, 5.0)]):
        roots = np.sort(np.roots([1.0, gains.kd[c], gains.kp[c], gains.ki[c]]).real)
        np.testing.assert_allclose(roots, np.sort([-lam, -ks, -lam / 4]), rtol=1e-9)


def test_position_loop_tilts_toward_the_target_and_saturates():
    loop = HorizontalPositionLoop(PositionLoopGains(k_i=0.0, tilt_limit=np.radians(30)),
                                  hover_pitch=np.pi / 2, batch_shape=(3,))
    theta, saturated = loop.step(np.zeros(3), np.zeros(3), np.array([1.0, -1.0, 100.0]),
                                 np.zeros(3), 0.005)
    assert theta[0] < np.pi / 2 < theta[1]  # +x target: nose toward +x (θ below θ₀)
    assert theta[2] == pytest.approx(np.pi / 2 - np.radians(30)) and saturated[2]


def test_prefilter_reaches_a_step_with_consistent_derivatives():
    f = SecondOrderPrefilter(np.array([2.0]), 0.005, np.array([0.0]))
    values = np.array([f.step(np.array([1.0])) for _ in range(2000)])[:, :, 0]
    assert values[-1, 0] == pytest.approx(1.0, abs=1e-6)
    assert np.all(values[:, 0] <= 1.0 + 1e-12)  # critically damped: no overshoot
    # ṙ integrates to r (trapezoid, 1e-4 tolerance) — the derivatives are consistent.
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (values[1:, 1] + values[:-1, 1]) * 0.005)])
    np.testing.assert_allclose(integral + values[0, 0], values[:, 0], atol=1e-4)


def test_setpoints_and_waypoint_file(tmp_path):
    sine = Setpoint(kind="sine", sine_axis="z", sine_amplitude=0.5, sine_period=4.0)
    assert sine.at(1.0)[2] == pytest.approx(0.5)
    step = Setpoint(kind="step", position=(0, 0, 0), step_to=(1, 0, -1), step_time=2.0)
    np.testing.assert_allclose(step.at(np.array([1.9, 2.0])), [[0, 0, 0], [1, 0, -1]])
    path = tmp_path / "w.yaml"
    path.write_text("interpolation: linear\nwaypoints:\n  - {t: 0, x: 0, y: 0, z: 0}\n"
                    "  - {t: 2, x: 2, y: 0, z: -1}\n")
    times, points, interpolation = load_waypoints(path)
    wp = Setpoint(kind="waypoints", waypoint_times=times, waypoint_positions=points,
                  interpolation=interpolation)
    np.testing.assert_allclose(wp.at(1.0), [1.0, 0.0, -0.5])
    np.testing.assert_allclose(wp.at(10.0), [2.0, 0.0, -1.0])
    path.write_text("waypoints:\n  - {t: 0, x: 0, y: 0}\n")
    with pytest.raises(ValueError, match="entry 0 must have exactly t, x, y, z"):
        load_waypoints(path)
    path.write_text("waypoints: [{t: 1, x: 0, y: 0, z: 0}, {t: 1, x: 0, y: 0, z: 0}]\n")
    with pytest.raises(ValueError, match="strictly increasing"):
        Setpoint(kind="waypoints", waypoint_times=load_waypoints(path)[0],
                 waypoint_positions=load_waypoints(path)[1])
    with pytest.raises(ValueError, match="not valid YAML"):
        path.write_text("waypoints: [")
        load_waypoints(path)


# -- closed loops on the plant core ------------------------------------------------------------
SEEDS = (21, 22)


def fly(params, law, setpoint, duration, **kwargs):
    # The recommended pairing: actuator-aware observer + ESMC linearised about u_a.
    scenario = Scenario(seeds=SEEDS, duration=duration, controller=ControllerConfig(law=law),
                        observers={"scfo": ("scfo", ObserverConfig(actuator_model=True))},
                        setpoint=setpoint, **kwargs)
    return run(scenario, params, params.scaled(mass=1.1))  # 10 % heavier than the model


@pytest.fixture(scope="module")
def esmc_sine(params):
    return fly(params, "esmc", Setpoint(kind="sine", sine_axis="z", sine_amplitude=0.5,
                                        sine_period=4.0), 6.0)


def test_ssmc_tracks_the_sine_under_turbulence(esmc_sine):
    r = esmc_sine
    assert r.diverged is None
    after = r.time >= 2.0
    # Against the controller's reference (what it tracks): z RMSE < 2 cm, θ RMSE < 0.01 rad.
    z_err = r.truth[after, :, 1] - r.reference[after, :, 1]
    th_err = r.truth[after, :, 4] - r.reference[after, :, 4]
    assert np.all(np.sqrt(np.mean(z_err**2, 0)) < 0.02)
    assert np.all(np.sqrt(np.mean(th_err**2, 0)) < 0.01)
    # Against the raw sine: bounded by the prefilter's lag |1 − H(jω)|·A/√2 plus 2 cm.
    w, wr = 2 * np.pi / 4.0, 4.0
    lag = abs(1 - wr**2 / (1j * w + wr) ** 2) * 0.5 / np.sqrt(2)
    sp_err = r.truth[after, :, 1] - r.setpoint[after, :, 1]
    assert np.all(np.sqrt(np.mean(sp_err**2, 0)) < lag + 0.02)


def test_sliding_surface_is_reached_and_held(esmc_sine):
    r = esmc_sine
    after = r.time >= 1.0
    eps = np.array(ControllerConfig().esmc.boundary)
    inside = np.abs(r.sliding[after]) <= eps
    # After 1 s the state stays in the boundary layer |s| ≤ ε ≥ 95 % of the time (channels θ, z).
    assert np.all(inside.mean(axis=0) >= 0.95)


def test_commands_respect_the_actuator_limits(esmc_sine, params):
    c = esmc_sine.command
    assert np.all(np.abs(c[..., :2]) <= params.servo_max_deflection + 1e-12)
    assert np.all((c[..., 2:] >= 0.05) & (c[..., 2:] <= 1.0))


def test_saturation_is_active_and_respected_on_a_large_step(params):
    r = fly(params, "esmc", Setpoint(kind="step", step_to=(0.0, 0.0, -4.0), step_time=0.2), 2.0,
            lumped=None)
    assert r.diverged is None
    unsat = r.unsaturated
    assert np.any(unsat[..., 1] > 1.0)  # the climb asks for more than full throttle …
    c = r.command
    assert np.all(c[..., 2:] <= 1.0) and np.all(c[..., 2:] >= 0.05)  # … and never gets it
    assert np.all(np.abs(c[..., :2]) <= params.servo_max_deflection + 1e-12)
    assert np.all(r.truth[-1, :, 1] < -1.0)  # and it climbs


@pytest.mark.parametrize("law", ["pid", "esmc"])
def test_hover_from_upright_start_is_stable(params, law):
    # The paper's start: θ = 90° (not the 87° trim), turbulence on, 4 s.
    r = fly(params, law, Setpoint(), 4.0, start_upright=True)
    assert r.diverged is None
    last = r.time >= 3.0
    position_error = np.hypot(r.truth[last, :, 0], r.truth[last, :, 1])
    assert np.all(position_error < 0.1)  # within 10 cm of the hover point after 3 s
    assert np.all(np.abs(r.truth[last, :, 5]) < 0.5)  # pitch rate bounded


def test_pid_tracks_the_sine(params):
    r = fly(params, "pid", Setpoint(kind="sine", sine_axis="z", sine_amplitude=0.5,
                                    sine_period=4.0), 5.0)
    assert r.diverged is None
    after = r.time >= 2.0
    z_err = r.truth[after, :, 1] - r.reference[after, :, 1]
    assert np.all(np.sqrt(np.mean(z_err**2, 0)) < 0.08)  # no ẇ_r feed-forward in a PID


def test_six_dof_roll_and_yaw_are_held(params):
    scenario = Scenario(seeds=(0,), duration=2.0, model="6dof", initial_roll_yaw=(0.1, -0.1),
                        controller=ControllerConfig(law="pid"), lumped=LumpedDrydenParameters(),
                        observers={"scfo": ("scfo", ObserverConfig())},
                        noise=MeasurementNoise())
    r = run(scenario, params)
    assert r.diverged is None
    assert np.abs(r.truth[-1, 0, 1]) < 0.1  # altitude held
    angles = roll_yaw_errors(r.quaternion[:, 0])
    assert np.all(np.abs(angles[0]) > 0.09)  # started at (0.1, −0.1) rad
    assert np.all(np.abs(angles[-1]) < 0.02)  # held near zero after 2 s, under turbulence


@pytest.mark.parametrize("wind", [3.5, 6.0])
def test_ssmc_holds_position_in_a_belly_wind(params, wind):
    # Started at the wind trim (3.5 m/s: θ ≈ 56°, in the stall band of the trim curve; 6 m/s:
    # θ ≈ 42°), mocap-grade noise, turbulence, mass ×1.1, 3 s.
    r = fly(params, "esmc", Setpoint(), 3.0, wind=(-wind, 0.0, 0.0), start_at_wind_trim=True)
    assert r.diverged is None
    assert np.abs(r.truth[..., 0]).max() < 1.0 and np.abs(r.truth[..., 1]).max() < 0.2
    late = r.time >= 1.5
    assert np.all(np.degrees(r.truth[late, :, 4].std(axis=0)) < 3.0)  # no pitch oscillation
