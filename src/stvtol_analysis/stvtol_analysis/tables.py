"""Tables shaped like the paper's Tables 2–4, as group statistics over seeds.

Runs with the same label are seeds of one configuration; each cell is mean ± sample std over
them (n given). Table 2: observer estimation RMSE against ground truth (θ, q, Z, w, d_q, d_w)
and the mean sliding-window RMSE of d̂_q, d̂_w. Table 3: tracking RMSE of X, u, θ, q, Z, w.
Table 4: hover total error, RMSE and maximum deviation. Markdown tables end with one row per
label giving its change against the baseline in words ("+99.6 % (worse)", "−33.0 % (better)").
Table 5 (6-DOF, issue 8): lateral tracking RMSE of φ, ψ, Y and the largest |Y − Y_r|.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stvtol_analysis.metrics import change_words, mean_spread, percent_reduction

#: (metric key, column header, unit) per table.
TABLE2 = (
    ("est_theta", "θ", "rad"), ("est_q", "q", "rad/s"), ("est_Z", "Z", "m"),
    ("est_w", "w", "m/s"), ("est_d_q", "d_q", "rad/s²"), ("est_d_w", "d_w", "m/s²"),
    ("swrmse_d_q", "SW-RMSE d_q", "rad/s²"), ("swrmse_d_w", "SW-RMSE d_w", "m/s²"),
)
TABLE3 = (
    ("track_X", "X", "m"), ("track_u", "u", "m/s"), ("track_theta", "θ", "rad"),
    ("track_q", "q", "rad/s"), ("track_Z", "Z", "m"), ("track_w", "w", "m/s"),
)
TABLE4 = (
    ("hover_total", "total error ∫e dt", "m·s"), ("hover_rmse", "RMSE", "m"),
    ("hover_max", "max deviation", "m"),
)
TABLE5 = (
    ("track_phi", "φ", "rad"), ("track_psi", "ψ", "rad"), ("track_Y", "Y", "m"),
    ("lateral_max_Y", "max |Y − Y_r|", "m"),
)
TABLES = {
    "table2_estimation_rmse": ("Table 2 — observer estimation RMSE vs ground truth", TABLE2),
    "table3_tracking_rmse": ("Table 3 — tracking RMSE vs reference", TABLE3),
    "table4_hover": ("Table 4 — hover position error e(t) = ‖p − p_target‖", TABLE4),
    "table5_lateral": ("Table 5 — lateral (6-DOF) RMSE vs reference: roll φ, yaw ψ, Y", TABLE5),
}


@dataclass
class GroupStats:
    """mean/std/n per metric of one label."""

    label: str
    runs: int
    seeds: list[object]
    mean: dict[str, float]
    std: dict[str, float]
    n: dict[str, int]


def group_runs(labels: Sequence[str], metrics: Sequence[dict[str, float]],
               seeds: Sequence[object]) -> list[GroupStats]:
    """Group per-run metrics by label (first-seen order) and reduce them to mean ± spread."""
    order: list[str] = []
    for label in labels:
        if label not in order:
            order.append(label)
    groups = []
    for label in order:
        members = [m for lab, m in zip(labels, metrics, strict=True) if lab == label]
        member_seeds = [s for lab, s in zip(labels, seeds, strict=True) if lab == label]
        keys = list(members[0])
        stats = {k: mean_spread([m[k] for m in members]) for k in keys}
        groups.append(GroupStats(label, len(members), member_seeds,
                                 {k: v[0] for k, v in stats.items()},
                                 {k: v[1] for k, v in stats.items()},
                                 {k: v[2] for k, v in stats.items()}))
    return groups


def reductions(groups: Sequence[GroupStats], baseline: str) -> list[dict[str, object]]:
    """Rows (label, metric, baseline mean, mean, reduction %) for every non-baseline label."""
    base = next(g for g in groups if g.label == baseline)
    rows: list[dict[str, object]] = []
    for group in groups:
        if group.label == baseline:
            continue
        for _, columns in TABLES.values():
            for key, name, unit in columns:
                rows.append({
                    "label": group.label, "baseline": baseline, "metric": key,
                    "quantity": name, "unit": unit, "baseline_mean": base.mean[key],
                    "mean": group.mean[key],
                    "reduction_percent": percent_reduction(base.mean[key], group.mean[key]),
                })
    return rows


def _fmt(value: float, digits: int = 4) -> str:
    return "—" if not np.isfinite(value) else f"{value:.{digits}f}"


def cell(group: GroupStats, key: str) -> str:
    """``mean ± std`` (or the mean alone for one run, ``—`` when missing)."""
    mean, std = group.mean[key], group.std[key]
    if not np.isfinite(mean):
        return "—"
    return f"{_fmt(mean)} ± {_fmt(std)}" if np.isfinite(std) else _fmt(mean)


def markdown_table(groups: Sequence[GroupStats], columns: Sequence[tuple[str, str, str]],
                   baseline: str | None = None) -> str:
    """A Markdown table, one row per label (n = runs), plus change rows vs ``baseline``."""
    header = "| run | n | " + " | ".join(f"{name} [{unit}]" for _, name, unit in columns) + " |"
    lines = [header, "|" + "---|" * (len(columns) + 2)]
    for group in groups:
        lines.append(f"| {group.label} | {group.runs} | "
                     + " | ".join(cell(group, key) for key, _, _ in columns) + " |")
    if baseline is not None and len(groups) > 1:
        base = next(g for g in groups if g.label == baseline)
        for group in groups:
            if group.label == baseline:
                continue
            words = [change_words(base.mean[k], group.mean[k]) for k, _, _ in columns]
            lines.append(f"| change {group.label} vs {baseline} | | " + " | ".join(words) + " |")
    return "\n".join(lines)


def write_csv_table(path: Path, groups: Sequence[GroupStats],
                    columns: Sequence[tuple[str, str, str]]) -> Path:
    """CSV: label, runs, then ``<metric>_mean``, ``<metric>_std``, ``<metric>_n`` per column."""
    with open(path, "w", newline="", encoding="utf8") as stream:
        writer = csv.writer(stream)
        writer.writerow(["label", "runs"] + [f"{key}_{part}" for key, _, _ in columns
                                             for part in ("mean", "std", "n")])
        for group in groups:
            row: list[object] = [group.label, group.runs]
            for key, _, _ in columns:
                row += [group.mean[key], group.std[key], group.n[key]]
            writer.writerow(row)
    return path


def write_rows_csv(path: Path, rows: Sequence[dict[str, object]]) -> Path:
    """A list of dicts as CSV (header from the first row's keys)."""
    with open(path, "w", newline="", encoding="utf8") as stream:
        if rows:
            writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    return path
