"""A campaign row that crosses the wind wall ends as "hit the wind wall": the plan copies the
fawg node's wall into the plant, the batch loop stops the row at the plane, the shard records
the status, the report says it in words. The vehicle is flown into the wall by a step of the
setpoint past it (no wind), so the test does not depend on the aerodynamic numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from stvtol_bringup.scenario import load_scenario, plan_run
from stvtol_campaign.loop import run_batch
from stvtol_campaign.planning import setup_for
from stvtol_campaign.report import write_report
from stvtol_campaign.shards import STATUS_WALL, ShardSpec, run_shard
from stvtol_dynamics.simulator import Outcome

WALL_X = 0.3  # [m] the fan wall 30 cm north of the hover point
DURATION_S = 3.0


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory):
    """paper_fawg_hover with the wall close, calm fans and a setpoint step 1 m north."""
    data = yaml.safe_load(load_scenario("paper_fawg_hover").source.read_text())
    data["scenario"] = "wall_step"
    data["nodes"]["fawg"] = {"profile": "calm", "wall_center_ned": [WALL_X, 0.0, -1.0]}
    data["nodes"]["setpoint"] = {"kind": "step", "position": [0.0, 0.0, -1.0],
                                 "step_to": [1.0, 0.0, -1.0], "step_time_s": 0.2}
    path = tmp_path_factory.mktemp("wall") / "wall_step.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_plan_takes_the_wall_from_the_fawg_node(scenario_file, tmp_path):
    plant = plan_run(load_scenario(scenario_file), tmp_path).parameters["plant"]
    assert (plant["wind_wall"], plant["wind_wall_x_m"], plant["wind_wall_azimuth_deg"]) == (
        True, WALL_X, 0.0)
    assert plan_run(load_scenario("dryden_hover"), tmp_path).parameters["plant"][
        "wind_wall"] is False


def test_a_row_that_crosses_the_wall_is_reported_as_hit_the_wind_wall(scenario_file, tmp_path):
    setup = setup_for(str(scenario_file), "pid", "scfo", {}, DURATION_S)
    assert setup.limits.wall is not None and setup.limits.wall.x == WALL_X
    traces = run_batch(setup, [1])
    assert traces.outcome == [Outcome.HIT_WIND_WALL]
    assert traces.reason[0].startswith("plant: run stopped, hit the wind wall at t=")
    assert f"past the wall plane at x={WALL_X:g} m" in traces.reason[0]
    stopped = traces.ticks[0]
    assert 0 < stopped < setup.n_ticks
    x = traces.truth[:stopped, 0, 0]
    assert np.all(x < WALL_X) and x[-1] > WALL_X - 0.05  # stopped at the plane, not before
    assert np.all(np.isnan(traces.truth[stopped:, 0]))

    shard = ShardSpec(str(scenario_file), "pid", "scfo", (), DURATION_S, (1,), 0.0, 0.2, 0)
    (row,) = run_shard(shard)
    assert row["status"] == STATUS_WALL == "hit the wind wall"
    assert row["reason"] == traces.reason[0]
    assert math.isfinite(row["hover_rmse"])  # metrics of the recorded part, like a divergence
    ok = dict(row, status="ok", reason="", seed=2)
    report = write_report([row, ok], [], ["hover_rmse"], tmp_path, "wall").read_text()
    assert "2 runs in 1 configurations: 1 ok, 1 hit the wind wall." in report
    assert "| ok | hit the wind wall |" in report  # the per-configuration outcome tally
    assert "| 1 | hit the wind wall | plant: run stopped, hit the wind wall at t=" in report


def test_a_turned_wall_stops_the_row_at_its_own_plane(scenario_file, tmp_path):
    """The fan wall turned by 30°: its plane n·p = x cos 30° + y sin 30° = WALL_X is crossed
    on the x axis at x = WALL_X / cos 30°, past the x where an unturned wall would stop it."""
    data = yaml.safe_load(scenario_file.read_text())
    data["nodes"]["fawg"]["wall_azimuth_deg"] = 30.0
    turned = tmp_path / "wall_turned.yaml"
    turned.write_text(yaml.safe_dump(data))
    setup = setup_for(str(turned), "pid", "scfo", {}, DURATION_S)
    assert (setup.limits.wall.x, setup.limits.wall.azimuth_deg) == (WALL_X, 30.0)
    traces = run_batch(setup, [1])
    assert traces.outcome == [Outcome.HIT_WIND_WALL]
    assert "azimuth 30°" in traces.reason[0]
    x = traces.truth[:traces.ticks[0], 0, 0]
    plane_x = WALL_X / math.cos(math.radians(30.0))
    assert np.all(x < plane_x) and x[-1] > WALL_X + 0.5 * (plane_x - WALL_X)
