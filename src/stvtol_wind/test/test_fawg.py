"""Fan-array wind generator: the paper's profile, spatial sinusoid, YAML profiles, fan lag,
jet decay, the 10 Hz command grid, start/stop, reproducibility (docs/design.md §6)."""

import math
from pathlib import Path

import numpy as np
import pytest

from stvtol_wind.fawg_flow import FanJetFlow
from stvtol_wind.fawg_generator import FanArraySettings, FanArrayWindGenerator
from stvtol_wind.fawg_geometry import FanArrayGeometry
from stvtol_wind.fawg_profile import (
    ProfileError,
    load_profile,
    paper_profile,
    profile_from_mapping,
)

MS = 1_000_000  # ns per ms
EXAMPLE_PROFILE = Path(__file__).resolve().parents[1] / "profiles" / "gusts.yaml"
GEOMETRY = FanArrayGeometry()


def constant_profile(speed, spatial=None, turbulence=None):
    document = {"envelope": [{"type": "step", "start": 0.0, "speed": speed}], "duration": 1e6}
    if spatial:
        document["spatial"] = spatial
    if turbulence:
        document["turbulence"] = turbulence
    return profile_from_mapping(document)


# ----------------------------------------------------------------------------- profile
def test_paper_envelope_rises_to_6_near_45_s_and_returns_to_0_in_layers():
    profile = paper_profile()
    t = np.arange(0.0, 95.0, 0.01)
    envelope = profile.envelope(t)
    assert envelope[0] == 0.0
    assert profile.envelope(np.array([45.0]))[0] == pytest.approx(6.0)
    assert envelope.max() == pytest.approx(6.0)
    peak_times = t[envelope == envelope.max()]
    assert peak_times.min() < 45.0 < peak_times.max() and peak_times.max() - peak_times.min() < 8
    assert np.all(envelope[t >= 90.0] == 0.0)
    rising, falling = envelope[t <= 45.0], envelope[(t >= 45.0) & (t <= 90.0)]
    assert np.all(np.diff(rising) >= 0.0) and np.all(np.diff(falling) <= 0.0)
    # layered: piecewise constant with the 7 levels 0..6 m/s and 12 level changes
    assert sorted(set(np.round(envelope, 9))) == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    assert np.count_nonzero(np.diff(envelope[t < 90.0])) == 12


def test_spatial_sinusoid_across_the_array_height():
    profile = paper_profile()
    speeds = profile.target_speeds(45.0, GEOMETRY.row_height_fraction(), GEOMETRY.cols)
    assert speeds.shape == (GEOMETRY.rows, GEOMETRY.cols)
    assert np.all(speeds == speeds[:, :1])  # same along each row
    rows = speeds[:, 0] / 6.0
    eta = GEOMETRY.row_height_fraction()
    assert rows.mean() == pytest.approx(1.0, abs=1e-12)  # one whole cycle averages out
    assert eta[np.argmax(rows)] == pytest.approx(0.25, abs=0.5 / GEOMETRY.rows)
    assert eta[np.argmin(rows)] == pytest.approx(0.75, abs=0.5 / GEOMETRY.rows)
    # the sampled sinusoid's extremes approach 1 ± a (a = 0.25) at the row centres
    assert rows.max() == pytest.approx(1.25, abs=0.25 * (1 - math.cos(math.pi / GEOMETRY.rows)))


def test_yaml_profile_steps_ramps_sinusoids():
    profile = load_profile(str(EXAMPLE_PROFILE))
    assert profile.name == "gusts"
    e = profile.envelope(np.array([-1.0, 0.0, 2.5, 7.0, 11.0, 27.0, 34.0, 39.0, 40.0]))
    expected_sinusoid = 3.0 + 1.5 * math.sin(2 * math.pi * 1.0 / 4.0)
    np.testing.assert_allclose(e, [0, 0, 1.5, 3.0, expected_sinusoid, 5.0, 2.5, 0.0, 0.0])
    assert profile.turbulence.intensity == pytest.approx(0.05)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("envelope: [{type: step, start: 0.0}]", r"envelope\[0\]: missing 'speed'"),
        ("envelope: [{type: gust, start: 0.0}]", r"envelope\[0\]: 'type' = 'gust'"),
        ("envelope: [{type: step, start: 5.0, speed: 1.0}, {type: step, start: 2.0, speed: 0}]",
         r"envelope\[1\]: 'start' = 2.0 must be later"),
        ("envelope: [{type: step, start: 0.0, speed: -2.0}]", r"'speed' = -2.0 m/s must be >= 0"),
        ("envelope: [{type: ramp, start: 3.0, end: 3.0, from: 0, to: 1}]", r"'end' = 3.0"),
        ("envelope: [{type: step, start: 0.0, speed: fast}]", r"'speed' = 'fast' must be a num"),
        ("envelope: [{type: step, start: 0.0, speed: 1}]\nspatial: {amplitude: 2.0}",
         r"spatial.amplitude"),
        ("envelope: []", r"'envelope' must be a non-empty list"),
        ("- just a list", r"must be a YAML mapping"),
        ("envelope: [{type: step, start: 0.0, speed: 1.0}\n", r"cannot read YAML"),
    ],
)
def test_malformed_profile_files_are_refused_with_file_and_entry(tmp_path, text, message):
    path = tmp_path / "bad_profile.yaml"
    path.write_text(text)
    with pytest.raises(ProfileError, match=message) as error:
        load_profile(str(path))
    assert "bad_profile.yaml" in str(error.value)


