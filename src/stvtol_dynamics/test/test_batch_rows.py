"""A batch row equals the same run alone, bit for bit (one run is a batch of one through the
same compiled rows kernels), and the run checks give the same stops per row and over a batch.
"""

import math

import numpy as np
import pytest

from stvtol_dynamics.imu import ImuModel, ImuNoise
from stvtol_dynamics.nominal import NominalLongitudinalModel
from stvtol_dynamics.simulator import Outcome, PlantSimulator, RunStop, SafetyLimits, WindWall

FIELDS = ("position", "quaternion", "velocity_ned", "velocity_body", "body_rates",
          "longitudinal")
ROWS = 12


def _random_runs(rng, n):
    lon = np.column_stack([
        rng.uniform(-2, 2, n), rng.uniform(-2, 0, n), rng.uniform(-4, 4, n),
        rng.uniform(-4, 4, n), rng.uniform(0.3, 2.8, n), rng.uniform(-3, 3, n),
    ])
    actuators = np.column_stack([rng.uniform(0.0, 3.0, (n, 2)), rng.uniform(-0.5, 0.5, (n, 2))])
    command = np.column_stack([rng.uniform(-0.6, 0.6, (n, 2)), rng.uniform(-0.1, 1.1, (n, 2))])
    wind = np.column_stack([rng.uniform(-8, 8, n), rng.uniform(-1, 1, n), rng.uniform(-2, 2, n)])
    lumped = rng.normal(0, 1, (n, 3))
    return lon, actuators, command, wind, lumped


def _batch_and_singles(params, model, lon, actuators, limits=None):
    batch = PlantSimulator(params, model, limits=limits)
    batch.reset(lon, actuators)
    singles = []
    for row in range(len(lon)):
        single = PlantSimulator(params, model, limits=limits)
        single.reset(lon[row], actuators[row])
        singles.append(single)
    return batch, singles


@pytest.mark.parametrize("model", ["3dof", "6dof"])
def test_derivative_steps_and_outputs_of_a_batch_row_equal_the_run_alone(params, model):
    """20 ticks as the plant node runs them (derivative, disturbance truth, RK4 reusing the
    derivative, ground truth, specific force): every output of row i is the run alone's."""
    lon, actuators, command, wind, lumped = _random_runs(np.random.default_rng(21), ROWS)
    batch, singles = _batch_and_singles(params, model, lon, actuators)
    if model == "6dof":  # some lateral motion too
        state = batch.state.copy()
        state[:, [1, 4, 10, 12]] = np.random.default_rng(3).uniform(-1, 1, (ROWS, 4))
        batch.set_state(state)
        for row, single in enumerate(singles):
            single.set_state(state[row])
    for _ in range(20):
        rate = batch.derivative(command, wind, lumped)
        disturbance = batch.true_disturbance(command, wind, lumped, rate)
        batch.step(command, wind, lumped, rate)
        truth = batch.ground_truth()
        force = batch.specific_force(command, wind, lumped, truth)
        for row, single in enumerate(singles):
            inputs = command[row], wind[row], lumped[row]
            single_rate = single.derivative(*inputs)
            assert np.array_equal(single_rate, rate[row])
            assert np.array_equal(single.true_disturbance(*inputs, single_rate),
                                  disturbance[row])
            single.step(*inputs, single_rate)
            assert np.array_equal(single.state, batch.state[row])
            single_truth = single.ground_truth()
            for field in FIELDS:
                assert np.array_equal(getattr(single_truth, field), getattr(truth, field)[row]), \
                    field
            assert np.array_equal(single.specific_force(*inputs, single_truth), force[row])
    assert np.max(np.abs(batch.state - PlantSimulator(params, model).model.make_state(
        lon, actuators))) > 0.01  # it moved


@pytest.mark.parametrize("model", ["3dof", "6dof"])
def test_step_reusing_the_tick_derivative_is_exact(params, model):
    """The node passes the derivative it computed for the disturbance as RK4's first stage."""
    lon, actuators, command, wind, lumped = _random_runs(np.random.default_rng(23), 5)
    for row in range(5):
        plain = PlantSimulator(params, model)
        plain.reset(lon[row], actuators[row])
        reused = PlantSimulator(params, model)
        reused.reset(lon[row], actuators[row])
        inputs = command[row], wind[row], lumped[row]
        for _ in range(3):
            plain.step(*inputs)
            rate = reused.derivative(*inputs)
            assert np.array_equal(reused.true_disturbance(*inputs, rate),
                                  reused.true_disturbance(*inputs))
            reused.step(*inputs, rate)
            assert np.array_equal(reused.state, plain.state)


