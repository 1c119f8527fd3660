"""Bags → metrics → Markdown report, CSV tables, PNG figures, printed summary (DESIGN.md §9)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from stvtol_analysis.bag_reader import load_run
from stvtol_analysis.errors import AnalysisInputError
from stvtol_analysis.figures import all_figures
from stvtol_analysis.metrics import run_metrics
from stvtol_analysis.signals import RunSignals, build_signals
from stvtol_analysis.tables import (
    TABLES,
    GroupStats,
    group_runs,
    markdown_table,
    reductions,
    write_csv_table,
    write_rows_csv,
)
from stvtol_analysis.wind_angle import markdown_rows, wind_angle_figure, wind_angle_rows


@dataclass
class RunInput:
    """One bag to analyse, with an optional explicit label."""

    path: Path
    label: str | None = None


@dataclass
class Report:
    """Everything :func:`make_report` computed and wrote."""

    runs: list[RunSignals]
    metrics: list[dict[str, float]]
    groups: list[GroupStats]
    baseline: str
    reductions: list[dict[str, object]]
    files: list[Path] = field(default_factory=list)
    #: Hover error vs wind angle (crosswind runs only; see :mod:`stvtol_analysis.wind_angle`).
    wind_angle: list[dict[str, object]] = field(default_factory=list)

    def summary(self) -> str:
        """A few lines for the terminal."""
        lines = [f"{len(self.runs)} run(s), {len(self.groups)} configuration(s); "
                 f"baseline {self.baseline}"]
        for group in self.groups:
            m = group.mean
            lines.append(
                f"  {group.label} (n={group.runs}): hover RMSE {m['hover_rmse']:.4f} m, "
                f"max {m['hover_max']:.4f} m; tracking RMSE θ {m['track_theta']:.4f} rad, "
                f"Z {m['track_Z']:.4f} m; estimation RMSE θ {m['est_theta']:.4f} rad"
            )
        for row in self.wind_angle:
            lines.append(f"  {row['wind_model']} {row['angle_deg']:g}°: hover RMSE "
                         f"{row['hover_rmse_mean']:.4f} m, max {row['hover_max_mean']:.4f} m, "
                         f"Y RMSE {row['track_Y_mean']:.4f} m, ψ RMSE "
                         f"{row['track_psi_mean']:.4f} rad")
        problems = sum(len(run.warnings) for run in self.runs)
        if problems:
            lines.append(f"  {problems} data warning(s); see report.md")
        for row in self.reductions:
            if row["metric"] in ("hover_total", "hover_rmse", "hover_max", "track_theta",
                                 "track_Z") and np.isfinite(row["reduction_percent"]):
                lines.append(f"  {row['label']} vs {row['baseline']}: {row['quantity']} "
                             f"({row['metric']}) {row['reduction_percent']:+.1f}% reduction")
        return "\n".join(lines)


def parse_run_argument(text: str) -> RunInput:
    """``LABEL=PATH`` or ``PATH``."""
    label, sep, path = text.partition("=")
    if sep and label and not Path(text).exists():
        return RunInput(Path(path), label)
    return RunInput(Path(text))


def expand_inputs(inputs: Sequence[RunInput]) -> list[RunInput]:
    """A directory that is not a bag but holds bag directories stands for all of them."""
    expanded: list[RunInput] = []
    for item in inputs:
        path = item.path
        if path.is_dir() and not (path / "metadata.yaml").exists():
            children = sorted(p for p in path.iterdir() if (p / "metadata.yaml").is_file())
            if children:
                expanded.extend(RunInput(child, item.label) for child in children)
                continue
        expanded.append(item)
    return expanded


def make_report(
    inputs: Sequence[RunInput],
    out: Path,
    baseline: str | None = None,
    t_start_s: float = 0.0,
    window_s: float = 1.0,
    figures: bool = True,
) -> Report:
    """Analyse every run and write tables/figures/report into ``out``.

    Raises AnalysisInputError on bad input (naming the file).
    """
    items = expand_inputs(inputs)
    if not items:
        raise AnalysisInputError(Path("."), "no bag given")
    runs = [build_signals(load_run(item.path), item.label) for item in items]
    metrics = [run_metrics(run, t_start_s, window_s) for run in runs]
    groups = group_runs([r.label for r in runs], metrics, [r.seed for r in runs])
    labels = [g.label for g in groups]
    if baseline is None:
        baseline = labels[0]
    elif baseline not in labels:
        raise AnalysisInputError(Path(out), f"baseline '{baseline}' is not one of the run "
                                 f"labels {labels}")
    rows = reductions(groups, baseline)
    report = Report(runs, metrics, groups, baseline, rows)
    out.mkdir(parents=True, exist_ok=True)
    for name, (_, columns) in TABLES.items():
        report.files.append(write_csv_table(out / f"{name}.csv", groups, columns))
    report.files.append(write_rows_csv(out / "reductions.csv", rows))
    per_run = [{"bag": str(r.path), "label": r.label, "seed": r.seed, **m}
               for r, m in zip(runs, metrics, strict=True)]
    report.files.append(write_rows_csv(out / "runs.csv", per_run))
    report.wind_angle = wind_angle_rows(runs, metrics)
    if report.wind_angle:
        report.files.append(write_rows_csv(out / "hover_vs_wind_angle.csv", report.wind_angle))
    pictures = all_figures(_representatives(runs), out, window_s) if figures else []
    if figures:
        picture = wind_angle_figure(report.wind_angle, out / "fig12_hover_vs_wind_angle.png")
        pictures += [picture] if picture is not None else []
    report.files.extend(pictures)
    report.files.append(_write_markdown(report, out, pictures, t_start_s, window_s))
    return report


def _representatives(runs: Sequence[RunSignals]) -> list[RunSignals]:
    seen: dict[str, RunSignals] = {}
    for run in runs:
        seen.setdefault(run.label, run)
    return list(seen.values())


def _write_markdown(report: Report, out: Path, pictures: Sequence[Path], t_start_s: float,
                    window_s: float) -> Path:
    lines = ["# stvtol run report", ""]
    lines.append(f"Runs: {len(report.runs)}; metrics from t ≥ {t_start_s:g} s; sliding window "
                 f"{window_s:g} s; cells are mean ± sample std over the runs of a label "
                 f"(seeds); reductions are 100·(baseline − run)/baseline against "
                 f"**{report.baseline}**.")
    lines += ["", "| bag | label | seed | duration [s] | reference source (θ) |",
              "|---|---|---|---|---|"]
    for run in report.runs:
        duration = float(run.t[-1]) if run.t.size else 0.0
        lines.append(f"| {run.path} | {run.label} | {run.seed} | {duration:.2f} | "
                     f"{run.reference_source['theta']} |")
    for name, (title, columns) in TABLES.items():
        lines += ["", f"## {title}", "", markdown_table(report.groups, columns, report.baseline),
                  "", f"CSV: `{name}.csv`"]
    if report.wind_angle:
        lines += ["", "## Hover error vs wind angle", "",
                  "β = azimuth the wind comes from, clockwise from north (0 = head-on to the "
                  "belly); mean ± std over seeds. CSV: `hover_vs_wind_angle.csv`.", "",
                  *markdown_rows(report.wind_angle)]
    warnings = [f"- {run.path}: {w}" for run in report.runs for w in run.warnings]
    if warnings:
        lines += ["", "## Data warnings", "", *warnings]
    missing = sorted({k for m in report.metrics for k, v in m.items() if not np.isfinite(v)})
    if missing:
        lines += ["", "Not available from the recorded topics (shown as —): "
                  + ", ".join(missing)]
    if pictures:
        lines += ["", "## Figures", ""]
        lines += [f"![{p.stem}]({p.name})" for p in pictures]
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf8")
    return path
