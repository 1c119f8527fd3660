"""Hover trim, numerical linearization, nominal model Jacobians and the IMU model."""

import numpy as np
import pytest
from scipy.linalg import expm

from stvtol_dynamics import layout as L
from stvtol_dynamics.imu import ImuModel, ImuNoise
from stvtol_dynamics.linearization import linearize
from stvtol_dynamics.longitudinal import LongitudinalModel
from stvtol_dynamics.nominal import NominalLongitudinalModel
from stvtol_dynamics.simulator import PlantSimulator
from stvtol_dynamics.six_dof import SixDofModel
from stvtol_dynamics.trim import (
    TrimError,
    equilibria,
    hover_trim,
    hover_trims,
    trim_jacobian,
    trim_residual,
)


@pytest.mark.parametrize("wind_speed", [0.0, 3.0, 6.0])
def test_hover_trim_zeroes_the_accelerations(params, wind_speed):
    trim = hover_trim(params, (-wind_speed, 0.0, 0.0))
    sim = PlantSimulator(params, "3dof")
    sim.reset(trim.longitudinal_state(), trim.actuator_state(params))
    rate = sim.derivative(trim.command(), np.array([-wind_speed, 0.0, 0.0]), np.zeros(3))
    np.testing.assert_allclose(rate, 0.0, atol=1e-9)
    assert abs(trim.deflection) <= params.servo_max_deflection
    assert 0.0 < trim.throttle < 1.0


def test_trim_leans_into_a_belly_wind(params, still_air_trim):
    """A wind along −x on the belly needs the nose tilted toward +x (θ below the still-air trim),
    docs/design.md §8 expects a steady 6 m/s wind to trim around 40–50° (here with slipstream)."""
    windy = hover_trim(params, (-6.0, 0.0, 0.0))
    assert np.radians(35) < windy.pitch < np.radians(55)
    assert windy.pitch < still_air_trim.pitch - np.radians(20)
    assert np.radians(80) < still_air_trim.pitch <= np.radians(90)


def test_impossible_trim_is_reported(params):
    """100 m/s is beyond what the thrust can hold (φ-theory trims 60 m/s at σ_T ≈ 0.96)."""
    with pytest.raises(TrimError, match="no hover trim in wind"):
        hover_trim(params, (-100.0, 0.0, 0.0))


@pytest.mark.parametrize("wind_speed", [0.0, 4.5, 7.0])
def test_every_trim_found_satisfies_the_trim_equations(params, wind_speed):
    """hover_trims: each trim zeroes the plant's full derivative at rest (actuators at their
    commands), lies inside the actuator box, is distinct, and the continuation trim is one."""
    wind = np.array([-wind_speed, 0.0, 0.0])
    trims = hover_trims(params, tuple(wind))
    assert trims
    sim = PlantSimulator(params, "3dof")
    for trim in trims:
        sim.reset(trim.longitudinal_state(), trim.actuator_state(params))
        np.testing.assert_allclose(sim.derivative(trim.command(), wind, np.zeros(3)), 0.0,
                                   atol=1e-8)
        assert 0.0 <= trim.pitch <= np.pi
        assert abs(trim.deflection) <= params.servo_max_deflection
        assert 0.0 <= trim.throttle <= 1.0
    values = np.array([[t.pitch, t.deflection, t.throttle] for t in trims])
    assert len(np.unique(np.round(values, 4), axis=0)) == len(trims)
    branch = hover_trim(params, tuple(wind))
    assert np.min(np.max(np.abs(values - [branch.pitch, branch.deflection, branch.throttle]),
                         axis=1)) < 1e-7


def test_multi_start_finds_both_roots_and_drops_duplicates():
    """A residual with two roots in the box, θ = 0.5 and 2.5 (and one outside, θ = −1): both
    found from a grid of starts, each once."""
    def residual(x):
        return np.array([(x[0] - 0.5) * (x[0] - 2.5) * (x[0] + 1.0), x[1] - 0.2, x[2] - 0.3])

    starts = [(t, 0.0, 0.5) for t in np.linspace(0.0, np.pi, 10)]
    roots = equilibria(residual, ([0.0, -1.0, 0.0], [np.pi, 1.0, 1.0]), starts)
    np.testing.assert_allclose([r[0] for r in roots], [0.5, 2.5], atol=1e-9)
    np.testing.assert_allclose([r[1:] for r in roots], [[0.2, 0.3], [0.2, 0.3]], atol=1e-9)


def test_trim_jacobian_is_the_derivative_of_the_trim_residual(params):
    trim = hover_trim(params, (-5.0, 0.0, 0.0))
    j = trim_jacobian(params, trim)
    x0 = np.array([trim.pitch, trim.deflection, trim.throttle])
    dx = np.array([2e-6, -1e-6, 3e-6])
    # First order: the neglected quadratic term is ≈ 1e-5 of J·dx at this step.
    np.testing.assert_allclose(trim_residual(params, x0 + dx, trim.wind_ned), j @ dx,
                               rtol=1e-4, atol=1e-12)
    assert abs(np.linalg.det(j)) > 1.0  # a regular trim (no fold) at 5 m/s


def _central_differences(f, x0, h):
    columns = []
    for i in range(x0.size):
        e = np.zeros_like(x0)
        e[i] = h
        columns.append((f(x0 + e) - f(x0 - e)) / (2 * h))
    return np.column_stack(columns)


