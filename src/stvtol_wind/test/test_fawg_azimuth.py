"""FAWG wall turned by an azimuth (crosswind scenarios, docs/design.md §6 (3), issue 8).

Exact geometric checks: turning the wall by β about the vertical through the origin must
rotate the whole flow field by β (equivariance), keep β = 0 bit-identical, and refuse a
non-finite or out-of-range azimuth. Tolerance 1e-12 m/s: only rounding of one 2×2 rotation.
"""

from __future__ import annotations

import numpy as np
import pytest

from stvtol_wind.fawg_flow import FanJetFlow
from stvtol_wind.fawg_geometry import FanArrayGeometry


def _rz(deg: float) -> np.ndarray:
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.mark.parametrize("azimuth", [15.0, 30.0, 45.0, -60.0])
def test_turned_wall_rotates_the_flow_field(azimuth):
    straight = FanJetFlow(FanArrayGeometry())
    turned = FanJetFlow(FanArrayGeometry(azimuth_deg=azimuth))
    rng = np.random.default_rng(3)
    points = np.column_stack([rng.uniform(-0.5, 1.2, 50), rng.uniform(-0.7, 0.7, 50),
                              rng.uniform(-1.6, -0.4, 50)])
    speeds = rng.uniform(0.0, 8.0, (12, 12))
    expected = straight.wind_at(points, speeds) @ _rz(azimuth).T
    got = turned.wind_at(points @ _rz(azimuth).T, speeds)
    np.testing.assert_allclose(got, expected, atol=1e-12)
    assert np.max(np.linalg.norm(got, axis=1)) > 1.0  # the points are inside the jet


def test_vehicle_at_origin_meets_the_wind_from_the_azimuth():
    flow = FanJetFlow(FanArrayGeometry(azimuth_deg=30.0))
    wind = flow.wind_at(np.array([0.0, 0.0, -1.0]), np.full((12, 12), 6.0))
    speed = np.linalg.norm(wind)
    assert speed > 3.0
    np.testing.assert_allclose(wind / speed, [-np.cos(np.radians(30)), -np.sin(np.radians(30)),
                                              0.0], atol=1e-12)


def test_zero_azimuth_is_bit_identical():
    points = np.array([[0.0, 0.1, -1.0], [0.5, -0.3, -0.8]])
    speeds = np.full((12, 12), 5.0)
    a = FanJetFlow(FanArrayGeometry()).wind_at(points, speeds)
    b = FanJetFlow(FanArrayGeometry(azimuth_deg=0.0)).wind_at(points, speeds)
    assert np.array_equal(a, b)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), 400.0])
def test_bad_azimuth_is_refused(bad):
    with pytest.raises(ValueError, match="azimuth_deg"):
        FanArrayGeometry(azimuth_deg=bad)
