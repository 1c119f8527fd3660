"""A campaign's batch run of seed s agrees with the ROS graph's lockstep run of seed s (issue 9).

The graph runs composed in lockstep for 3 s (tests/graph_helpers.py); the batch loop runs the
same scenario, configuration and seed. Tolerance (src/stvtol_campaign/README.md,
stvtol_campaign.replay): every state sample within 1e-6 SI and every docs/design.md §9 metric within
1e-6·max(1, |value|) — round-off measures 1e-12 on states and ≤ 3e-9 on the disturbances.
"""

from __future__ import annotations

import numpy as np
import pytest
from graph_helpers import make_plan, run

from stvtol_analysis.bag_reader import load_run
from stvtol_analysis.metrics import run_metrics
from stvtol_analysis.signals import DISTURBANCES, STATES, build_signals
from stvtol_campaign.loop import run_batch
from stvtol_campaign.metrics import METRICS, row_signals
from stvtol_campaign.planning import PATIENT_WAITS, setup_for
from stvtol_campaign.replay import METRIC_TOLERANCE, STATE_TOLERANCE

pytestmark = pytest.mark.ros

DURATION_S = 3.0
SEED = 4


def _assert_agree(graph, batch):
    assert len(graph.t) == len(batch.t)
    for part in ("truth", "estimate", "reference"):
        for key in STATES:
            g, b = getattr(graph, part)[key], getattr(batch, part)[key]
            assert np.array_equal(np.isnan(g), np.isnan(b)), f"{part}.{key}: NaN pattern"
            assert np.nanmax(np.abs(g - b)) <= STATE_TOLERANCE, f"{part}.{key}"
    for key in DISTURBANCES:
        assert np.max(np.abs(graph.true_disturbance[key] - batch.true_disturbance[key])) \
            <= STATE_TOLERANCE, key
    graph_metrics = run_metrics(graph, 0.0, 0.25)  # 0.25 s sliding window: defined in 0.6 s
    batch_metrics = run_metrics(batch, 0.0, 0.25)
    for metric in METRICS:
        g, b = graph_metrics[metric], batch_metrics[metric]
        assert np.isfinite(g) and np.isfinite(b), (metric, g, b)
        assert abs(g - b) <= METRIC_TOLERANCE * max(1.0, abs(g)), (metric, g, b)


def test_batch_run_agrees_with_the_graph_run_of_the_same_seed(tmp_path):
    # A grid point away from the defaults, so the parameter plumbing is checked too. The
    # lockstep waits are made patient: on a starved CPU the nodes' 0.2 s wall-clock odometry
    # timeout would otherwise let a tick go on without its odometry (the graph then differs).
    plan = make_plan("paper_fawg_hover", tmp_path / "graph", duration_s=DURATION_S, seed=SEED,
                     controller="ssmc", observer="scfo",
                     node_overrides={**PATIENT_WAITS,
                                     "observer": {**PATIENT_WAITS["observer"], "omega_o": 25.0},
                                     "mocap_emulator": {"latency_ticks": 2}})
    outcome = run(plan, tmp_path / "graph")
    assert outcome.ok, outcome.reason
    graph = build_signals(load_run(tmp_path / "graph" / "bag"))

    setup = setup_for("paper_fawg_hover", "ssmc", "scfo",
                      {"omega_o": 25.0, "mocap_latency_ticks": 2}, duration_s=DURATION_S)
    batch = row_signals(run_batch(setup, [SEED]), 0)

    assert len(graph.t) == round(DURATION_S * 200)
    # The run moved: the comparison is not between two resting vehicles.
    assert np.ptp(graph.truth["Z"]) > 1e-3
    _assert_agree(graph, batch)


def test_six_dof_batch_run_agrees_with_the_graph(tmp_path):
    # 6-DOF in Dryden crosswind: roll/yaw hold on the gyro, lateral position loop (0.6 s).
    plan = make_plan("crosswind_dryden", tmp_path / "graph", duration_s=0.6, seed=2,
                     node_overrides=PATIENT_WAITS)
    outcome = run(plan, tmp_path / "graph")
    assert outcome.ok, outcome.reason
    graph = build_signals(load_run(tmp_path / "graph" / "bag"))
    setup = setup_for("crosswind_dryden", "ssmc", "scfo", {}, duration_s=0.6)
    assert setup.lateral_inputs == "six_dof"
    batch = row_signals(run_batch(setup, [2]), 0)
    assert np.ptp(graph.truth["u"]) > 1e-3
    _assert_agree(graph, batch)
