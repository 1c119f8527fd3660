"""Constant-velocity Kalman filter: exactness, matrix-form reference, Riccati steady state,
batching, noise figures."""

from __future__ import annotations

import numpy as np
import pytest
from mocap_reference import kalman_predict, kalman_update

from stvtol_mocap_bridge import cv_filter

DT = 0.005
R = 1e-6  # (1 mm)²
Q = 0.3


def run_filter(measurements, dt=DT, q=Q, r=R, rate_std=1.0):
    """Filter an (N, 3) measurement series; returns states (N, 2, 3) and the last covariance."""
    state = np.vstack([measurements[0], np.zeros(3)])
    cov = cv_filter.initial_covariance(r, rate_std)
    states = [state]
    for z in measurements[1:]:
        prior, prior_cov = cv_filter.predict(state, cov, dt, q)
        state, cov = cv_filter.update(prior, prior_cov, z - prior[0], r)
        states.append(state)
    return np.array(states), cov


def test_noise_free_constant_velocity_is_recovered():
    t = np.arange(400) * DT
    velocity = np.array([0.5, -1.0, 0.2])
    states, _ = run_filter(t[:, None] * velocity + np.array([1.0, 2.0, 3.0]))
    np.testing.assert_allclose(states[-1, 1], velocity, atol=1e-6)


def test_covariance_converges_to_riccati_solution():
    _, cov = run_filter(np.zeros((3000, 3)))
    _, posterior = cv_filter.steady_state_covariance(DT, Q, R)
    np.testing.assert_allclose(cov, posterior, rtol=1e-8)
    assert np.allclose(cov, cov.T)


def test_batched_update_equals_single_updates_bit_for_bit():
    rng = np.random.default_rng(1)
    states = rng.normal(size=(4, 2, 3))
    a = rng.normal(size=(4, 2, 2))
    covs = a @ np.swapaxes(a, -1, -2) + np.eye(2)
    dts = np.array([0.005, 0.01, 0.02, 0.3])
    residuals = rng.normal(size=(4, 3))
    batch_prior, batch_prior_cov = cv_filter.predict(states, covs, dts, Q)
    batch_state, batch_cov = cv_filter.update(batch_prior, batch_prior_cov, residuals, R)
    for i in range(4):
        prior, prior_cov = cv_filter.predict(states[i], covs[i], dts[i], Q)
        state, cov = cv_filter.update(prior, prior_cov, residuals[i], R)
        # One kernel for a row and for a batch: equal bit for bit.
        assert np.array_equal(batch_state[i], state) and np.array_equal(batch_cov[i], cov)


def test_noise_only_velocity_error_matches_lyapunov_prediction():
    # Tolerance 10 %: 3 axes × 20 000 samples, correlation time of the error ≈ 1/(K₂Δt) ≈ 7
    # samples, so ≈ 8 000 effective samples and a standard error of the std ≈ 1 %.
    rng = np.random.default_rng(12)
    n = 20_000
    velocity = np.array([0.3, 0.0, -0.4])
    truth = np.arange(n)[:, None] * DT * velocity
    states, _ = run_filter(truth + 1e-3 * rng.standard_normal((n, 3)))
    errors = states[500:, 1] - velocity
    predicted_std, _ = cv_filter.steady_state_error_figures(DT, Q, R)
    assert np.std(errors) == pytest.approx(predicted_std, rel=0.10)
    # ... and a first difference would be ≈ √2·σ/Δt = 0.28 m/s, far worse.
    finite_difference = np.diff(truth + 1e-3 * rng.standard_normal((n, 3)), axis=0) / DT
    assert np.std(finite_difference - velocity) > 5.0 * predicted_std


def test_constant_acceleration_lag_matches_prediction():
    t = np.arange(4000) * DT
    acceleration = 2.0
    states, _ = run_filter(0.5 * acceleration * t[:, None] ** 2 * np.ones(3))
    _, lag_per_acceleration = cv_filter.steady_state_error_figures(DT, Q, R)
    error = states[-1, 1, 0] - acceleration * t[-1]
    assert error == pytest.approx(lag_per_acceleration * acceleration, rel=1e-3)
    assert error < 0.0


def test_filter_equals_the_matrix_form_kalman_filter_on_a_seeded_series():
    # The compiled filter (products written out, shared P) against a test-local Kalman filter in
    # matrix form (mocap_reference.kalman_*: F, Q, H matrices, NumPy products), per axis, over
    # varied Δt, q and r on a seeded noisy series. Rounding only: rtol 1e-12 (atol 1e-15 for
    # the near-zero rates at the start).
    rng = np.random.default_rng(2)
    for dt, q, r in ((0.005, Q, R), (0.01, 3.0, 4e-6), (0.0033, 0.05, 1e-4), (0.2, Q, R)):
        series = np.cumsum(rng.normal(scale=0.01, size=(60, 3)), axis=0)
        state = np.vstack([series[0], np.zeros(3)])
        cov = cv_filter.initial_covariance(r, 0.7)
        reference_state, reference_cov = state.copy(), cov.copy()
        for z in series[1:]:
            state, cov = cv_filter.predict(state, cov, dt, q)
            state, cov = cv_filter.update(state, cov, z - state[0], r)
            reference_state, reference_cov = kalman_predict(reference_state, reference_cov, dt,
                                                            q)
            reference_state, reference_cov = kalman_update(reference_state, reference_cov, z, r)
            np.testing.assert_allclose(state, reference_state, rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(cov, reference_cov, rtol=1e-12)
