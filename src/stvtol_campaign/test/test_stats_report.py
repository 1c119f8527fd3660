"""Statistics (t-intervals, paired differences) and the report built from a table."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps

from stvtol_campaign.metrics import METRICS
from stvtol_campaign.report import comparisons, write_report
from stvtol_campaign.stats import paired, summarize


def test_summary_interval_is_the_student_t_interval():
    values = [1.0, 2.0, 4.0, 7.0]
    s = summarize(values + [float("nan")])
    low, high = sps.t.interval(0.95, 3, loc=np.mean(values), scale=sps.sem(values))
    assert s.n == 4 and s.mean == pytest.approx(3.5)
    assert (s.low, s.high) == pytest.approx((low, high), rel=1e-12)
    assert math.isnan(summarize([2.0]).low)


def test_paired_difference_uses_only_common_seeds():
    a = {1: 1.0, 2: 2.0, 3: 3.5, 9: 100.0}
    b = {1: 2.0, 2: 3.0, 3: 4.0, 4: 0.0}
    p = paired(a, b)
    d = np.array([-1.0, -1.0, -0.5])
    assert p.n == 3 and p.mean == pytest.approx(d.mean())
    half = sps.t.ppf(0.975, 2) * d.std(ddof=1) / math.sqrt(3)
    assert (p.low, p.high) == pytest.approx((d.mean() - half, d.mean() + half))
    assert p.percent == pytest.approx(100 * d.mean() / 3.0)


def _rows():
    rows = []
    rng = np.random.default_rng(0)
    for configuration, controller in enumerate(("ssmc", "pid")):
        for seed in range(1, 7):
            row = {"configuration": configuration, "scenario": "s", "controller": controller,
                   "observer": "scfo", "omega_o": 20.0, "seed": seed, "status": "ok",
                   "reason": ""}
            row.update({m: float(rng.uniform(1, 2)) for m in METRICS})
            row["hover_rmse"] = seed + (0.0 if controller == "pid" else -0.25)
            rows.append(row)
    rows[-1]["status"] = "diverged"  # pid seed 6 is left out of the pairs
    return rows


def test_report_pairs_ssmc_against_pid_and_writes_figures(tmp_path):
    rows = _rows()
    (result,) = [c for c in comparisons(rows, ["omega_o"], ["hover_rmse"])]
    kind, _, metric, p = result
    assert kind == "SSMC − PID" and metric == "hover_rmse"
    assert p.n == 5 and p.mean == pytest.approx(-0.25) and p.low == pytest.approx(-0.25)
    path = write_report(rows, ["omega_o"], ["hover_rmse", "track_theta"], tmp_path, "t")
    text = path.read_text()
    assert "SSMC − PID" in text and "| diverged |" in text
    assert "| 5 | better |" in text  # hover_rmse: −0.25 on every pair, the CI below 0
    assert p.verdict == "better"
    assert (tmp_path / "dist_hover_rmse.png").stat().st_size > 1000


def test_configurations_take_the_study_colours_in_the_distribution_figures():
    from stvtol_analysis.figures import KNOWN_COLOURS
    from stvtol_campaign.report import group_rows, method_label

    groups = group_rows(_rows(), ["omega_o"])
    assert [method_label(k, groups) for k in groups] == ["SSMC", "PID"]
    observers = {("s", "ssmc", o, 20.0): [] for o in ("scfo", "lesof", "leso")}
    labels = [method_label(k, observers) for k in observers]
    assert labels == ["SCFO", "LESOF", "LESO"]
    assert len({KNOWN_COLOURS[label] for label in labels}) == 3
