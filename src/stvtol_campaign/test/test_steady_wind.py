"""The steady-wind check: the hold windows of the profile, and both laws holding a still hover
at every steady FAWG level 0–7 m/s (docs/envelope.md's time-domain requirement)."""

from __future__ import annotations

import numpy as np
import pytest

from stvtol_campaign.loop import BatchTraces
from stvtol_campaign.steady_wind import (
    MAX_ALTITUDE_P2P_M,
    MAX_PITCH_P2P_DEG,
    THETA,
    Level,
    Z,
    held_levels,
    level_results,
    markdown_table,
    steady_wind_check,
)
from stvtol_wind.fawg_profile import load_profile


def test_held_levels_of_the_steady_profile():
    levels = held_levels(load_profile("steady_levels"))
    assert [lv.outlet_speed for lv in levels] == [float(v) for v in range(8)]
    assert [(lv.start_s, lv.end_s) for lv in levels] == [
        (0.0, 8.0), *[(10.0 * k, 10.0 * k + 8.0) for k in range(1, 7)], (70.0, 80.0)]


def _traces(pitch: np.ndarray, z: np.ndarray, ticks: int, reason: str | None) -> BatchTraces:
    n = len(pitch)
    truth = np.zeros((n, 1, 6))
    truth[:, 0, THETA], truth[:, 0, Z] = pitch, z
    nan = np.full((n, 1, 3), np.nan)
    return BatchTraces(np.arange(n) * 0.1, truth, truth, truth, nan, nan, nan, nan,
                       np.zeros((n, 1, 4)), np.array([ticks]), [reason], 0)


def test_level_results_measure_the_window_and_fail_a_stopped_run():
    t = np.arange(100) * 0.1
    pitch = np.radians(45.0 + np.where(t >= 7.0, 0.3, 3.0) * np.sin(8 * t))
    z = np.where(t >= 7.0, 0.002, 0.05) * np.sin(8 * t)
    window = (t >= 7.0) & (t < 10.0)
    level = Level(4.0, 2.0, 10.0)
    (result,) = level_results(_traces(pitch, z, 100, None), "ssmc", [1], [level], [4.0])
    # Only the last 3 s count: the large swings before t = 7 s are the transient.
    assert result.pitch_p2p_deg == pytest.approx(np.ptp(np.degrees(pitch[window])))
    assert result.altitude_p2p_m == pytest.approx(np.ptp(z[window]))
    assert result.pitch_p2p_deg < 0.61 and result.passed
    (loose,) = level_results(_traces(pitch, 5 * z, 100, None), "ssmc", [1], [level], [4.0])
    assert loose.altitude_p2p_m > MAX_ALTITUDE_P2P_M and not loose.passed
    (stopped,) = level_results(_traces(pitch, z, 50, "hit the wind wall at t=5 s"), "pid",
                               [1], [level], [4.0])
    assert stopped.reason == "hit the wind wall at t=5 s" and not stopped.passed
    assert "stopped: hit the wind wall" in markdown_table([stopped])


@pytest.mark.slow
@pytest.mark.timeout(900)  # two 80 s runs: minutes of CPU on a 2-core machine
def test_both_laws_hold_a_still_hover_at_every_steady_level():
    results, _ = steady_wind_check(("ssmc", "pid"), seeds=(3,))
    assert len(results) == 16
    table = markdown_table(results)
    for r in results:
        assert r.reason is None, table
        assert r.pitch_p2p_deg <= MAX_PITCH_P2P_DEG, table
        assert r.altitude_p2p_m <= MAX_ALTITUDE_P2P_M, table