def test_unknown_builtin_or_missing_file_is_refused():
    with pytest.raises(ProfileError, match="neither a built-in"):
        load_profile("no_such_profile")


# ----------------------------------------------------------------------------- flow model
def test_uniform_array_gives_the_outlet_speed_in_the_core_and_decays_far_away():
    flow = FanJetFlow(GEOMETRY)
    speeds = np.full((GEOMETRY.rows, GEOMETRY.cols), 5.0)
    x_wall, _, z_c = GEOMETRY.wall_center_ned
    near = flow.wind_at(np.array([x_wall - 0.05, 0.05, z_c + 0.05]), speeds)  # on a fan axis
    assert near[0] == pytest.approx(-5.0, rel=0.08)  # ±8 %: ripple between jets near the outlet
    assert near[1] == 0.0 and near[2] == 0.0
    distances = np.array([0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 40.0])
    points = np.stack([x_wall - distances, np.zeros(7), np.full(7, z_c)], axis=-1)
    magnitude = -flow.wind_at(points, speeds)[:, 0]
    # potential core: the merged jets keep the outlet speed close to the wall (±1 %) ...
    np.testing.assert_allclose(magnitude[:2], 5.0, rtol=0.01)
    # ... then the speed decays with distance as the edges erode inwards
    assert np.all(np.diff(magnitude[1:]) < 0.0) and magnitude[3] < 0.95 * 5.0
    # far field: momentum-conserving round jet, U ∝ 1/d (within 10 % at 20 → 40 m)
    assert magnitude[-1] * 40.0 == pytest.approx(magnitude[-2] * 20.0, rel=0.10)


def test_momentum_flux_is_conserved_downstream():
    flow = FanJetFlow(GEOMETRY)
    speeds = np.full((GEOMETRY.rows, GEOMETRY.cols), 4.0)
    outlet_flux = np.sum(speeds**2) * GEOMETRY.fan_pitch**2  # ∫U² dA over the fan cells
    x_wall, _, z_c = GEOMETRY.wall_center_ned
    for distance in (1.0, 3.0):
        grid = np.linspace(-3.0, 3.0, 241)
        dy, dz = np.meshgrid(grid, grid)
        points = np.stack([np.full(dy.size, x_wall - distance), dy.ravel(), z_c + dz.ravel()], -1)
        u = flow.wind_at(points, speeds)[:, 0]
        flux = np.sum(u**2) * (grid[1] - grid[0]) ** 2
        assert flux == pytest.approx(outlet_flux, rel=0.02)


def test_calm_outside_the_jet_and_behind_the_wall():
    flow = FanJetFlow(GEOMETRY)
    speeds = np.full((GEOMETRY.rows, GEOMETRY.cols), 6.0)
    x_wall, _, z_c = GEOMETRY.wall_center_ned
    np.testing.assert_array_equal(flow.wind_at(np.array([x_wall - 1.0, 3.0, z_c]), speeds), 0.0)
    np.testing.assert_array_equal(flow.wind_at(np.array([x_wall + 0.5, 0.0, z_c]), speeds), 0.0)