def test_nominal_model_rows_equal_one_run_and_pass_nan(params):
    lon, *_ = _random_runs(np.random.default_rng(22), 40)
    nominal = NominalLongitudinalModel(params)
    inputs = np.column_stack([np.linspace(-0.7, 0.7, 40), np.linspace(-0.2, 1.2, 40)])
    inputs[3] = [np.nan, 0.5]  # NaN passes through
    expected = nominal.accelerations(lon, inputs)
    assert np.all(np.isnan(expected[3])) and np.all(np.isfinite(np.delete(expected, 3, 0)))
    for row in range(40):
        assert np.array_equal(nominal.accelerations(lon[row], inputs[row]), expected[row],
                              equal_nan=True)
        assert np.array_equal(nominal.row_accelerations(lon[row], inputs[row]), expected[row],
                              equal_nan=True)
    # Saturation: beyond the limits the inputs act as the limits.
    limit = params.servo_max_deflection
    np.testing.assert_array_equal(nominal.accelerations(lon[0], [limit + 0.3, 1.4]),
                                  nominal.accelerations(lon[0], [limit, 1.0]))


LIMITS = SafetyLimits(ground_z=1.0, max_tilt_from_vertical=np.radians(60.0), max_body_rate=2.0,
                      max_distance=3.0, wall=WindWall(x=2.0))
CHECK_STATES = np.array([
    [0.0, -1.0, 0.0, 0.0, 1.5, 0.0],   # fine
    [0.0, 1.5, 0.0, 0.0, 1.5, 0.0],    # below the ground
    [-2.9, -1.0, 0.0, 0.0, 1.5, 0.0],  # outside the flight volume (3.07 m)
    [0.0, -1.0, 0.0, 0.0, 0.3, 0.0],   # tilted 72.8° from vertical
    [0.0, -1.0, 0.0, 0.0, 1.5, -2.5],  # pitch rate beyond the limit
    [0.0, -1.0, np.nan, 0.0, 1.5, 0.0],  # non-finite
    [2.25, -1.0, 0.0, 0.0, 1.5, 0.0],  # past the wall
    [0.0, 2.5, 0.0, 0.0, 0.3, 0.0],    # below the ground and tilted: the ground first
])
EXPECTED_REASONS = [
    None,
    "ground impact at t=0.000 s (z=1.50 m ≥ ground 1.0 m)",
    "vehicle left the 3.0 m flight volume at t=0.000 s",
    "attitude runaway at t=0.000 s: nose 72.8° from vertical > 60°",
    "attitude runaway at t=0.000 s: body rate 2.5 rad/s > 2.0",
    "state became non-finite at t=0.000 s",
    "hit the wind wall at t=0.000 s (x=2.250 m, 0.250 m past the wall plane at x=2 m)",
    "ground impact at t=0.000 s (z=2.50 m ≥ ground 1.0 m)",
]


@pytest.mark.parametrize("model", ["3dof", "6dof"])
def test_row_stops_give_each_rows_check_with_the_texts(params, model):
    batch, singles = _batch_and_singles(params, model, CHECK_STATES,
                                        np.zeros((len(CHECK_STATES), 4)), LIMITS)
    stops = batch.row_stops()
    assert [None if s is None else s.reason for s in stops] == EXPECTED_REASONS
    for row, single in enumerate(singles):
        assert single.row_stops() == [stops[row]]
        assert single.check() == stops[row]
    assert stops[6].outcome is Outcome.HIT_WIND_WALL
    assert {s.outcome for i, s in enumerate(stops) if s is not None and i != 6} == {
        Outcome.DIVERGED}


