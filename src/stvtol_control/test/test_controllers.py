"""Controller cores: allocation/saturation, ESMC B check, PID matching rule, outer loop, prefilter,
setpoints. The closed loops run on the engine: src/stvtol_campaign/test/test_closed_loops.py."""

import numpy as np
import pytest

from stvtol_control.allocation import ActuatorLimits, allocate, longitudinal_of
from stvtol_control.esmc import ESMC, EsmcGains, SingularInputMatrixError, check_input_matrix
from stvtol_control.model import full_state
from stvtol_control.pid import PidGains
from stvtol_control.position_loop import HorizontalPositionLoop, PositionLoopGains
from stvtol_control.reference import SecondOrderPrefilter
from stvtol_control.setpoints import Setpoint, load_waypoints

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
        np.testing.assert_allclose(roots, np.sort([-lam, -ks, -esmc.integral_ratio * lam]),
                                   rtol=1e-9)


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


def test_esmc_check_of_one_row_agrees_with_the_batch_test(model):
    """One (det B, cond B) row is tested on two floats: the same verdict as in a batch."""
    esmc = ESMC(model, EsmcGains(min_det=1e-3, max_condition=1e3))
    rows = [(1.0, 10.0), (-1.0, 10.0), (1e-3, 999.0), (5e-4, 10.0), (-5e-4, 10.0),
            (1.0, 1e3), (np.nan, 10.0), (np.inf, 10.0), (-np.inf, 10.0), (1.0, np.nan),
            (1.0, np.inf)]
    for row in rows:
        with_good = np.array([[1.0, 10.0], row])
        try:
            esmc.check(with_good)
            batch_error = None
        except SingularInputMatrixError as error:
            batch_error = str(error).replace("batch row (1,)", "batch row (0,)")
        for one in (np.array(row), np.array([row])):
            if batch_error is None:
                esmc.check(one)
            else:
                with pytest.raises(SingularInputMatrixError) as raised:
                    esmc.check(one)
                assert str(raised.value) == batch_error
