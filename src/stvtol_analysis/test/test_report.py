"""Whole pipeline on synthetic bags: metrics vs hand-computed values, tables, figures, CLI."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from analysis_helpers import DT_NS, STATE_KEYS, Synthetic, write_run

from stvtol_analysis.bag_reader import load_run
from stvtol_analysis.cli import main as report_main
from stvtol_analysis.metrics import run_metrics
from stvtol_analysis.signals import build_signals

N = 400
ALTERNATING = np.where(np.arange(N) % 2 == 0, 0.3, -0.4)  # RMSE √((0.09 + 0.16)/2)


def full_run(hover_offset: float = 0.5, seed: int = 1, label: str = "SSMC") -> Synthetic:
    truth = Synthetic(n=N).truth
    ref_error = {"X": ALTERNATING.copy(), "u": np.full(N, 0.2), "theta": np.full(N, -0.03),
                 "q": np.full(N, 0.04), "Z": np.full(N, 0.1), "w": np.full(N, -0.05)}
    est_error = {"X": np.full(N, 0.01), "u": np.full(N, 0.02), "theta": np.full(N, 0.005),
                 "q": np.full(N, -0.006), "Z": np.full(N, 0.007), "w": np.full(N, 0.008)}
    # Hover: setpoint (0, 0, −1); position = setpoint + (0.6·c, 0, 0.8·c) → e = c everywhere.
    truth["X"] = np.full(N, 0.6 * hover_offset)
    truth["Z"] = np.full(N, -1.0 + 0.8 * hover_offset)
    half = np.where(np.arange(N) < N // 2, 0.0, 0.3)
    return Synthetic(
        n=N, truth=truth, reference_error=ref_error, estimate_error=est_error,
        disturbance={"d_u": np.zeros(N), "d_q": np.sin(np.arange(N) * 0.01),
                     "d_w": np.full(N, 0.5)},
        disturbance_error={"d_u": np.full(N, 0.1), "d_q": np.full(N, 0.25), "d_w": half},
        run_info=f"label: {label}\nseed: {seed}\nscenario: synthetic\n",
    )


def test_metrics_match_hand_computed_values(tmp_path):
    bag = write_run(tmp_path / "run", full_run())
    signals = build_signals(load_run(bag))
    assert signals.label == "SSMC" and signals.seed == 1
    assert signals.reference_source["theta"] == "controller reference"
    m = run_metrics(signals, window_s=0.5)
    assert m["track_X"] == pytest.approx(math.sqrt((0.09 + 0.16) / 2), abs=1e-9)
    for key, value in {"u": 0.2, "theta": 0.03, "q": 0.04, "Z": 0.1, "w": 0.05}.items():
        assert m[f"track_{key}"] == pytest.approx(value, abs=1e-7), key
    for key, value in {"X": 0.01, "u": 0.02, "theta": 0.005, "q": 0.006, "Z": 0.007,
                       "w": 0.008}.items():
        assert m[f"est_{key}"] == pytest.approx(value, abs=1e-7), key
    assert m["est_d_q"] == pytest.approx(0.25) and m["swrmse_d_q"] == pytest.approx(0.25)
    assert m["est_d_w"] == pytest.approx(0.3 * math.sqrt(0.5))
    # d_w error: 0 then 0.3 from sample 200; window W = 0.5 s = 100 samples → s_k for
    # k = 99..399 is 0.3·√(j/100) with j = ones in the window.
    w = 100
    ones = [max(0, min(w, k - N // 2 + 1)) for k in range(w - 1, N)]
    expected = float(np.mean([0.3 * math.sqrt(j / w) for j in ones]))
    assert m["swrmse_d_w"] == pytest.approx(expected)
    duration = (N - 1) * DT_NS / 1e9
    assert m["hover_total"] == pytest.approx(0.5 * duration)
    assert m["hover_rmse"] == pytest.approx(0.5) and m["hover_max"] == pytest.approx(0.5)
    later = run_metrics(signals, t_start_s=1.0, window_s=0.5)
    assert later["hover_total"] == pytest.approx(0.5 * (duration - 1.0))


def test_setpoint_fallback_reference_assumes_hover(tmp_path):
    run = Synthetic(n=N, setpoint=(0.0, 0.0, -1.0), run_info=None)
    run.truth["theta"] = np.full(N, math.pi / 2 + 0.05)
    run.truth["Z"] = np.full(N, -1.2)
    run.truth["u"] = np.full(N, 0.1)
    bag = write_run(tmp_path / "plain_bag", run)
    signals = build_signals(load_run(bag))
    assert signals.label == "plain_bag"
    assert "assumed" in signals.reference_source["theta"]
    m = run_metrics(signals)
    assert m["track_theta"] == pytest.approx(0.05, abs=1e-7)
    assert m["track_Z"] == pytest.approx(0.2) and m["track_u"] == pytest.approx(0.1, abs=1e-7)
    assert all(math.isnan(m[f"est_{k}"]) for k in STATE_KEYS)  # no observer recorded


def test_seeds_are_grouped_with_spread_and_reductions(tmp_path, capsys):
    bags = []
    for seed, offset in enumerate((0.5, 0.6, 0.7)):
        bags.append(str(write_run(tmp_path / f"pid_{seed}", full_run(offset, seed, "PID"))))
    for seed, offset in enumerate((0.3, 0.4)):
        bags.append(str(write_run(tmp_path / f"ssmc_{seed}", full_run(offset, seed, "SSMC"))))
    out = tmp_path / "report"
    assert report_main([*bags, "-o", str(out), "--baseline", "PID", "--window", "0.5"]) == 0
    printed = capsys.readouterr().out
    assert "PID (n=3)" in printed and "SSMC (n=2)" in printed
    assert "−41.7 % (better)" in printed  # hover RMSE (0.35 − 0.6)/0.6: lower is better
    with open(out / "table4_hover.csv", encoding="utf8") as stream:
        rows = {r["label"]: r for r in csv.DictReader(stream)}
    assert float(rows["PID"]["hover_rmse_mean"]) == pytest.approx(0.6)
    assert float(rows["PID"]["hover_rmse_std"]) == pytest.approx(0.1)
    assert rows["PID"]["hover_rmse_n"] == "3"
    assert float(rows["SSMC"]["hover_max_mean"]) == pytest.approx(0.35)
    with open(out / "reductions.csv", encoding="utf8") as stream:
        reductions = {r["metric"]: r for r in csv.DictReader(stream)}
    assert float(reductions["hover_total"]["reduction_percent"]) == pytest.approx(
        100 * 0.25 / 0.6)
    assert float(reductions["track_u"]["reduction_percent"]) == pytest.approx(0.0, abs=1e-6)
    with open(out / "table3_tracking_rmse.csv", encoding="utf8") as stream:
        table3 = list(csv.DictReader(stream))
    assert float(table3[0]["track_theta_mean"]) == pytest.approx(0.03, abs=1e-7)
    markdown = (out / "report.md").read_text(encoding="utf8")
    assert "0.6000 ± 0.1000" in markdown and "| change SSMC vs PID |" in markdown
    assert "−41.7 % (better)" in markdown  # hover_total 0.6 → 0.35
    for name in ("fig5_states", "fig6_disturbances", "fig7_position", "fig8_pitch",
                 "fig9_altitude", "fig11_hover"):
        png = out / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert f"({name}.png)" in markdown
    with open(out / "runs.csv", encoding="utf8") as stream:
        assert len(list(csv.DictReader(stream))) == 5


def test_directory_of_bags_and_explicit_labels(tmp_path, capsys):
    write_run(tmp_path / "bags" / "a", full_run(0.5, 1, "X"))
    write_run(tmp_path / "bags" / "b", full_run(0.7, 2, "X"))
    out = tmp_path / "out"
    assert report_main([str(tmp_path / "bags"), "-o", str(out), "--no-figures"]) == 0
    assert "X (n=2)" in capsys.readouterr().out
    assert not list(out.glob("*.png"))
    assert report_main([f"renamed={tmp_path / 'bags' / 'a'}", "-o", str(out),
                        "--no-figures"]) == 0
    assert "renamed (n=1)" in capsys.readouterr().out


def test_non_finite_samples_are_left_out_and_reported(tmp_path, capsys):
    run = full_run()
    run.truth["u"] = run.truth["u"].copy()
    run.truth["u"][[10, 20, 30]] = np.nan  # three corrupt ground-truth samples
    bag = write_run(tmp_path / "nan", run)
    signals = build_signals(load_run(bag))
    # The helper derives reference and estimate from the truth, so they carry the NaN too.
    assert signals.warnings == [
        f"{topic}: 3 of 400 messages hold NaN/Inf (left out of the metrics)"
        for topic in ("/stvtol/controller/reference", "/stvtol/ground_truth/odom",
                      "/stvtol/observer/state")]
    m = run_metrics(signals, window_s=0.5)
    assert m["track_u"] == pytest.approx(0.2, abs=1e-7)  # over the 397 finite samples
    assert m["est_u"] == pytest.approx(0.02, abs=1e-7)
    out = tmp_path / "out"
    assert report_main([str(bag), "-o", str(out), "--no-figures"]) == 0
    assert "3 data warning(s)" in capsys.readouterr().out
    assert "3 of 400 messages hold NaN/Inf" in (out / "report.md").read_text(encoding="utf8")
