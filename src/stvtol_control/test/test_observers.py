"""Observer cores: SCFO ≡ LESO in the degenerate case, fal, NaN rows, batch = single,
convergence on a known plant with step, ramp and sine disturbances."""

import numpy as np
import pytest

from stvtol_control.controller import ControllerConfig
from stvtol_control.gains import leso_gains
from stvtol_control.observers import LESO, LESOF, SCFO, ObserverConfig, fal, make_observer
from stvtol_control.simulation import MeasurementNoise, Scenario, run

DT = 0.005


def noisy_sequence(model, n=400, seed=3):
    """A plausible measured hover sequence (θ, z) and command sequence (δ, σ_T)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    y = np.stack([model.trim.pitch + 0.05 * np.sin(3 * t) + 0.002 * rng.standard_normal(n),
                  -0.3 * t**2 + 0.001 * rng.standard_normal(n)], axis=-1)
    u = model.reference_input + np.stack([0.05 * np.sin(5 * t), 0.05 * np.cos(2 * t)], -1)
    return y, u


def test_scfo_without_jacobians_and_beta4_equals_leso_sample_for_sample(model):
    w = 20.0
    config = ObserverConfig(omega=w, dt=DT, use_jacobians=False)
    leso = LESO(model, config)
    scfo = SCFO(model, config, gains=np.tile(np.append(leso_gains(w), 0.0), (2, 1)))
    y, u = noisy_sequence(model)
    horizontal = np.array([0.1, 0.2])
    for k in range(len(y)):
        x_leso, d_leso = leso.update(y[k], u[k], DT, horizontal)
        x_scfo, d_scfo = scfo.update(y[k], u[k], DT, horizontal)
        np.testing.assert_array_equal(x_scfo, x_leso)
        np.testing.assert_array_equal(d_scfo, d_leso)
    assert np.abs(d_leso).max() > 0.0  # the sequence exercised the observers


def test_full_scfo_differs_from_leso(model):
    y, u = noisy_sequence(model)
    leso = LESO(model, ObserverConfig())
    scfo = SCFO(model, ObserverConfig())
    for k in range(len(y)):
        leso.update(y[k], u[k], DT)
        scfo.update(y[k], u[k], DT)
    assert np.abs(scfo.estimate - leso.estimate).max() > 1e-6


def test_fal_matches_its_definition():
    delta = 0.1
    e = np.array([-1.0, -0.1, -0.05, 0.0, 0.02, 0.1, 4.0])
    expected = [-1.0, -0.1 / 0.1**0.5, -0.05 / 0.1**0.5, 0.0, 0.02 / 0.1**0.5, 0.1 / 0.1**0.5,
                2.0]
    np.testing.assert_allclose(fal(e, 0.5, delta), expected)
    # Continuous at |e| = δ, and the small-error slope is δ^(α−1).
    assert fal(delta, 0.25, delta) == pytest.approx(delta**0.25)
    assert fal(1e-6, 0.25, delta) / 1e-6 == pytest.approx(delta**-0.75)


@pytest.mark.parametrize("kind", ["scfo", "leso", "lesof"])
def test_nan_rows_only_predict_and_batch_rows_equal_single_runs(model, kind):
    y, u = noisy_sequence(model, n=100)
    batch = make_observer(kind, model, ObserverConfig(), batch_shape=(2,))
    single = make_observer(kind, model, ObserverConfig())
    for k in range(len(y)):
        rows = np.stack([y[k], y[k] if k % 3 else np.full(2, np.nan)])
        x_batch, d_batch = batch.update(rows, np.stack([u[k], u[k]]), DT)
        x_single, d_single = single.update(y[k], u[k], DT)
        assert np.array_equal(x_batch[0], x_single)
        assert np.array_equal(d_batch[0], d_single)
    # Row 1 missed every third measurement, so it differs (but stays bounded: 0.25 in rad/s).
    assert 0.0 < np.abs(batch.estimate[1] - batch.estimate[0]).max() < 0.25


def test_reset_starts_with_zero_disturbance_estimate(model):
    observer = SCFO(model, ObserverConfig(), batch_shape=(3,))
    observer.reset(np.tile(model.hover_x1, (3, 1)), np.zeros((3, 2)))
    np.testing.assert_allclose(observer.disturbance, 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="not one of"):
        make_observer("kalman", model, ObserverConfig())


@pytest.fixture(scope="module")
def known_plant_run(params):
    """Noise-free closed loop (PID on the measurement) with injected disturbances: row 0 a
    step (d_w 0.5 m/s², d_q 2 rad/s² at 0.5 s), row 1 a ramp (0.5 m/s³, 1 rad/s³), row 2 a
    0.5 Hz sine (amplitudes 0.5 m/s², 2 rad/s²); all three observers on the same data."""

    def injected(t):
        out = np.zeros((3, 3))
        out[0, 1:] = (0.5, 2.0) if t >= 0.5 else 0.0
        out[1, 1:] = (0.5 * t, 1.0 * t)
        out[2, 1:] = np.array([0.5, 2.0]) * np.sin(np.pi * t)
        return out

    scenario = Scenario(seeds=(0, 1, 2), duration=3.0, controller=ControllerConfig(law="pid"),
                        observers={**{k: (k, ObserverConfig()) for k in ("scfo", "leso", "lesof")},
                                   "scfo+a": ("scfo", ObserverConfig(actuator_model=True))},
                        lumped=None, injected=injected, noise=MeasurementNoise(0, 0, 0, 0))
    result = run(scenario, params)
    assert result.diverged is None
    return result


def worst_error(result, name):
    """max |d̂ − d| over the last second, shape (row, channel (d_q, d_w))."""
    last = result.time >= 2.0
    return np.abs(result.disturbance_estimates[name][last] - result.disturbance[last]).max(0)


@pytest.mark.parametrize("name", ["scfo", "leso", "lesof", "scfo+a"])
def test_every_observer_converges_on_step_ramp_and_sine(known_plant_run, name):
    error = worst_error(known_plant_run, name)
    # Stated bounds (ω_o = 20 rad/s, last second of 3 s): step within 0.05 rad/s² / 0.01 m/s²;
    # ramp within 0.3 / 0.15 (a LESO keeps a steady lag ∝ ḋ/ω_o); sine within 75 % of the
    # amplitude (0.5 Hz is a tenth of ω_o: magnitude and phase errors of the estimate).
    assert error[0, 0] < 0.05 and error[0, 1] < 0.01
    assert error[1, 0] < 0.3 and error[1, 1] < 0.15
    assert error[2, 0] < 0.75 * 2.0 and error[2, 1] < 0.75 * 0.5


def test_scfo_rate_state_removes_the_ramp_lag(known_plant_run):
    scfo, leso = worst_error(known_plant_run, "scfo"), worst_error(known_plant_run, "leso")
    # x̂₄ makes the SCFO exact for ramps (type 2 in the disturbance): bound 0.02 vs LESO's lag.
    assert np.all(scfo[1] < 0.02)
    assert np.all(scfo[1] < 0.2 * leso[1])


@pytest.mark.parametrize("cls", [LESO, LESOF, SCFO])
def test_estimated_states_converge_without_noise(known_plant_run, cls):
    last = known_plant_run.time >= 2.0
    x = known_plant_run.estimates[cls.kind][last]
    truth = known_plant_run.truth[last]
    # q̂ within 0.06 rad/s and ŵ within 0.02 m/s of the truth on all three disturbances.
    assert np.abs(x[..., 2] - truth[..., 5]).max() < 0.06
    assert np.abs(x[..., 3] - truth[..., 3]).max() < 0.02