def test_jets_follow_the_fans_that_run():
    flow = FanJetFlow(GEOMETRY)
    speeds = np.zeros((GEOMETRY.rows, GEOMETRY.cols))
    speeds[GEOMETRY.rows // 2 :, :] = 5.0  # top half only
    x_wall, _, z_c = GEOMETRY.wall_center_ned
    upper = flow.wind_at(np.array([x_wall - 0.3, 0.0, z_c - 0.3]), speeds)[0]
    lower = flow.wind_at(np.array([x_wall - 0.3, 0.0, z_c + 0.3]), speeds)[0]
    assert upper < -4.0 and abs(lower) < 0.5


# ----------------------------------------------------------------------------- generator
def run_ticks(generator, times_ns):
    commands = []
    for time_ns in times_ns:
        commands.extend(generator.advance(int(time_ns)))
    return commands


def test_commands_on_the_10_hz_grid_of_sim_time():
    generator = FanArrayWindGenerator(GEOMETRY, paper_profile(), FanArraySettings())
    commands = run_ticks(generator, np.arange(0, 401) * 5 * MS)  # 2.0 s at 200 Hz
    assert [c.time_ns for c in commands] == [n * 100 * MS for n in range(21)]
    irregular = FanArrayWindGenerator(GEOMETRY, paper_profile(), FanArraySettings())
    times = np.cumsum(np.r_[0, np.full(100, 3 * MS), 350 * MS, np.full(50, 7 * MS)])
    grid = [c.time_ns for c in run_ticks(irregular, times)]
    assert grid == [n * 100 * MS for n in range(len(grid))] and grid[-1] <= times[-1]
    with pytest.raises(ValueError, match="earlier"):
        irregular.advance(int(times[-1]) - MS)


def test_fan_spin_up_is_first_order_with_the_configured_lag():
    settings = FanArraySettings(max_outlet_speed=10.0, spin_up_time_constant=0.3)
    generator = FanArrayWindGenerator(GEOMETRY, constant_profile(5.0), settings)
    generator.advance(0)
    generator.advance(300 * MS)  # one time constant after the first command
    np.testing.assert_allclose(generator.outlet_speeds, 5.0 * (1 - math.exp(-1.0)), rtol=1e-12)
    generator.advance(3000 * MS)
    np.testing.assert_allclose(generator.outlet_speeds, 5.0, rtol=1e-4)
    instant = FanArrayWindGenerator(GEOMETRY, constant_profile(5.0),
                                    FanArraySettings(spin_up_time_constant=0.0))
    instant.advance(0)
    instant.advance(5 * MS)
    np.testing.assert_allclose(instant.outlet_speeds, 5.0)


def test_stop_spins_the_fans_down_and_start_restarts_the_profile():
    generator = FanArrayWindGenerator(GEOMETRY, paper_profile(), FanArraySettings())
    run_ticks(generator, np.arange(0, 2001) * 5 * MS)  # 10 s: level 1 m/s
    assert generator.duty.max() > 0.0
    generator.stop()
    run_ticks(generator, np.arange(2001, 2401) * 5 * MS)  # 2 s stopped (≈ 6.7 τ)
    assert np.all(generator.duty == 0.0) and generator.outlet_speeds.max() < 0.01
    generator.start(2400 * 5 * MS)
    assert generator.profile_time(2400 * 5 * MS) == 0.0
    run_ticks(generator, np.arange(2401, 2421) * 5 * MS)
    assert np.all(generator.duty == 0.0)  # profile restarted: the first layer is 0 m/s


def test_duty_is_target_over_max_speed_and_saturates_at_1():
    settings = FanArraySettings(max_outlet_speed=4.0)
    generator = FanArrayWindGenerator(GEOMETRY, constant_profile(3.0), settings)
    assert np.allclose(generator.advance(0)[0].duty, 0.75)
    saturating = FanArrayWindGenerator(GEOMETRY, constant_profile(6.0), settings)
    assert np.all(saturating.advance(0)[0].duty == 1.0) and saturating.saturated_commands == 1


def test_turbulence_is_seeded_and_batch_rows_equal_single_runs():
    profile = constant_profile(3.0, turbulence={"intensity": 0.1, "time_constant": 0.5})
    times = np.arange(0, 201) * 5 * MS
    batch = FanArrayWindGenerator(GEOMETRY, profile, FanArraySettings(), seeds=np.array([1, 2]))
    alone = FanArrayWindGenerator(GEOMETRY, profile, FanArraySettings(), seeds=2)
    batch_duty = np.stack([c.duty for c in run_ticks(batch, times)])
    alone_duty = np.stack([c.duty for c in run_ticks(alone, times)])
    np.testing.assert_array_equal(batch_duty[:, 1], alone_duty)
    assert not np.allclose(batch_duty[:, 0], batch_duty[:, 1])
    relative = batch_duty / 0.3 - 1.0  # ε = duty·U_max/U_target − 1 has std ≈ intensity
    assert relative.std() == pytest.approx(0.1, rel=0.15)


def test_invalid_settings_and_geometry_are_refused():
    with pytest.raises(ValueError, match="max_outlet_speed"):
        FanArraySettings(max_outlet_speed=0.0)
    with pytest.raises(ValueError, match="module_rows"):
        FanArrayGeometry(module_rows=0)
    with pytest.raises(ValueError, match="fan_pitch"):
        FanArrayGeometry(fan_pitch=-0.1)
