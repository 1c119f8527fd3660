"""PNG figures like the paper's Figures 5–9 and 11 (matplotlib, headless Agg backend).

One representative run per label (its first seed) is drawn. Each configuration keeps one colour
in every figure (:func:`label_colours`); the true signal is black and drawn on top of the
estimates, so an estimate that tracks it is seen around it, not over it.

* fig5_states.png — true vs estimated θ, q, Z, w (Figure 5);
* fig6_disturbances.png — true vs estimated d_q, d_w over the run and in a zoomed window, the
  estimation error d̂ − d and its sliding-window RMSE (Figure 6);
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


#: Colours of the study's configurations, the same in every figure: the method under test warm
#: (SCFO, SSMC), the baselines cool (LESO, PID), LESOF green. Other labels take the next unused
#: colour of matplotlib's tab10 cycle in the order they appear.
KNOWN_COLOURS = {"SCFO": "tab:red", "SSMC": "tab:red", "LESOF": "tab:green", "LESO": "tab:blue",
                 "PID": "tab:blue"}
TRUE_STYLE = {"color": "k", "lw": 1.3, "zorder": 5}
#: Length of the zoomed window of Figure 6 [s] (a 20 s trace of a 200 Hz estimate is a blur).
ZOOM_S = 2.0


def label_colours(labels: Sequence[str]) -> dict[str, str]:
    """A colour per label: the study's configurations their fixed colour, others in order."""
    colours = {label: KNOWN_COLOURS[label] for label in labels if label in KNOWN_COLOURS}
    spare = [f"tab:{name}" for name in ("orange", "purple", "brown", "pink", "olive", "cyan",
                                         "gray", "red", "blue", "green")
             if f"tab:{name}" not in colours.values()]
    for label in labels:
        if label not in colours:
            colours[label] = spare.pop(0) if spare else "tab:gray"
    return colours


def zoom_window(t: np.ndarray, length_s: float = ZOOM_S) -> tuple[float, float]:
    """The zoomed window of a trace: ``length_s`` centred on the middle of the finite times
    (the whole trace when it is shorter)."""
    finite = t[np.isfinite(t)]
    if finite.size == 0:
        return 0.0, length_s
    start, end = float(finite[0]), float(finite[-1])
    if end - start <= length_s:
        return start, end
    middle = 0.5 * (start + end)
    return middle - 0.5 * length_s, middle + 0.5 * length_s


def _rms(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(np.sqrt(np.mean(finite**2))) if finite.size else 0.0


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _tracking(runs: Sequence[RunSignals], keys: tuple[str, str], path: Path,
              title: str) -> Path:
    fig, axes = plt.subplots(len(keys), 1, figsize=(8, 5.5), sharex=True)
    colours = label_colours([run.label for run in runs])
    for axis, key in zip(axes, keys, strict=True):
        for run in runs:
            axis.plot(run.t, run.truth[key], lw=1.0, color=colours[run.label], label=run.label)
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
    colours = label_colours([run.label for run in runs])
    for axis, key in zip(axes, ("theta", "q", "Z", "w"), strict=True):
        for run in runs:
            axis.plot(run.t, run.estimate[key], lw=0.9, color=colours[run.label],
                      label=f"{run.label} estimate")
        axis.plot(runs[0].t, runs[0].truth[key], label="true", **TRUE_STYLE)
        axis.set_ylabel(NAMES[key])
        axis.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title("System states and observer estimates")
    axes[-1].set_xlabel("t [s]")
    return _save(fig, path)


def disturbance_figure(runs: Sequence[RunSignals], path: Path, window_s: float) -> Path | None:
    """Figure 6, per channel (d_q, d_w): the true disturbance on top of every estimate over the
    run (the zoomed window shaded), the same in the zoomed window, the estimation error d̂ − d,
    and its sliding-window RMSE. None without estimates."""
    runs = [r for r in runs if r.estimated_disturbance and r.true_disturbance]
    if not runs:
        return None
    colours = label_colours([run.label for run in runs])
    start, end = zoom_window(runs[0].t)
    fig, axes = plt.subplots(4, 2, figsize=(11, 11))
    for column, key in enumerate(("d_q", "d_w")):
        overview, zoom, error_axis, sliding_axis = axes[:, column]
        t_true, true = runs[0].t, runs[0].true_disturbance[key]
        inside = (t_true >= start) & (t_true <= end)
        # The noisiest estimate first, so that the closer ones are drawn over it.
        for run in sorted(runs, key=lambda r: -_rms(r.estimated_disturbance[key]
                                                     - r.true_disturbance[key])):
            colour = colours[run.label]
            estimate = run.estimated_disturbance[key]
            overview.plot(run.t, estimate, lw=0.8, alpha=0.8, color=colour, label=run.label)
            shown = (run.t >= start) & (run.t <= end)
            zoom.plot(run.t[shown], estimate[shown], lw=1.0, color=colour, label=run.label)
            error = estimate - run.true_disturbance[key]
            error_axis.plot(run.t, error, lw=0.7, alpha=0.8, color=colour, label=run.label)
            window = window_samples(run.t, window_s)
            sliding = sliding_rmse(error, window)
            if sliding.size:
                sliding_axis.plot(run.t[window - 1:], sliding, lw=1.0, color=colour,
                                  label=run.label)
        overview.plot(t_true, true, label="true", **TRUE_STYLE)
        overview.axvspan(start, end, color="0.85", zorder=0)
        zoom.plot(t_true[inside], true[inside], label="true", **TRUE_STYLE)
        error_axis.axhline(0.0, **TRUE_STYLE)
        overview.set_ylabel(NAMES[key])
        zoom.set_ylabel(f"{NAMES[key]}, {start:.1f}–{end:.1f} s")
        error_axis.set_ylabel(f"error d̂ − d, {NAMES[key].split()[-1]}")
        sliding_axis.set_ylabel(f"sliding RMSE ({window_s:g} s)")
        overview.set_title(f"{key}: true (black) and estimates" if column == 0 else key)
        for axis in (overview, zoom, error_axis, sliding_axis):
            axis.grid(alpha=0.3)
            axis.set_xlabel("t [s]")
    for axis in (axes[0, 0], axes[1, 0]):  # legend in the configurations' order, true last
        handles, names = axis.get_legend_handles_labels()
        order = sorted(range(len(names)), key=lambda i: ([r.label for r in runs] + ["true"])
                       .index(names[i]))
        axis.legend([handles[i] for i in order], [names[i] for i in order], fontsize=8,
                    loc="best")
    return _save(fig, path)


def hover_figure(runs: Sequence[RunSignals], path: Path) -> Path | None:
    """Figure 11: attitude and altitude responses, trajectory around the target, e(t)."""
    runs = [r for r in runs if r.target is not None and r.position is not None]
    if not runs:
        return None
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    colours = label_colours([run.label for run in runs])
    for run in runs:
        colour = colours[run.label]
        axes[0, 0].plot(run.t, np.degrees(run.truth["theta"]), lw=1.0, color=colour,
                        label=run.label)
        axes[0, 1].plot(run.t, -run.truth["Z"], lw=1.0, color=colour, label=run.label)
        step = max(1, run.t.size // 150)
        axes[1, 0].scatter(run.position[::step, 0], -run.position[::step, 2], s=8, alpha=0.6,
                           color=colour, label=run.label)
        distance = np.linalg.norm(run.position - run.target, axis=1)
        axes[1, 1].plot(run.t, distance, lw=1.0, color=colour, label=run.label)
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
