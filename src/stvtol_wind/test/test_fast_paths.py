"""The per-tick shortcuts of the wind cores and nodes equal the plain computation: cached fan
centres, skipped broadcasts, one point through the same rows kernel as a batch, the compiled
odometry check and rotation (against scipy's Rotation)."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stvtol_common import wire
from stvtol_wind.fawg_fans import FanSpinUp
from stvtol_wind.fawg_flow import FanJetFlow
from stvtol_wind.fawg_geometry import FanArrayGeometry
from stvtol_wind.node_support import odometry_position, odometry_position_velocity


def test_cached_fan_centres_are_the_geometry_ones():
    geometry = FanArrayGeometry(module_rows=2, module_cols=3, azimuth_deg=25.0)
    flow = FanJetFlow(geometry)
    center_y, center_z = flow.fan_centers
    centers = geometry.fan_centers_ned().reshape(-1, 3)
    np.testing.assert_array_equal(center_y, centers[:, 1])
    np.testing.assert_array_equal(center_z, centers[:, 2])
    assert flow.outlet_width == geometry.fan_pitch * np.sqrt(2.0 / np.pi)


def test_wind_with_full_grid_speeds_equals_broadcast_speeds():
    flow = FanJetFlow(FanArrayGeometry())
    rng = np.random.default_rng(4)
    speeds = rng.uniform(0.0, 8.0, (12, 12))
    positions = np.column_stack([rng.uniform(-1.0, 1.4, 6), rng.uniform(-0.6, 0.6, 6),
                                 rng.uniform(-1.6, -0.4, 6)])
    batch = flow.wind_at(positions, np.broadcast_to(speeds, (6, 12, 12)).copy())
    np.testing.assert_array_equal(flow.wind_at(positions, speeds), batch)  # broadcast inside
    for row in range(6):  # one point goes through the same rows kernel: bit for bit
        np.testing.assert_array_equal(flow.wind_at(positions[row], speeds), batch[row])
    behind = flow.wind_at(np.array([2.0, 0.0, -1.0]), speeds)  # behind the wall: calm
    np.testing.assert_array_equal(behind, flow.wind_at(np.array([[2.0, 0.0, -1.0]]), speeds)[0])
    assert np.all(behind == 0.0)


def test_spin_up_with_changing_steps_matches_the_exact_solution():
    fans = FanSpinUp((2, 3), 0.3)
    expected = np.zeros((2, 3))
    target = np.arange(6.0).reshape(2, 3)
    for dt in (0.005, 0.005, 0.1, 0.005, 0.0, 0.02):
        expected = target + (expected - target) * np.exp(-dt / 0.3)
        np.testing.assert_array_equal(fans.step(target, dt), expected)
    fans.step(1.0, 0.005)  # a scalar command is broadcast to every fan
    assert fans.speeds.shape == (2, 3)
    with pytest.raises(ValueError, match="dt"):
        fans.step(target, -0.001)


def _odometry(position, quaternion, body_velocity):
    return wire.odometry(wire._TIME(0, 0), "map_ned", "base_link_frd", position, quaternion,
                         body_velocity, (0.0, 0.0, 0.0))


def test_odometry_checks_agree_and_velocity_is_rotated_to_ned():
    half = 0.5 * 1.3
    quaternion = (0.0, math.sin(half), 0.0, math.cos(half))
    message = _odometry((0.1, -0.2, -1.0), quaternion, (0.5, 0.0, 0.2))
    position, velocity = odometry_position_velocity(message)
    np.testing.assert_array_equal(odometry_position(message), position)
    np.testing.assert_array_equal(position, [0.1, -0.2, -1.0])
    np.testing.assert_allclose(velocity, Rotation.from_quat(quaternion).apply([0.5, 0.0, 0.2]),
                               rtol=0, atol=1e-15)
    invalid = [
        _odometry((math.nan, 0.0, 0.0), quaternion, (0.0, 0.0, 0.0)),
        _odometry((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.01), (0.0, 0.0, 0.0)),
        _odometry((0.0, 0.0, 0.0), (0.0, 0.0, math.inf, 1.0), (0.0, 0.0, 0.0)),
        _odometry((0.0, 0.0, 0.0), quaternion, (0.0, math.inf, 0.0)),
    ]
    for message in invalid:
        assert odometry_position(message) is None
        assert odometry_position_velocity(message) is None
    nearly_unit = _odometry((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0009), (1.0, 0.0, 0.0))
    assert odometry_position(nearly_unit) is not None
