"""Bags → metrics → Markdown report, CSV tables, PNG figures, printed summary (docs/design.md §9).

Run outcomes: every analysed bag says how its run ended (the plant's final status: completed,
diverged, hit the wind wall); runs that ended early and were not analysed (an experiment leaves
them out of the metrics) are handed in as :class:`RunOutcomeEntry`. The report tallies them per
label in words (``outcomes.csv``, section "Run outcomes", the summary).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from stvtol_analysis.bag_reader import load_run
from stvtol_analysis.errors import AnalysisInputError
from stvtol_analysis.figures import all_figures
from stvtol_analysis.metrics import change_words, run_metrics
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
    """One bag to analyse, with an optional explicit label and, when the caller knows it
    (the experiment runner), how the run ended (outcome in words, reason); else the bag's."""

    path: Path
    label: str | None = None
    outcome: str | None = None
    reason: str = ""


#: Outcome words in report order (stvtol_dynamics.simulator.Outcome values).
OUTCOME_ORDER = ("completed", "diverged", "hit the wind wall", "failed", "interrupted")


@dataclass(frozen=True)
class RunOutcomeEntry:
    """How one run ended: label, seed, outcome in words, the reason (empty when completed)."""

    label: str
    seed: object
    outcome: str
    reason: str = ""
    path: Path | None = None


def outcome_tally(entries: Sequence[RunOutcomeEntry]) -> dict[str, dict[str, int]]:
    """label → {outcome words: count}, labels and outcomes in first-seen / report order."""
    tally: dict[str, dict[str, int]] = {}
    for entry in entries:
        counts = tally.setdefault(entry.label, {})
        counts[entry.outcome] = counts.get(entry.outcome, 0) + 1
    order = {word: i for i, word in enumerate(OUTCOME_ORDER)}
    return {label: dict(sorted(counts.items(), key=lambda kv: order.get(kv[0], len(order))))
            for label, counts in tally.items()}


def tally_text(counts: dict[str, int]) -> str:
    """'2 completed, 1 hit the wind wall'."""
    return ", ".join(f"{n} {word}" for word, n in counts.items())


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
    #: How every run ended: the analysed bags and the runs handed in as not analysed.
    outcomes: list[RunOutcomeEntry] = field(default_factory=list)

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
        if any(entry.outcome != "completed" for entry in self.outcomes):
            lines.append("  outcomes: " + "; ".join(
                f"{label} {tally_text(counts)}"
                for label, counts in outcome_tally(self.outcomes).items()))
        problems = sum(len(run.warnings) for run in self.runs)
        if problems:
            lines.append(f"  {problems} data warning(s); see report.md")
        for row in self.reductions:
            if row["metric"] in ("hover_total", "hover_rmse", "hover_max", "track_theta",
                                 "track_Z") and np.isfinite(row["reduction_percent"]):
                lines.append(f"  {row['label']} vs {row['baseline']}: {row['quantity']} "
                             f"({row['metric']}) "
                             f"{change_words(row['baseline_mean'], row['mean'])}")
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
    outcomes: Sequence[RunOutcomeEntry] = (),
) -> Report:
    """Analyse every run and write tables/figures/report into ``out``; ``outcomes``: runs
    that were not analysed (ended early), counted in the report's outcome tally.

    Raises AnalysisInputError on bad input (naming the file).
    """
    items = expand_inputs(inputs)
    if not items:
        raise AnalysisInputError(Path("."), "no bag given")
    runs = [build_signals(load_run(item.path), item.label) for item in items]
    for item, run in zip(items, runs, strict=True):
        if item.outcome is not None:
            run.outcome, run.outcome_reason = item.outcome, item.reason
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
    report.outcomes = [RunOutcomeEntry(r.label, r.seed, r.outcome or "not recorded",
                                       r.outcome_reason, r.path) for r in runs]
    report.outcomes += list(outcomes)
    for run in runs:
        if run.outcome not in (None, "completed"):
            run.warnings.append(f"the run ended early ({run.outcome}: {run.outcome_reason}); "
                                "its metrics cover the recorded part")
    out.mkdir(parents=True, exist_ok=True)
    for name, (_, columns) in TABLES.items():
        report.files.append(write_csv_table(out / f"{name}.csv", groups, columns))
    report.files.append(write_rows_csv(out / "reductions.csv", rows))
    per_run = [{"bag": str(r.path), "label": r.label, "seed": r.seed, **m}
               for r, m in zip(runs, metrics, strict=True)]
    report.files.append(write_rows_csv(out / "runs.csv", per_run))
    report.files.append(write_rows_csv(out / "outcomes.csv", [
        {"label": e.label, "seed": e.seed, "outcome": e.outcome, "reason": e.reason,
         "bag": "" if e.path is None else str(e.path)} for e in report.outcomes]))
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


def _outcome_lines(entries: Sequence[RunOutcomeEntry]) -> list[str]:
    """The "Run outcomes" section: the tally per label and every run that did not complete."""
    tally = outcome_tally(entries)
    words = [w for w in OUTCOME_ORDER if any(w in c for c in tally.values())]
    words += sorted({w for c in tally.values() for w in c} - set(words))
    lines = ["", "## Run outcomes", "",
             "How each run ended (the plant's outcome; a run that diverged or hit the wind wall "
             "counts like a divergence). CSV: `outcomes.csv`.", "",
             "| label | " + " | ".join(words) + " |", "|---|" + "---|" * len(words)]
    for label, counts in tally.items():
        lines.append(f"| {label} | " + " | ".join(str(counts.get(w, 0)) for w in words) + " |")
    early = [e for e in entries if e.outcome != "completed"]
    if early:
        lines += ["", "| label | seed | outcome | reason |", "|---|---|---|---|"]
        lines += [f"| {e.label} | {e.seed} | {e.outcome} | {e.reason.replace('|', '/')} |"
                  for e in early]
    return lines


def _write_markdown(report: Report, out: Path, pictures: Sequence[Path], t_start_s: float,
                    window_s: float) -> Path:
    lines = ["# stvtol run report", ""]
    lines.append(f"Runs: {len(report.runs)}; metrics from t ≥ {t_start_s:g} s; sliding window "
                 f"{window_s:g} s; cells are mean ± sample std over the runs of a label "
                 f"(seeds); changes are 100·(run − baseline)/baseline against "
                 f"**{report.baseline}**, negative = lower error = better.")
    lines += ["", "| bag | label | seed | duration [s] | reference source (θ) |",
              "|---|---|---|---|---|"]
    for run in report.runs:
        duration = float(run.t[-1]) if run.t.size else 0.0
        lines.append(f"| {run.path} | {run.label} | {run.seed} | {duration:.2f} | "
                     f"{run.reference_source['theta']} |")
    lines += _outcome_lines(report.outcomes)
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
