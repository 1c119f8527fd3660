"""Hover error against wind angle (crosswind experiments, issue 8; docs/design.md §9 hover metrics).

A run belongs to this view when its run info carries ``wind: {model: <name>, angle_deg: <β>}``
(the bring-up's crosswind experiment writes it; β = azimuth the wind comes from, clockwise from
north, 0 = head-on to the hovering vehicle's belly). Runs are grouped by (model, β) — seeds of
one point — and each point gets mean and sample std (ddof = 1) of the hover RMSE, maximum
deviation and total error, and of the lateral RMSEs (φ, ψ, Y).

Output: ``hover_vs_wind_angle.csv`` (one row per model and angle) and
``fig12_hover_vs_wind_angle.png`` (hover RMSE and maximum deviation vs β, one line per wind
model, error bars = std over seeds when there are several; Y RMSE vs β below).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from stvtol_analysis.metrics import mean_spread  # noqa: E402
from stvtol_analysis.signals import RunSignals  # noqa: E402

#: Metrics reported per (model, angle).
METRICS = ("hover_rmse", "hover_max", "hover_total", "track_phi", "track_psi", "track_Y")


def wind_tag(run: RunSignals) -> tuple[str, float] | None:
    """(model, angle_deg) of a run, or None when its run info has no usable ``wind`` entry."""
    wind = run.run_info.get("wind") if isinstance(run.run_info, dict) else None
    if not isinstance(wind, dict):
        return None
    model, angle = wind.get("model"), wind.get("angle_deg")
    if not isinstance(model, str) or isinstance(angle, bool) or \
            not isinstance(angle, int | float) or not math.isfinite(float(angle)):
        return None
    return model, float(angle)


def wind_angle_rows(runs: Sequence[RunSignals],
                    metrics: Sequence[dict[str, float]]) -> list[dict[str, Any]]:
    """One row per (model, angle), sorted; empty when no run is tagged."""
    groups: dict[tuple[str, float], list[dict[str, float]]] = {}
    for run, values in zip(runs, metrics, strict=True):
        tag = wind_tag(run)
        if tag is not None:
            groups.setdefault(tag, []).append(values)
    rows = []
    for (model, angle), members in sorted(groups.items()):
        row: dict[str, Any] = {"wind_model": model, "angle_deg": angle, "runs": len(members)}
        for key in METRICS:
            mean, std, _ = mean_spread([m.get(key, float("nan")) for m in members])
            row[f"{key}_mean"], row[f"{key}_std"] = mean, std
        rows.append(row)
    return rows


def wind_angle_figure(rows: Sequence[dict[str, Any]], path: Path) -> Path | None:
    """fig12: hover RMSE, maximum deviation and Y RMSE vs wind angle; None without rows."""
    if not rows:
        return None
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for model in sorted({r["wind_model"] for r in rows}):
        points = [r for r in rows if r["wind_model"] == model]
        angles = [r["angle_deg"] for r in points]
        for axis, key in zip(axes, ("hover_rmse", "hover_max", "track_Y"), strict=True):
            std = [r[f"{key}_std"] if np.isfinite(r[f"{key}_std"]) else 0.0 for r in points]
            axis.errorbar(angles, [r[f"{key}_mean"] for r in points], yerr=std, marker="o",
                          capsize=3, label=model)
    for axis, title in zip(axes, ("hover RMSE of e(t) [m]", "max deviation of e(t) [m]",
                                  "lateral Y RMSE [m]"), strict=True):
        axis.set_xlabel("wind angle off the heading β [deg]")
        axis.set_title(title)
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def markdown_rows(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The rows as a Markdown table (mean ± std when several seeds)."""
    def cell(row: dict[str, Any], key: str) -> str:
        mean, std = row[f"{key}_mean"], row[f"{key}_std"]
        if not np.isfinite(mean):
            return "—"
        return f"{mean:.4f} ± {std:.4f}" if np.isfinite(std) else f"{mean:.4f}"

    lines = ["| wind | angle [deg] | runs | hover RMSE [m] | max deviation [m] | ∫e dt [m·s] | "
             "φ RMSE [rad] | ψ RMSE [rad] | Y RMSE [m] |", "|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        lines.append(f"| {row['wind_model']} | {row['angle_deg']:g} | {row['runs']} | "
                     + " | ".join(cell(row, k) for k in METRICS) + " |")
    return lines
