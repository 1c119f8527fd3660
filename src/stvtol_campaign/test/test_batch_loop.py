"""The batch loop: row i of a batch equals the run of seed i alone; divergence is per row."""

from __future__ import annotations

import numpy as np
import pytest

from stvtol_campaign.loop import run_batch
from stvtol_campaign.metrics import METRICS, batch_metrics
from stvtol_campaign.planning import setup_for

FIELDS = ("truth", "reference", "estimate", "true_disturbance", "estimated_disturbance",
          "position", "target", "command", "attitude", "sliding")


def _assert_row_equals_single(batch, single, row):
    for name in FIELDS:
        a = getattr(batch, name)[:, row]
        b = getattr(single, name)[:, 0]
        # Exact: the same floating-point operations per row whatever the batch size.
        assert np.array_equal(a, b, equal_nan=True), f"{name} of row {row} differs"
    assert batch.ticks[row] == single.ticks[0]
    assert batch.reason[row] == single.reason[0]


@pytest.mark.parametrize("controller", ["ssmc", "pid"])
def test_batch_row_equals_single_run_fawg(controller):
    setup = setup_for("paper_fawg_hover", controller, "scfo", {"omega_o": 25.0},
                      duration_s=0.4)
    batch = run_batch(setup, [1, 2, 3])
    single = run_batch(setup, [2])
    _assert_row_equals_single(batch, single, 1)
    # Different seeds are different runs (the mocap and IMU noise differ).
    assert not np.array_equal(batch.truth[:, 0], batch.truth[:, 1])


def test_a_diverging_row_stops_alone_and_the_others_match_their_single_runs():
    # 200 ms of mocap latency > the controller's 0.1 s odometry timeout: it holds the trim
    # command and the open-loop unstable hover tips over in the lumped Dryden disturbance —
    # each seed at its own tick. The row that stops first is parked; the other carries on and
    # must still equal its run alone.
    seeds = [1, 3]
    setup = setup_for("paper_observers", "ssmc", "scfo", {"mocap_latency_ticks": 40},
                      duration_s=2.5)
    batch = run_batch(setup, seeds)
    first = int(np.argmin(batch.ticks))
    assert batch.reason[first] is not None and "attitude runaway" in batch.reason[first]
    assert batch.outcome[first] == "diverged"
    assert batch.ticks[first] < min(batch.ticks[1 - first], setup.n_ticks)
    assert np.all(np.isnan(batch.truth[batch.ticks[first]:, first]))
    later = 1 - first
    single = run_batch(setup, [seeds[later]])
    _assert_row_equals_single(batch, single, later)


def test_metrics_are_the_analysis_metrics_and_finite():
    setup = setup_for("paper_observers", "ssmc", "leso", {}, duration_s=0.5)
    traces = run_batch(setup, [1])
    (row,) = batch_metrics(traces, t_start_s=0.1, window_s=0.2)
    assert set(row) == set(METRICS)
    assert all(np.isfinite(v) for v in row.values())
    # The controller holds its command at tick 0 (no odometry yet): no reference there.
    assert np.isnan(traces.reference[0, 0, 0]) and np.isfinite(traces.reference[1, 0, 0])
    assert traces.safe_ticks == 1


@pytest.mark.parametrize("scenario", ["paper_fawg_hover", "paper_observers"])
def test_the_chunk_size_of_the_compiled_tick_changes_nothing(scenario):
    """The engine prepares the state-independent inputs (setpoints, fan speeds, lumped values,
    every draw) per chunk of ticks: chunks of 7 ticks (mocap latency straddling every
    boundary) give the same run bit for bit as chunks of 200."""
    setup = setup_for(scenario, "ssmc", "scfo", {}, duration_s=0.5)
    whole = run_batch(setup, [5, 6], progress_every=200)
    calls = []
    pieces = run_batch(setup, [5, 6], progress=calls.append, progress_every=7)
    for name in FIELDS:
        assert np.array_equal(getattr(whole, name), getattr(pieces, name), equal_nan=True), name
    assert sum(calls) == int(pieces.ticks.sum()) and len(calls) == -(-100 // 7)


def test_rows_whose_odometry_goes_stale_apart_are_refused_and_run_alone():
    """Half the captures dropped: each row's odometry goes stale at its own ticks. The
    compiled tick stops with RowsOutOfStepError naming the timing branch (the shard then
    re-runs the seeds one by one), and each seed alone runs to its end."""
    from dataclasses import replace

    from stvtol_campaign.loop import RowsOutOfStepError

    setup = setup_for("paper_observers", "ssmc", "scfo", {}, duration_s=3.0)
    setup = replace(setup, emulator=replace(setup.emulator, dropout_probability=0.5),
                    controller_odom_timeout_s=0.02)
    with pytest.raises(RowsOutOfStepError, match="odometry freshness"):
        run_batch(setup, [1, 2, 3, 4])
    alone = run_batch(setup, [2])
    assert alone.ticks[0] > 0 and alone.safe_ticks > 1


def test_a_singular_input_matrix_raises_the_controllers_own_error():
    """An ESMC whose invertibility floor no B can meet: the compiled tick stops and the error
    is the controller's own (row, det B, cond B), as a node would report it."""
    from dataclasses import replace

    from stvtol_control.esmc import SingularInputMatrixError

    setup = setup_for("paper_observers", "ssmc", "scfo", {}, duration_s=0.2)
    controller = replace(setup.controller,
                         esmc=replace(setup.controller.esmc, min_det=1e12))
    with pytest.raises(SingularInputMatrixError, match="det B"):
        run_batch(replace(setup, controller=controller), [1, 2])