def test_batch_check_reports_the_first_failing_check_with_the_worst_row(params):
    """Over a batch: the check first in order that any row fails, the worst value among the
    rows failing it (deepest ground impact, largest tilt)."""
    def check(rows):
        batch = PlantSimulator(params, "3dof", limits=LIMITS)
        batch.reset(CHECK_STATES[rows], np.zeros((len(rows), 4)))
        return batch.check()
    assert check([0, 3, 1, 7]) == RunStop(Outcome.DIVERGED, EXPECTED_REASONS[7])
    assert check([0, 4, 3]) == RunStop(Outcome.DIVERGED, EXPECTED_REASONS[3])
    assert check([4, 1, 5]).reason == EXPECTED_REASONS[5]
    assert check([0, 0]) is None
    tilted = CHECK_STATES[[3, 3]].copy()
    tilted[1, 4] = 0.1  # 84.3° from vertical: the worse of the two
    batch = PlantSimulator(params, "3dof", limits=LIMITS)
    batch.reset(tilted, np.zeros((2, 4)))
    assert batch.check().reason == (
        f"attitude runaway at t=0.000 s: nose {math.degrees(math.pi / 2 - 0.1):.1f}° from "
        "vertical > 60°")


def test_sanitize_command_rejects_clamps_and_passes_as_before(params):
    sim = PlantSimulator(params)
    limit = params.servo_max_deflection
    clean = sim.sanitize_command([0.1, -0.1, 0.4, 0.6])
    assert clean.reason is None and clean.clamped == 0
    np.testing.assert_array_equal(clean.command, [0.1, -0.1, 0.4, 0.6])
    clamped = sim.sanitize_command(np.array([1.0, -0.1, -0.2, 1.5]))
    np.testing.assert_array_equal(clamped.command, [limit, -0.1, 0.0, 1.0])
    assert clamped.clamped == 3
    assert clamped.reason == "clamped out-of-range left_servo=1, left_motor=-0.2, right_motor=1.5"
    bad = sim.sanitize_command([0.0, np.inf, np.nan, 0.5])
    assert bad.command is None and bad.reason == "non-finite command on right_servo, left_motor"
    assert sim.sanitize_command([0.0, 0.0, 0.5]).reason.startswith("command has 3 values")


def test_one_run_imu_draws_equal_a_batch_of_one():
    noise = ImuNoise(gyro_noise=0.01, gyro_bias=0.003, accel_noise=0.1, accel_bias=0.02)
    single, batch = ImuModel(noise, 7), ImuModel(noise, [7])
    rates, force = np.array([0.1, -0.2, 0.3]), np.array([9.0, 0.1, -2.0])
    for _ in range(5):
        gyro_s, accel_s = single.measure(rates, force)
        gyro_b, accel_b = batch.measure(rates[None], force[None])
        np.testing.assert_array_equal(gyro_s, gyro_b[0])
        np.testing.assert_array_equal(accel_s, accel_b[0])


def test_cached_derived_parameters_follow_scaled_copies(params):
    # Read (and so cache) the originals first: a copy must not inherit the cached values.
    assert params.aerodynamic_centre_offset == -params.static_margin * params.mean_chord
    original_disk_area, original_wash = params.propeller_disk_area, params.wash_factor
    wider = params.scaled(static_margin=2.0, propeller_diameter=0.5)
    assert wider.aerodynamic_centre_offset == pytest.approx(
        2.0 * params.aerodynamic_centre_offset, rel=1e-15)
    assert wider.propeller_disk_area == pytest.approx(0.25 * original_disk_area, rel=1e-15)
    assert wider.wash_factor == pytest.approx(2.0 * original_wash, rel=1e-15)  # S_wet ∝ D
    assert params.scaled(air_density=0.0).wash_factor == 0.0  # vacuum: no slipstream
    assert wider == params.scaled(static_margin=2.0, propeller_diameter=0.5)  # fields only


def test_imu_noise_drawn_for_a_chunk_is_the_noise_drawn_tick_by_tick() -> None:
    """ImuModel.draw_noise(samples) (the batch engine's chunk) gives the gyro and accelerometer
    noise that as many draw_noise() calls give, and leaves the generators in the same place."""
    from stvtol_dynamics.imu import ImuModel, ImuNoise

    chunk, ticks = ImuModel(ImuNoise(), [1, 2, 3]), ImuModel(ImuNoise(), [1, 2, 3])
    gyro, accel = chunk.draw_noise(25)
    for k in range(25):
        g, a = ticks.draw_noise()
        assert np.array_equal(gyro[k], g) and np.array_equal(accel[k], a)
    assert np.array_equal(chunk.draw_noise()[0], ticks.draw_noise()[0])
