"""MIL-F-8785C low-altitude intensities and scale lengths against hand-computed values."""

import numpy as np
import pytest

from stvtol_wind.mil8785c import FEET_TO_METRES, low_altitude_scales

W20 = 10.0  # m/s → σ_w = 0.1·W20 = 1.0 m/s at any altitude

# Hand computation (h in feet, base = 0.177 + 0.000823·h):
#   h = 100 ft: base = 0.2593; base^0.4 = 0.58280; base^1.2 = 0.19795
#       σ_u = 1.0/0.58280 = 1.71585 m/s; L_u = 100/0.19795 = 505.17 ft = 153.976 m;
#       L_w = 100 ft = 30.48 m
#   h = 500 ft: base = 0.5885; base^0.4 = 0.80891; base^1.2 = 0.52929
#       σ_u = 1.0/0.80891 = 1.23624 m/s; L_u = 500/0.52929 = 944.66 ft = 287.93 m;
#       L_w = 500 ft = 152.4 m
HAND = {
    100.0: {"sigma_u": 1.71585, "length_u_m": 153.976, "length_w_m": 30.48},
    500.0: {"sigma_u": 1.23624, "length_u_m": 287.93, "length_w_m": 152.4},
}


@pytest.mark.parametrize("altitude_ft", sorted(HAND))
def test_intensities_and_scale_lengths_match_hand_computation(altitude_ft):
    expected = HAND[altitude_ft]
    scales = low_altitude_scales(altitude_ft * FEET_TO_METRES, W20)
    rel = 2e-5  # the hand values carry 5-6 significant digits
    assert scales.sigma_w == pytest.approx(1.0, rel=1e-12)
    assert scales.sigma_u == pytest.approx(expected["sigma_u"], rel=rel)
    assert scales.sigma_v == pytest.approx(expected["sigma_u"], rel=rel)
    assert scales.length_u == pytest.approx(expected["length_u_m"], rel=rel)
    assert scales.length_v == pytest.approx(expected["length_u_m"], rel=rel)
    assert scales.length_w == pytest.approx(expected["length_w_m"], rel=1e-12)


def test_altitude_is_clamped_to_the_valid_range():
    low = low_altitude_scales(np.array([-3.0, 0.0, 10 * FEET_TO_METRES]), W20)
    assert np.allclose(low.length_w, 10 * FEET_TO_METRES)
    assert np.allclose(low.sigma_u, low.sigma_u[-1])
    high = low_altitude_scales(np.array([1000 * FEET_TO_METRES, 2000.0]), W20)
    assert high.length_u[0] == pytest.approx(high.length_u[1])
    assert high.length_w[1] == pytest.approx(1000 * FEET_TO_METRES)


def test_vectorised_over_a_batch_of_altitudes():
    altitudes = np.array([[100.0, 500.0]]) * FEET_TO_METRES
    scales = low_altitude_scales(altitudes, W20)
    assert scales.sigmas.shape == (1, 2, 3)
    assert scales.sigmas[0, 1, 0] == pytest.approx(HAND[500.0]["sigma_u"], rel=2e-5)


@pytest.mark.parametrize("w20", [-1.0, np.nan, np.inf])
def test_invalid_w20_is_refused(w20):
    with pytest.raises(ValueError, match="wind_speed_20ft"):
        low_altitude_scales(30.0, w20)


def test_nan_altitude_is_refused():
    with pytest.raises(ValueError, match="altitude"):
        low_altitude_scales(np.nan, 5.0)
