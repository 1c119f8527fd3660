"""Physical Dryden wind: spectra (Welch) and variances against MIL-F-8785C theory, the
first-order option's autocorrelation, frames, reproducibility (docs/design.md §6)."""

import numpy as np
import pytest
import scipy.signal

from stvtol_wind.dryden_wind import DrydenWind, DrydenWindParameters
from stvtol_wind.mil8785c import low_altitude_scales
from stvtol_wind.shaping_filters import (
    FIRST_ORDER,
    SECOND_ORDER,
    NormalisedFilter,
    psd_first_order,
    psd_second_order,
    transfer_function,
)

ALTITUDE = 20.0  # m  → L_w = 20 m, L_u = L_v ≈ 116 m
AIRSPEED = 20.0  # m/s → T_w = 1 s, T_u ≈ 5.8 s
DT = 0.05  # s (fs = 20 Hz)
ROWS, STEPS = 32, 16384


def mil8785c_reference(altitude_m, w20):
    """MIL-F-8785C low altitude transcribed here (h in ft): σ_w = 0.1 W₂₀,
    σ_u = σ_v = σ_w/(0.177 + 0.000823h)^0.4, L_w = h, L_u = L_v = h/(0.177 + 0.000823h)^1.2;
    returns (σ_u, σ_v, σ_w) [m/s] and (L_u, L_v, L_w) [m] (no code shared with the model)."""
    h = altitude_m / 0.3048
    base = 0.177 + 0.000823 * h
    sigma_w = 0.1 * w20
    sigma_uv = sigma_w / base**0.4
    length_uv = h / base**1.2 * 0.3048
    return (sigma_uv, sigma_uv, sigma_w), (length_uv, length_uv, h * 0.3048)


def dryden_psd_reference(omega, sigma, length, speed, second_order):
    """One-sided Dryden PSD per rad/s (MIL-F-8785C; MIL-HDBK-1797 p. 678): first order
    σ²(2L/πV)/(1 + (Lω/V)²); second order σ²(L/πV)(1 + 3(Lω/V)²)/(1 + (Lω/V)²)²."""
    x2 = (length * omega / speed) ** 2
    if second_order:
        return sigma**2 * length / (np.pi * speed) * (1 + 3 * x2) / (1 + x2) ** 2
    return sigma**2 * 2 * length / (np.pi * speed) / (1 + x2)


def generate(parameters, seeds, steps, dt, altitude=ALTITUDE, airspeed=AIRSPEED):
    model = DrydenWind(parameters, seeds, altitude_m=altitude)
    out = np.empty(model.batch_shape + (steps, 3))
    for k in range(steps):
        model.step(dt, altitude, airspeed)
        out[..., k, :] = model.turbulence
    return out


@pytest.fixture(scope="module")
def dryden_series():
    # W20 = 10 m/s, zero mean wind: turbulence only; 32 runs × 819 s
    return generate(DrydenWindParameters(wind_speed_20ft=10.0), np.arange(ROWS), STEPS, DT)


def test_welch_psd_matches_the_dryden_spectra_over_a_band(dryden_series):
    sigmas, lengths = mil8785c_reference(ALTITUDE, 10.0)
    frequency, psd_hz = scipy.signal.welch(dryden_series, fs=1.0 / DT, nperseg=4096, axis=-2)
    psd_hz = psd_hz.mean(axis=0)  # average over the 32 runs: 32 × 7 segments ≈ 220
    omega = 2.0 * np.pi * frequency
    measured = psd_hz / (2.0 * np.pi)  # one-sided per Hz → one-sided per rad/s
    theory = np.stack(
        [dryden_psd_reference(omega, sigmas[i], lengths[i], AIRSPEED, second_order=i > 0)
         for i in range(3)],
        axis=-1,
    )
    # Band 0.02–2 Hz (below 0.02 Hz too few segments resolve the u corner; above 2 Hz the
    # sampled spectrum starts to feel aliasing). Ten log-spaced sub-bands; each sub-band mean
    # of the ratio measured/theory averages ≥ 4 bins × 220 segments → std ≤ 3.5 %; tolerance
    # 12 % per sub-band (> 3σ), and the whole band within 5 %.
    edges = np.geomspace(0.02, 2.0, 11)
    ratios = []
    for low, high in zip(edges[:-1], edges[1:], strict=True):
        band = (frequency >= low) & (frequency < high)
        ratio = measured[band].mean(axis=0) / theory[band].mean(axis=0)
        ratios.append(ratio)
        np.testing.assert_allclose(ratio, 1.0, atol=0.12, err_msg=f"band {low:.3f}-{high:.3f} Hz")
    assert np.allclose(np.mean(ratios, axis=0), 1.0, atol=0.05)


def test_stationary_variances_match_mil8785c_intensities(dryden_series):
    sigmas, _ = mil8785c_reference(ALTITUDE, 10.0)
    variance = dryden_series.var(axis=(0, 1))
    # effective samples ≈ 32·819 s/(2T): ≥ 2200 for u → std of variance ≈ 3 %; tol 12 %
    np.testing.assert_allclose(variance, np.square(sigmas), rtol=0.12)


def test_scales_kernel_matches_the_reference_transcription():
    for altitude in (3.5, 20.0, 150.0, 290.0):  # 10 ft < h < 1000 ft: no clamp
        sigmas, lengths = mil8785c_reference(altitude, 7.0)
        scales = low_altitude_scales(altitude, 7.0)
        np.testing.assert_allclose(scales.sigmas, sigmas, rtol=1e-14)
        np.testing.assert_allclose(scales.lengths, lengths, rtol=1e-14)


