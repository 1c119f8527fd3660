"""PNG figures like the paper's Figures 5–9 and 11 (matplotlib, headless Agg backend).

One representative run per label (its first seed) is drawn.

* fig5_states.png — true vs estimated θ, q, Z, w (Figure 5);
* fig6_disturbances.png — true vs estimated d_q, d_w and their sliding-window RMSE (Figure 6);
* fig7_position.png — X and u vs reference (Figure 7);
* fig8_pitch.png — θ and q vs reference (Figure 8);
* fig9_altitude.png — Z and w vs reference (Figure 9);
* fig11_hover.png — pitch, altitude, x–altitude trajectory around the target and e(t)
  (Figure 11).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from stvtol_analysis.metrics import sliding_rmse, window_samples  # noqa: E402
from stvtol_analysis.signals import RunSignals  # noqa: E402

NAMES = {"X": "X [m]", "u": "u [m/s]", "theta": "θ [rad]", "q": "q [rad/s]", "Z": "Z [m]",
         "w": "w [m/s]", "d_q": "d_q [rad/s²]", "d_w": "d_w [m/s²]"}


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _tracking(runs: Sequence[RunSignals], keys: tuple[str, str], path: Path,
              title: str) -> Path:
    fig, axes = plt.subplots(len(keys), 1, figsize=(8, 5.5), sharex=True)
    for axis, key in zip(axes, keys, strict=True):
        for run in runs:
            axis.plot(run.t, run.truth[key], lw=1.0, label=run.label)
        axis.plot(runs[0].t, runs[0].reference[key], "k--", lw=1.0,
                  label=f"reference ({runs[0].reference_source[key]})")
        axis.set_ylabel(NAMES[key])
        axis.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    axes[0].set_title(title)
    axes[-1].set_xlabel("t [s]")
    return _save(fig, path)


def estimation_figure(runs: Sequence[RunSignals], path: Path) -> Path | None:
    """Figure 5: states and their estimates; None when no run has observer estimates."""
    runs = [r for r in runs if r.estimate]
    if not runs:
        return None
    fig, axes = plt.subplots(4, 1, figsize=(8, 8), sharex=True)
    for axis, key in zip(axes, ("theta", "q", "Z", "w"), strict=True):
        axis.plot(runs[0].t, runs[0].truth[key], "k", lw=1.2, label="true")
        for run in runs:
            axis.plot(run.t, run.estimate[key], lw=0.9, label=f"{run.label} estimate")
        axis.set_ylabel(NAMES[key])
        axis.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title("System states and observer estimates")
    axes[-1].set_xlabel("t [s]")
    return _save(fig, path)


def disturbance_figure(runs: Sequence[RunSignals], path: Path, window_s: float) -> Path | None:
    """Figure 6: disturbance estimates and sliding-window RMSE; None without estimates."""
    runs = [r for r in runs if r.estimated_disturbance and r.true_disturbance]
    if not runs:
        return None
    fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    for column, key in enumerate(("d_q", "d_w")):
        axes[0, column].plot(runs[0].t, runs[0].true_disturbance[key], "k", lw=1.2,
                             label="true")
        for run in runs:
            axes[0, column].plot(run.t, run.estimated_disturbance[key], lw=0.9, label=run.label)
            window = window_samples(run.t, window_s)
            error = run.estimated_disturbance[key] - run.true_disturbance[key]
            sliding = sliding_rmse(error, window)
            if sliding.size:
                axes[1, column].plot(run.t[window - 1:], sliding, lw=1.0, label=run.label)
        axes[0, column].set_ylabel(NAMES[key])
        axes[1, column].set_ylabel(f"sliding RMSE ({window_s:g} s) {NAMES[key]}")
        axes[1, column].set_xlabel("t [s]")
        for row in (0, 1):
            axes[row, column].grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    axes[0, 0].set_title("Disturbance estimates")
    return _save(fig, path)


def hover_figure(runs: Sequence[RunSignals], path: Path) -> Path | None:
    """Figure 11: attitude and altitude responses, trajectory around the target, e(t)."""
    runs = [r for r in runs if r.target is not None and r.position is not None]
    if not runs:
        return None
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    for run in runs:
        axes[0, 0].plot(run.t, np.degrees(run.truth["theta"]), lw=1.0, label=run.label)
        axes[0, 1].plot(run.t, -run.truth["Z"], lw=1.0, label=run.label)
        step = max(1, run.t.size // 150)
        axes[1, 0].scatter(run.position[::step, 0], -run.position[::step, 2], s=8, alpha=0.6,
                           label=run.label)
        distance = np.linalg.norm(run.position - run.target, axis=1)
        axes[1, 1].plot(run.t, distance, lw=1.0, label=run.label)
    target = runs[0].target
    finite = np.isfinite(target[:, 0])
    if np.any(finite):
        last = target[finite][-1]
        axes[1, 0].scatter([last[0]], [-last[2]], marker="x", s=80, c="k", label="target")
        axes[0, 1].plot(runs[0].t, -target[:, 2], "k--", lw=1.0, label="target")
    axes[0, 0].set_ylabel("θ [deg]")
    axes[0, 1].set_ylabel("altitude −Z [m]")
    axes[1, 0].set_xlabel("X [m]")
    axes[1, 0].set_ylabel("altitude −Z [m]")
    axes[1, 1].set_ylabel("e(t) = ‖p − p_target‖ [m]")
    for axis in axes.flat:
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    axes[0, 0].set_xlabel("t [s]")
    axes[0, 1].set_xlabel("t [s]")
    axes[1, 1].set_xlabel("t [s]")
    return _save(fig, path)


def all_figures(runs: Sequence[RunSignals], out: Path, window_s: float) -> list[Path]:
    """Write every figure the data allows into ``out``; returns the written paths."""
    written = [
        estimation_figure(runs, out / "fig5_states.png"),
        disturbance_figure(runs, out / "fig6_disturbances.png", window_s),
        _tracking(runs, ("X", "u"), out / "fig7_position.png", "Horizontal position tracking"),
        _tracking(runs, ("theta", "q"), out / "fig8_pitch.png", "Pitch tracking"),
        _tracking(runs, ("Z", "w"), out / "fig9_altitude.png", "Altitude tracking"),
        hover_figure(runs, out / "fig11_hover.png"),
    ]
    return [p for p in written if p is not None]
