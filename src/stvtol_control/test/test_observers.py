"""Observer cores: SCFO ≡ LESO in the degenerate case, fal, NaN rows, batch = single. Their
convergence on step, ramp and sine disturbances in the closed loop runs on the engine:
src/stvtol_campaign/test/test_closed_loops.py."""

import numpy as np
import pytest

from stvtol_control.gains import leso_gains
from stvtol_control.observers import LESO, SCFO, ObserverConfig, fal, make_observer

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
    config = ObserverConfig(omega=20.0)
    batch = make_observer(kind, model, config, batch_shape=(2,))
    single = make_observer(kind, model, config)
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


@pytest.mark.parametrize("kind", ["scfo", "leso", "lesof"])
def test_step_and_run_values_are_update_for_one_run_also_after_replaced_state(model, kind):
    # One run's step calls the kernel's compiled specialisation directly (a batch of one goes
    # through the dispatcher); replacing a state array (reset, load_state, started) must make
    # it look the arguments up again.
    config = ObserverConfig(omega=25.0, dt=DT, actuator_model=True)
    plain = make_observer(kind, model, config, batch_shape=(1,))
    fast = make_observer(kind, model, config)
    y, u = noisy_sequence(model, n=120)
    rates = (0.01, -0.02)
    for k in range(len(y)):
        if k == 40:
            for observer in (plain, fast):
                observer.reset(y[k], horizontal=(0.3, 0.1))
        if k == 80:
            for observer in (plain, fast):
                observer.load_state(observer.z.copy(), observer.horizontal, started=False)
        given_y = y[k] if k % 7 else (np.nan, np.nan)
        x, d = plain.update(given_y, u[k], DT, (0.1 + 0.01 * k, 0.2), rates)
        fast.step(given_y, u[k], DT, (0.1 + 0.01 * k, 0.2), rates)
        estimate, disturbance, horizontal = fast.run_values()
        assert estimate == x[0].tolist() and disturbance == d[0].tolist()
        assert horizontal == plain.horizontal[0].tolist()
    assert fast._kernel.specialised  # the run went through the specialisation
