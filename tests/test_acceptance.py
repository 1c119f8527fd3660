"""Issue 7 acceptance on the composed graph in lockstep, with fixed seeds.

Under the control package's fair comparison protocol (same ω_o for every observer's linear
gains, same ESMC, same measurement noise, same disturbance realisation per seed), the paper's
§4.2 experiment (``paper_observers``, shortened to 8 s) is run for SCFO and LESO on seeds 1–3.
Asserted: SCFO's mean tracking RMSE of θ and z is below LESO's. The estimation ordering the
paper reports (SCFO below LESO, which the control package's core comparison shows) does *not*
hold here — measured, not tuned away: with the graph's 1-tick mocap latency and the bridge's
filter in the loop, LESO's θ, z, d_q, d_w estimation RMSE came out below SCFO's (issue 7's
closing note has the numbers). Those cases are strict xfails, so a change that flips the
ordering shows up. LESOF is run and printed, never asserted (its place depends on δ).
"""

from __future__ import annotations

import numpy as np
import pytest
from graph_helpers import make_plan, run

from stvtol_analysis.bag_reader import load_run
from stvtol_analysis.metrics import run_metrics
from stvtol_analysis.signals import build_signals

pytestmark = [pytest.mark.ros, pytest.mark.slow]
SEEDS = (1, 2, 3)
DURATION_S = 8.0
T_START_S = 1.0  # the start-up transient is left out, as in the built-in experiment


@pytest.fixture(scope="module")
def observer_metrics(tmp_path_factory):
    root = tmp_path_factory.mktemp("observers")
    metrics: dict[str, list[dict]] = {"scfo": [], "leso": [], "lesof": []}
    for seed in SEEDS:
        for observer in metrics:
            run_dir = root / f"{observer}_{seed}"
            plan = make_plan("paper_observers", run_dir, DURATION_S, seed=seed,
                             observer=observer)
            outcome = run(plan, run_dir, executor_kind="events")
            assert outcome.ok, f"{observer} seed {seed}: {outcome.reason}"
            signals = build_signals(load_run(run_dir / "bag"), observer)
            metrics[observer].append(run_metrics(signals, T_START_S))
    means = {o: {k: float(np.mean([m[k] for m in runs])) for k in runs[0]}
             for o, runs in metrics.items()}
    for key in ("est_theta", "est_Z", "est_d_q", "est_d_w", "track_theta", "track_Z"):
        print(f"{key:12s} " + "  ".join(f"{o}={means[o][key]:.5f}" for o in means))
    return means


@pytest.mark.xfail(strict=True, reason="measured in the graph: LESO estimates below SCFO")
@pytest.mark.parametrize("metric", ["est_theta", "est_Z", "est_d_q", "est_d_w"])
def test_scfo_estimates_better_than_leso(observer_metrics, metric):
    assert observer_metrics["scfo"][metric] < observer_metrics["leso"][metric]


@pytest.mark.parametrize("metric", ["track_theta", "track_Z"])
def test_scfo_tracks_better_than_leso(observer_metrics, metric):
    assert observer_metrics["scfo"][metric] < observer_metrics["leso"][metric]
