"""Metric and alignment primitives against hand-computed values."""

import math

import numpy as np
import pytest

from stvtol_analysis.align import hold_align
from stvtol_analysis.metrics import (
    hover_metrics,
    mean_spread,
    percent_reduction,
    rmse,
    sliding_rmse,
    wrap_angle,
)


def test_rmse_ignores_missing_samples():
    assert rmse([3.0, -4.0]) == pytest.approx(math.sqrt(12.5))
    assert rmse([1.0, np.nan, -1.0]) == pytest.approx(1.0)
    assert math.isnan(rmse([np.nan]))


def test_wrap_angle_keeps_errors_small_across_pi():
    assert wrap_angle((math.pi - 0.01) - (-math.pi + 0.01)) == pytest.approx(-0.02)
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-3 * math.pi / 2) == pytest.approx(math.pi / 2)


def test_sliding_rmse_trailing_window():
    s = sliding_rmse([0.0, 0.0, 1.0, 1.0], 2)
    np.testing.assert_allclose(s, [0.0, math.sqrt(0.5), 1.0])
    assert sliding_rmse([1.0], 3).size == 0
    with pytest.raises(ValueError, match="window"):
        sliding_rmse([1.0], 0)


def test_hover_metrics_trapezoid_rmse_max():
    t = [0.0, 1.0, 2.0, 4.0]
    e = [1.0, 3.0, 1.0, 1.0]
    m = hover_metrics(t, e)
    assert m["hover_total"] == pytest.approx(0.5 * (1 + 3) + 0.5 * (3 + 1) + 2 * 1.0)
    assert m["hover_rmse"] == pytest.approx(math.sqrt((1 + 9 + 1 + 1) / 4))
    assert m["hover_max"] == 3.0


def test_reduction_and_spread():
    assert percent_reduction(0.65, 0.42) == pytest.approx(100 * 0.23 / 0.65)
    assert math.isnan(percent_reduction(0.0, 1.0))
    mean, std, n = mean_spread([0.5, 0.6, 0.7, np.nan])
    assert (mean, n) == (pytest.approx(0.6), 3) and std == pytest.approx(0.1)
    assert math.isnan(mean_spread([2.0])[1])


def test_hold_align_exact_and_with_age_limit():
    target = np.array([0, 5, 10, 15], dtype=np.int64)
    source = np.array([1, 6, 11], dtype=np.int64)
    values = np.array([10.0, 20.0, 30.0])
    np.testing.assert_array_equal(hold_align(target, source, values, None),
                                  [np.nan, 10.0, 20.0, 30.0])
    later = np.array([0, 5, 10, 15, 20], dtype=np.int64)
    np.testing.assert_array_equal(hold_align(later, source, values, 4),
                                  [np.nan, 10.0, 20.0, 30.0, np.nan])  # 20 − 11 = 9 > 4
    np.testing.assert_array_equal(hold_align(target, source, values, 3), [np.nan] * 4)
    exact = hold_align(target, target, np.arange(4.0), 0)
    np.testing.assert_array_equal(exact, [0.0, 1.0, 2.0, 3.0])


def test_changes_are_said_in_words_lower_is_better():
    from stvtol_analysis.metrics import change_words

    assert change_words(68.2, 136.0) == "+99.4 % (worse)"
    assert change_words(0.65, 0.42) == "−35.4 % (better)"
    assert change_words(2.0, 2.0) == "+0.0 % (same)"
    assert change_words(0.0, 1.0) == "—"


def test_each_configuration_keeps_its_colour_in_every_figure():
    from stvtol_analysis.figures import label_colours

    observers = label_colours(["SCFO", "LESOF", "LESO"])
    hover = label_colours(["PID", "SSMC"])
    assert observers["SCFO"] == hover["SSMC"] and observers["LESO"] == hover["PID"]
    assert len(set(observers.values())) == 3
    mixed = label_colours(["PID", "ESMC+LESO", "other", "SSMC"])
    assert len(set(mixed.values())) == 4 and mixed["SSMC"] == observers["SCFO"]


def test_zoom_window_is_centred_and_no_longer_than_the_trace():
    from stvtol_analysis.figures import zoom_window

    assert zoom_window(np.linspace(0.0, 20.0, 4001), 2.0) == pytest.approx((9.0, 11.0))
    assert zoom_window(np.linspace(0.0, 1.5, 301), 2.0) == pytest.approx((0.0, 1.5))