def test_first_order_option_has_exponential_autocorrelation():
    steps, dt = 4000, 0.05
    series = generate(DrydenWindParameters(wind_speed_20ft=10.0, shaping=FIRST_ORDER),
                      np.arange(64), steps, dt)
    (_, _, sigma_w), (_, _, length_w) = mil8785c_reference(ALTITUDE, 10.0)
    T_w = length_w / AIRSPEED  # 1 s
    w = series[..., 2]
    variance = np.mean(w * w)
    assert variance == pytest.approx(sigma_w**2, rel=0.08)  # std ≈ 1.8 %
    for lag_over_T in (0.5, 1.0, 2.0):
        lag = round(lag_over_T * T_w / dt)
        rho = np.mean(w[:, lag:] * w[:, :-lag]) / variance
        assert rho == pytest.approx(np.exp(-lag_over_T), abs=0.05)


def test_second_order_autocorrelation_differs_from_first_order():
    # Dryden v/w: R(τ)/σ² = (1 − τ/(2T)) e^{−τ/T}; at τ = T that is 0.184 (first order: 0.368)
    steps, dt = 4000, 0.05
    series = generate(DrydenWindParameters(wind_speed_20ft=10.0), np.arange(64), steps, dt)
    w = series[..., 2]
    lag = round(1.0 / dt)
    rho = np.mean(w[:, lag:] * w[:, :-lag]) / np.mean(w * w)
    assert rho == pytest.approx(0.5 * np.exp(-1.0), abs=0.05)


@pytest.mark.parametrize("order", [FIRST_ORDER, SECOND_ORDER])
def test_normalised_filters_have_unit_variance_and_the_dimensional_filter_gives_the_spectrum(
    order,
):
    normalised = NormalisedFilter(order)
    assert (normalised.C @ normalised.stationary_covariance @ normalised.C.T)[0, 0] == (
        pytest.approx(1.0, rel=1e-12)
    )
    omega = np.geomspace(1e-3, 1e2, 50)
    _, response = transfer_function(order, 1.7, 40.0, 8.0).freqresp(omega)
    spectrum = psd_first_order if order == FIRST_ORDER else psd_second_order
    np.testing.assert_allclose(np.abs(response) ** 2 / np.pi, spectrum(omega, 1.7, 40.0, 8.0),
                               rtol=1e-10)


def test_discretisation_is_exact_in_distribution():
    # one step of r keeps the stationary covariance: Φ P Φᵀ + Q = P
    normalised = NormalisedFilter(SECOND_ORDER)
    P = normalised.stationary_covariance
    for r in (1e-4, 0.3, 5.0):
        transition, factor = normalised.discretise(r)
        np.testing.assert_allclose(transition @ P @ transition.T + factor @ factor.T, P,
                                   atol=1e-9)


def test_mean_wind_and_direction_in_ned():
    calm_turbulence = dict(wind_speed_20ft=0.0, mean_wind_speed=4.0)
    from_north = DrydenWind(DrydenWindParameters(**calm_turbulence), 1)
    np.testing.assert_allclose(from_north.step(0.01, 10.0, 4.0), [-4.0, 0.0, 0.0], atol=1e-12)
    from_east = DrydenWind(
        DrydenWindParameters(**calm_turbulence, mean_wind_from_direction=np.pi / 2), 1
    )
    np.testing.assert_allclose(from_east.step(0.01, 10.0, 4.0), [0.0, -4.0, 0.0], atol=1e-12)
    axes = from_east.parameters.turbulence_axes()
    np.testing.assert_allclose(axes.T @ axes, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(axes[:, 0], [0.0, -1.0, 0.0], atol=1e-12)  # u along the wind


def test_airspeed_is_relative_to_the_mean_wind_and_floored():
    model = DrydenWind(DrydenWindParameters(mean_wind_speed=3.0, min_airspeed=0.5), 0)
    assert model.airspeed_for(np.array([-3.0, 0.0, 0.0])) == pytest.approx(0.5)
    assert model.airspeed_for(np.zeros(3)) == pytest.approx(3.0)


def test_batch_row_equals_the_same_seed_alone_with_varying_inputs():
    parameters = DrydenWindParameters(wind_speed_20ft=8.0, mean_wind_speed=2.0)
    rng = np.random.default_rng(99)
    altitudes = rng.uniform(1.0, 60.0, size=(200, 3))
    speeds = rng.uniform(0.0, 10.0, size=(200, 3))
    batch = DrydenWind(parameters, np.array([4, 5, 6]), altitude_m=altitudes[0])
    alone = DrydenWind(parameters, 5, altitude_m=altitudes[0, 1])
    for h, v in zip(altitudes, speeds, strict=True):
        out_batch = batch.step(0.005, h, v)
        out_alone = alone.step(0.005, h[1], v[1])
        np.testing.assert_array_equal(out_batch[1], out_alone)


def test_same_seed_same_series_different_seed_different_series():
    parameters = DrydenWindParameters()
    a = generate(parameters, 1, 50, 0.005)
    b = generate(parameters, 1, 50, 0.005)
    c = generate(parameters, 2, 50, 0.005)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


@pytest.mark.parametrize(
    ("key", "value"),
    [("wind_speed_20ft", -1.0), ("min_airspeed", 0.0), ("shaping", "third_order"),
     ("mean_wind_speed", np.inf)],
)
def test_invalid_parameters_are_refused_with_the_key(key, value):
    with pytest.raises(ValueError, match=key):
        DrydenWindParameters(**{key: value})


def test_nan_airspeed_or_negative_dt_is_refused():
    model = DrydenWind(DrydenWindParameters(), 0)
    with pytest.raises(ValueError, match="airspeed"):
        model.step(0.01, 10.0, np.nan)
    with pytest.raises(ValueError, match="dt"):
        model.step(-0.01, 10.0, 1.0)
