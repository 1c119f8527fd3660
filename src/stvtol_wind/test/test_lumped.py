"""Lumped Dryden (OU) disturbance: stationary variance, autocorrelation, exact discretisation,
batch reproducibility, parameter validation (docs/design.md §6 lumped mode)."""

import numpy as np
import pytest

from stvtol_wind.lumped import D_Q, D_W, LumpedDryden, LumpedDrydenParameters

PARAMS = LumpedDrydenParameters(sigma_q=1.5, length_q=5.0, sigma_w=0.4, length_w=10.0,
                                airspeed=5.0)  # T_q = 1 s, T_w = 2 s


def simulate(parameters, seeds, steps, dt):
    model = LumpedDryden(parameters, seeds)
    series = [model.value]
    for _ in range(steps):
        series.append(model.step(dt))
    return np.stack(series, axis=-2)  # batch + (steps + 1, 2)


@pytest.fixture(scope="module")
def series():
    return simulate(PARAMS, np.arange(400), 2000, 0.02)  # 400 runs × 40 s


def test_stationary_variance_and_zero_mean(series):
    # 400 runs × 40 s; effective samples per run ≈ 40 s / 2T → relative std of the variance
    # estimate ≈ √(2·2T/(40·400)) ≤ 2.2 % (T = 2 s): tolerance 8 % (≈ 4σ).
    variance = series.var(axis=(0, 1))
    assert variance[D_Q] == pytest.approx(PARAMS.sigma_q**2, rel=0.08)
    assert variance[D_W] == pytest.approx(PARAMS.sigma_w**2, rel=0.08)
    assert abs(series[..., D_Q].mean()) < 0.05 * PARAMS.sigma_q
    assert abs(series[..., D_W].mean()) < 0.05 * PARAMS.sigma_w


@pytest.mark.parametrize("lag_over_T", [0.5, 1.0, 2.0])
def test_autocorrelation_is_exponential_with_correlation_time_l_over_v(series, lag_over_T):
    dt = 0.02
    for channel, sigma, T in ((D_Q, PARAMS.sigma_q, 1.0), (D_W, PARAMS.sigma_w, 2.0)):
        lag = round(lag_over_T * T / dt)
        x = series[..., channel]
        rho = np.mean(x[:, lag:] * x[:, :-lag]) / sigma**2
        # theory exp(−τ/T); estimator std ≲ 0.015 here: tolerance 0.05 absolute
        assert rho == pytest.approx(np.exp(-lag_over_T), abs=0.05)


def test_channels_are_independent(series):
    correlation = np.mean(series[..., D_Q] * series[..., D_W]) / (PARAMS.sigma_q * PARAMS.sigma_w)
    assert abs(correlation) < 0.05


def test_discretisation_is_exact_for_a_large_step():
    # Δt = T_q: exact a = e^-1 = 0.368 (Euler would give 0); stationarity holds at any Δt.
    x = simulate(PARAMS, np.arange(300), 400, 1.0)[..., D_Q]
    lag1 = np.mean(x[:, 1:] * x[:, :-1]) / np.mean(x * x)
    assert lag1 == pytest.approx(np.exp(-1.0), abs=0.03)
    assert np.mean(x * x) == pytest.approx(PARAMS.sigma_q**2, rel=0.06)


def test_batch_row_equals_the_same_seed_alone():
    batch = simulate(PARAMS, np.array([3, 7, 11]), 300, 0.005)
    alone = simulate(PARAMS, 7, 300, 0.005)
    np.testing.assert_array_equal(batch[1], alone)
    assert not np.array_equal(batch[0], batch[1])


def test_sigma_change_scales_the_output_immediately():
    model = LumpedDryden(PARAMS, 5)
    before = model.value.copy()
    model.set_parameters(LumpedDrydenParameters(sigma_q=3.0, length_q=5.0, sigma_w=0.8,
                                                length_w=10.0, airspeed=5.0))
    np.testing.assert_allclose(model.value, 2.0 * before)


@pytest.mark.parametrize(
    ("key", "value"),
    [("sigma_q", -0.1), ("sigma_w", np.nan), ("length_q", 0.0), ("length_w", -5.0),
     ("airspeed", 0.0)],
)
def test_invalid_parameters_are_refused_with_the_key(key, value):
    with pytest.raises(ValueError, match=key):
        LumpedDrydenParameters(**{key: value})