@pytest.mark.parametrize("model_class", [LongitudinalModel, SixDofModel])
def test_linearization_matches_finite_differences(params, model_class):
    trim = hover_trim(params, (-3.0, 0.0, 0.0))
    model = model_class(params)
    # An off-trim point with velocity and rate, actuators not at their commands.
    lon = trim.longitudinal_state() + np.array([0.1, -0.2, 0.8, -0.3, 0.05, 0.4])
    state = model.make_state(lon, trim.actuator_state(params) * np.array([0.9, 1.1, 1, 1]))
    command = trim.command() + np.array([0.02, -0.01, 0.05, 0.03])
    wind, lumped = np.array([-3.0, 0.0, 0.0]), np.zeros(3)
    a, b = linearize(model, state, command, wind, lumped)
    a_fd = _central_differences(lambda x: model.derivative(x, command, wind, lumped), state, 1e-6)
    b_fd = _central_differences(lambda u: model.derivative(state, u, wind, lumped), command, 1e-6)
    np.testing.assert_allclose(a, a_fd, atol=1e-5, rtol=1e-5)
    np.testing.assert_allclose(b, b_fd, atol=1e-5, rtol=1e-5)


def test_linear_model_predicts_small_perturbation_response(params, still_air_trim):
    """x(t) − x* from the nonlinear plant ≈ expm(A t) δx₀ for a small δx₀ over 0.3 s."""
    sim = PlantSimulator(params, "3dof")
    x_star = sim.model.make_state(still_air_trim.longitudinal_state(),
                                  still_air_trim.actuator_state(params))
    command, zeros = still_air_trim.command(), np.zeros(3)
    a, _ = linearize(sim.model, x_star, command)
    delta = np.zeros(L.LON_SIZE)
    delta[[L.LON_U, L.LON_PITCH, L.LON_PITCH_RATE]] = [1e-3, 1e-4, 1e-3]
    sim.set_state(x_star + delta)
    for _ in range(60):
        sim.step(command, zeros, zeros)
    predicted = expm(a * 0.3) @ delta
    actual = sim.state - x_star
    assert np.linalg.norm(actual - predicted) < 0.01 * np.linalg.norm(predicted)


def test_nominal_model_split_and_jacobians(params, still_air_trim):
    nominal = NominalLongitudinalModel(params)
    state = still_air_trim.longitudinal_state() + np.array([0, 0, 0.5, 0.2, 0.1, 0.3])
    inputs = np.array([still_air_trim.deflection + 0.02, still_air_trim.throttle + 0.05])
    b = nominal.input_matrix(state, inputs)
    j1, j2 = nominal.state_jacobians(state, inputs)
    a0 = nominal.channel_accelerations(state, inputs)
    # a(x, u + du) ≈ a(x, u) + B du; the neglected second-order term is ≈ 375·|du|² here
    # (∂²q̇/∂δ∂σ = l_T T_max cos δ / I_yy), so steps of 1e-6 leave ~1e-9.
    du = np.array([1e-6, -2e-6])
    np.testing.assert_allclose(nominal.channel_accelerations(state, inputs + du), a0 + b @ du,
                               rtol=0, atol=1e-8)
    dx = np.zeros(6)
    dx[[L.LON_PITCH, L.LON_Z, L.LON_PITCH_RATE, L.LON_W]] = [1e-7, 1e-6, 1e-6, -1e-6]
    expected = a0 + j1 @ dx[[L.LON_PITCH, L.LON_Z]] + j2 @ dx[[L.LON_PITCH_RATE, L.LON_W]]
    np.testing.assert_allclose(nominal.channel_accelerations(state + dx, inputs), expected,
                               rtol=0, atol=1e-8)
    assert np.abs(j1).max() > 0.1 and np.abs(j2).max() > 0.1  # non-trivial Jacobians
    # Physics signs: more throttle accelerates up (ẇ < 0); deflection pitches nose up.
    assert b[1, 1] < 0 and b[0, 0] > 0
    assert abs(np.linalg.det(b)) > 1.0
    # Batched: a stack of states gives a stack of matrices equal to the single ones.
    stacked = nominal.input_matrix(np.stack([state, state]), np.stack([inputs, inputs]))
    np.testing.assert_allclose(stacked[1], b)


def test_imu_hover_reading_and_noise_statistics(params, still_air_trim):
    sim = PlantSimulator(params, "3dof")
    sim.reset(still_air_trim.longitudinal_state(), still_air_trim.actuator_state(params))
    specific_force = sim.specific_force(still_air_trim.command(), np.zeros(3), np.zeros(3))
    # Hover, nose up: the accelerometer's body x reads +g (it supports the weight).
    np.testing.assert_allclose(specific_force, [9.81 * np.sin(still_air_trim.pitch), 0,
                                                -9.81 * np.cos(still_air_trim.pitch)], atol=1e-9)
    noise = ImuNoise(gyro_noise=0.01, gyro_bias=0.0, accel_noise=0.1, accel_bias=0.0)
    imu = ImuModel(noise, seeds=5)
    samples = np.array([imu.measure(np.zeros(3), specific_force)[0] for _ in range(4000)])
    # 4000 samples: the sample std is within 5 % of 0.01 with overwhelming probability.
    assert samples.std(axis=0) == pytest.approx([0.01] * 3, rel=0.05)
    again = ImuModel(noise, seeds=5)
    np.testing.assert_array_equal(again.measure(np.zeros(3), specific_force)[0], samples[0])
    with pytest.raises(ValueError, match="gyro_noise"):
        ImuNoise(gyro_noise=-1.0)
