"""Issue 8 end to end: a 6-DOF crosswind run through the composed graph records and analyses.

The crosswind experiment's ``Dryden 45°`` configuration (mean wind 3 m/s from 45° off the
heading plus turbulence, from t = 0; ``crosswind_dryden`` scenario, 6-DOF plant, SSMC) is
planned by the experiment machinery, shortened to 1 s, run composed in lockstep, and the bag is
analysed. What must hold, and why it could fail:

* the controller follows the plant (``model: 6dof`` in its params file) and answers every tick
  without safe output (a 6-DOF tick also waits for the IMU — a missing stream stalls the run);
* the crosswind acts on the lateral states: the vehicle is pushed off y = 0 (> 0.1 mm: the side
  force of a 3 m/s·sin 45° side wind moves it millimetres in 1 s; a 3-DOF plant or a wind
  purely along −x would leave y exactly 0) and the lateral position loop answers with a
  sideways tilt reference ψ_r ≠ 0 recorded in ``/stvtol/controller/reference``;
* the lateral RMSEs are finite and small (φ, ψ < 0.05 rad, Y < 0.05 m: the hold's steady error
  against the sideslip moments is ~ M/(I ω²) ≈ mrad, far below these bounds; a wrong sign in the
  y loop or the hold makes them grow past them within the 1 s);
* the report has the hover-vs-wind-angle row of this run (model Dryden, 45°).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import yaml
from graph_helpers import run

from stvtol_analysis.report import RunInput, make_report
from stvtol_bringup.experiments import EXPERIMENTS, plan_experiment

pytestmark = [pytest.mark.ros]
DURATION_S = 1.0


def test_crosswind_run_records_and_analyses(tmp_path):
    experiment = EXPERIMENTS["crosswind"]
    (configuration,) = [c for c in experiment.configurations if c.label == "Dryden 45°"]
    single = replace(experiment, configurations=(configuration,), baseline=configuration.label)
    ((_, plan, run_dir),) = plan_experiment(single, tmp_path, duration_s=DURATION_S)
    assert plan.parameters["controller"]["model"] == "6dof"
    assert plan.parameters["dryden"]["mean_wind_from_direction"] == pytest.approx(np.pi / 4)

    outcome = run(plan, run_dir, executor_kind="events")
    assert outcome.ok, outcome.reason
    params = yaml.safe_load((run_dir / "params" / "controller.yaml").read_text())
    assert params["controller"]["ros__parameters"]["model"] == "6dof"

    report = make_report([RunInput(run_dir / "bag", configuration.label)], tmp_path / "report",
                         figures=True)
    (signals,) = report.runs
    (metrics,) = report.metrics
    ticks = round(DURATION_S * 200)
    assert signals.t.size == ticks
    assert np.nanmax(np.abs(signals.lateral_truth["Y"])) > 1e-4
    assert np.nanmax(np.abs(signals.lateral_reference["psi"])) > 1e-4  # tick 0: no reference
    assert signals.lateral_reference_source == "controller reference"
    for key, bound in (("track_phi", 0.05), ("track_psi", 0.05), ("track_Y", 0.05)):
        assert np.isfinite(metrics[key]) and metrics[key] < bound, (key, metrics[key])
    assert np.isfinite(metrics["hover_rmse"])
    (row,) = report.wind_angle
    assert (row["wind_model"], row["angle_deg"], row["runs"]) == ("Dryden", 45.0, 1)
    assert (tmp_path / "report" / "fig12_hover_vs_wind_angle.png").is_file()
    assert "Hover error vs wind angle" in (tmp_path / "report" / "report.md").read_text()
    print(f"crosswind 1 s: wall {outcome.wall_time_s:.1f} s; φ {metrics['track_phi']:.5f} rad, "
          f"ψ {metrics['track_psi']:.5f} rad, Y {metrics['track_Y']:.5f} m, hover RMSE "
          f"{metrics['hover_rmse']:.4f} m")
