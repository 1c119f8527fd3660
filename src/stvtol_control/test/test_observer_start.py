"""The observers start from the first measurement and the trim, in the core; written without
specific aerodynamic numbers. That the closed loop then has no start transient is checked on the
engine: src/stvtol_campaign/test/test_closed_loops.py."""

from __future__ import annotations

import numpy as np
import pytest

from stvtol_control.allocation import longitudinal_of
from stvtol_control.model import full_state
from stvtol_control.observers import ObserverConfig, make_observer
from stvtol_dynamics import layout as L
from stvtol_dynamics.simulator import PlantSimulator
from stvtol_dynamics.trim import hover_trim

DT = 0.005


@pytest.mark.parametrize("kind", ["scfo", "leso", "lesof"])
@pytest.mark.parametrize("actuator_model", [False, True])
def test_the_first_measurement_starts_the_estimate_at_rest_on_the_trim(model, kind,
                                                                       actuator_model):
    observer = make_observer(kind, model, ObserverConfig(actuator_model=actuator_model),
                             batch_shape=(2,))
    assert not observer.started.any()
    u = model.reference_input + np.array([0.01, -0.02])  # the command being held
    y = np.array([[model.trim.pitch + 0.003, -1.0], [np.nan, np.nan]])
    rates = np.array([[0.02, -0.05], [0.1, 0.1]])
    horizontal = np.array([[0.1, 0.0], [0.0, 0.0]])
    x_hat, d_hat = observer.update(y, u, DT, horizontal, rates)
    np.testing.assert_array_equal(observer.started, [True, False])
    np.testing.assert_array_equal(x_hat[0, :2], y[0])  # x̂₁ = the measurement
    np.testing.assert_array_equal(x_hat[0, 2:], rates[0])  # x̂₂ = the measured rates
    # x̂₃ holds the command: x̂₂ would not move (x̂₃ + b(x̂, u) = 0), no rate state.
    _, b = model.split(full_state(y[0], rates[0], horizontal[0]), u)
    np.testing.assert_allclose(observer.total[0] + b, 0.0, atol=1e-12)
    if observer.order == 4:
        np.testing.assert_array_equal(observer.z[0, 3], 0.0)
    # d̂ in the ground truth's convention: what holds the vehicle at rest, −a(x̂, u).
    a = model.accelerations(full_state(y[0], rates[0], horizontal[0]), u)
    np.testing.assert_allclose(d_hat[0], -a, atol=1e-12)
    np.testing.assert_array_equal(observer.actuators.state[0], u)
    # The row without a measurement waits; its first measurement starts it the same way.
    observer.update(np.array([y[0], [model.trim.pitch, -2.0]]), u, DT, horizontal, rates)
    assert observer.started.all()
    np.testing.assert_array_equal(observer.estimate[1], [model.trim.pitch, -2.0, 0.1, 0.1])


def test_a_batch_row_starts_like_the_single_run(model):
    batch = make_observer("scfo", model, ObserverConfig(actuator_model=True), (3,))
    single = make_observer("scfo", model, ObserverConfig(actuator_model=True))
    rng = np.random.default_rng(4)
    u = model.reference_input
    for k in range(20):
        y = np.array([model.trim.pitch, -1.0]) + 0.002 * rng.standard_normal(2)
        rows = np.stack([y if k >= 2 else np.full(2, np.nan), y, y])
        x_batch, d_batch = batch.update(rows, np.tile(u, (3, 1)), DT, rates=np.zeros((3, 2)))
        x_single, d_single = single.update(rows[0], u, DT, rates=np.zeros(2))
        np.testing.assert_allclose(x_batch[0], x_single, rtol=0, atol=1e-12)
        np.testing.assert_allclose(d_batch[0], d_single, rtol=0, atol=1e-12)


def test_explicit_reset_and_taking_over_an_estimate_count_as_started(model):
    observer = make_observer("leso", model, ObserverConfig())
    observer.reset(model.hover_x1)
    assert observer.started.all()
    waiting = make_observer("scfo", model, ObserverConfig(), (2,))
    waiting.update(np.array([[1.5, -1.0], [np.nan, np.nan]]), model.reference_input, DT)
    successor = make_observer("lesof", model, ObserverConfig(), (2,))
    successor.load_state(waiting.z, waiting.horizontal, waiting.started)
    np.testing.assert_array_equal(successor.started, [True, False])
    successor.wait_for_measurement()
    assert not successor.started.any()


def test_a_start_on_a_wind_trim_is_a_converged_start(params, model):
    """Held on a wind trim, the observer starts with d̂ = the plant's true disturbance there
    (a start on a wind trim is a converged start: no extra start code in any loop)."""
    wind = np.array([-1.0, 0.0, 0.0])
    trim = hover_trim(params, wind)
    plant = PlantSimulator(params)
    start = trim.longitudinal_state()
    plant.reset(start, trim.actuator_state(params))
    truth = plant.true_disturbance(trim.command(), wind, np.zeros(3))
    observer = make_observer("scfo", model, ObserverConfig(actuator_model=True))
    _, d_hat = observer.update([start[L.LON_PITCH], start[L.LON_Z]],
                               longitudinal_of(trim.command()), DT,
                               horizontal=[start[L.LON_X], start[L.LON_U]],
                               rates=[start[L.LON_PITCH_RATE], start[L.LON_W]])
    np.testing.assert_allclose(d_hat, truth[[L.D_Q, L.D_W]], atol=1e-6)
    assert np.abs(truth[[L.D_Q, L.D_W]]).max() > 0.1  # the wind really is in it
