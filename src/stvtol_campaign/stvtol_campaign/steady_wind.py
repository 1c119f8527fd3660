"""The steady-wind check: does each law hold a still hover at every steady FAWG wind level?

The ``steady_wind`` scenario steps the fan array's mean outlet speed through the levels of the
``steady_levels`` profile (0, 1, …, 7 m/s: a 2 s ramp, then 8 s held, no spatial variation, no
turbulence) with the mocap noise on. For each level and each run this module measures, over
the last ``window_s`` seconds of the hold (the level has then been held for 5 s):

* the peak-to-peak true pitch Δθ = max θ − min θ [deg] and altitude Δz [m];
* the wind at the hover point (the FAWG flow model at the target, fans spun up) [m/s].

Requirement (docs/envelope.md): Δθ ≤ 1° and Δz ≤ 1 cm at every level, for both laws; a run that
stops early (diverged, hit the wind wall) fails every level it did not finish. It runs on the
batch engine (:func:`stvtol_campaign.loop.run_batch`), the loop a campaign runs and the graph
replays; the laws fly side by side, one process each.
"""

from __future__ import annotations

import argparse
import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from stvtol_campaign.loop import STATES, BatchTraces
from stvtol_campaign.parallel import BatchJob, run_batches
from stvtol_campaign.planning import setup_for
from stvtol_wind.fawg_profile import RAMP, Profile, load_profile

SCENARIO = "steady_wind"
PROFILE = "steady_levels"
#: Seconds at the end of each hold over which the peak-to-peak is measured.
WINDOW_S = 3.0
#: The requirement: peak-to-peak pitch [deg] and altitude [m].
MAX_PITCH_P2P_DEG = 1.0
MAX_ALTITUDE_P2P_M = 0.01
THETA, Z = STATES.index("theta"), STATES.index("Z")


@dataclass(frozen=True)
class Level:
    """One held level: outlet speed [m/s], hold window [start, end) [s]."""

    outlet_speed: float
    start_s: float
    end_s: float


@dataclass(frozen=True)
class LevelResult:
    """One law × run × level: peak-to-peak pitch [deg], altitude [m], mean pitch [deg], wind at
    the hover point [m/s, positive = blowing from the wall towards −x], pass/fail; ``reason``
    is why the run stopped before the window ended (None if it did not)."""

    controller: str
    seed: int
    outlet_speed: float
    wind_speed: float
    pitch_mean_deg: float
    pitch_p2p_deg: float
    altitude_p2p_m: float
    reason: str | None

    @property
    def passed(self) -> bool:
        """Both peak-to-peak values within the requirement, run still flying."""
        return (self.reason is None and self.pitch_p2p_deg <= MAX_PITCH_P2P_DEG
                and self.altitude_p2p_m <= MAX_ALTITUDE_P2P_M)


def held_levels(profile: Profile) -> list[Level]:
    """The hold windows of a step/ramp profile: from the end of each ramp (or the start of a
    step) to the next segment's start (or the profile's end)."""
    segments = sorted(profile.segments, key=lambda s: s.start)
    levels = []
    for index, segment in enumerate(segments):
        end = segments[index + 1].start if index + 1 < len(segments) else profile.duration
        if segment.kind == RAMP:
            start, speed = segment.values["end"], segment.values["to"]
        else:
            start, speed = segment.start, segment.values.get("speed", math.nan)
        if math.isfinite(speed) and end > start:
            levels.append(Level(float(speed), float(start), float(end)))
    return levels


def _peak_to_peak(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(np.ptp(finite)) if finite.size else math.nan


def level_results(traces: BatchTraces, controller: str, seeds: Sequence[int],
                  levels: Sequence[Level], wind_speeds: Sequence[float],
                  window_s: float = WINDOW_S) -> list[LevelResult]:
    """Per run and level, the peak-to-peak values over the last ``window_s`` of the hold."""
    results = []
    for row, seed in enumerate(seeds):
        stopped_at = traces.time[traces.ticks[row] - 1] if traces.ticks[row] else -math.inf
        for level, wind_speed in zip(levels, wind_speeds, strict=True):
            window = (traces.time >= level.end_s - window_s) & (traces.time < level.end_s)
            finished = stopped_at >= level.end_s - traces.time[1] or traces.reason[row] is None
            pitch = np.degrees(traces.truth[window, row, THETA])
            results.append(LevelResult(
                controller, int(seed), level.outlet_speed, float(wind_speed),
                float(np.nanmean(pitch)) if finished else math.nan,
                _peak_to_peak(pitch) if finished else math.nan,
                _peak_to_peak(traces.truth[window, row, Z]) if finished else math.nan,
                None if finished else traces.reason[row]))
    return results


def hover_point_wind(setup_values: dict, levels: Sequence[Level],
                     target: Sequence[float]) -> list[float]:
    """|wind| [m/s] at the hover point at the end of each hold (the FAWG flow model alone)."""
    from stvtol_campaign.nodeconfig import fawg_parts
    from stvtol_wind.fawg_generator import FanArrayWindGenerator

    geometry, settings = fawg_parts(setup_values)
    fawg = FanArrayWindGenerator(geometry, load_profile(str(setup_values["profile"])), settings,
                                 seeds=np.array([0]), start_ns=None)
    fawg.start(0)
    position = np.asarray(target, float)[None, :]
    speeds = []
    for level in levels:
        fawg.advance(int(round((level.end_s - 1e-3) * 1e9)))
        speeds.append(float(np.linalg.norm(fawg.wind_at(position)[0])))
    return speeds


def steady_wind_check(controllers: Sequence[str] = ("ssmc", "pid"),
                      seeds: Sequence[int] = (1,), observer: str = "scfo",
                      scenario: str = SCENARIO, show_progress: bool = False,
                      ) -> tuple[list[LevelResult], dict[str, BatchTraces]]:
    """Fly ``scenario`` with each controller on ``seeds`` (one batch per controller, the
    controllers side by side: :func:`stvtol_campaign.parallel.run_batches`) and measure every
    held level; also returns each controller's traces."""
    setups = {c: setup_for(scenario, c, observer, {}) for c in controllers}
    jobs = [BatchJob(setup, tuple(int(s) for s in seeds)) for setup in setups.values()]
    with tqdm(total=len(jobs), unit="law", disable=not show_progress,
              desc="steady wind") as bar:
        traces = run_batches(jobs, done=lambda _job: bar.update(1))
    results: list[LevelResult] = []
    traces_of: dict[str, BatchTraces] = {}
    for (controller, setup), trace in zip(setups.items(), traces, strict=True):
        (fawg_source,) = [s for s in setup.winds if s.kind == "fawg"]
        levels = held_levels(load_profile(str(fawg_source.values["profile"])))
        levels = [lv for lv in levels if lv.end_s <= setup.duration_s + 1e-9]
        winds = hover_point_wind(dict(fawg_source.values), levels, setup.setpoint.at(0.0))
        traces_of[controller] = trace
        results += level_results(trace, controller, seeds, levels, winds)
    return results, traces_of


def markdown_table(results: Sequence[LevelResult]) -> str:
    """One row per law × level (worst run), with the requirement's verdict."""
    lines = ["| law | outlet [m/s] | wind at hover [m/s] | mean θ [deg] | Δθ p-p [deg] | "
             "Δz p-p [mm] | verdict |", "|---|---|---|---|---|---|---|"]
    keys = sorted({(r.controller, r.outlet_speed) for r in results},
                  key=lambda k: (k[0] != "ssmc", k[1]))
    for controller, speed in keys:
        rows = [r for r in results if r.controller == controller and r.outlet_speed == speed]
        failed = [r for r in rows if r.reason is not None]
        worst_pitch = max(r.pitch_p2p_deg for r in rows)
        worst_z = max(r.altitude_p2p_m for r in rows)
        verdict = ("stopped: " + str(failed[0].reason) if failed
                   else "pass" if all(r.passed for r in rows) else "FAIL")
        lines.append(f"| {controller} | {speed:.0f} | {rows[0].wind_speed:.2f} | "
                     f"{np.mean([r.pitch_mean_deg for r in rows]):.1f} | {worst_pitch:.2f} | "
                     f"{1000 * worst_z:.1f} | {verdict} |")
    return "\n".join(lines)


def write_csv(results: Sequence[LevelResult], path: Path) -> None:
    """Every law × run × level as a CSV row."""
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(["controller", "seed", "outlet_speed_mps", "wind_speed_mps",
                         "pitch_mean_deg", "pitch_p2p_deg", "altitude_p2p_m", "passed",
                         "reason"])
        for r in results:
            writer.writerow([r.controller, r.seed, r.outlet_speed, f"{r.wind_speed:.4f}",
                             f"{r.pitch_mean_deg:.4f}", f"{r.pitch_p2p_deg:.4f}",
                             f"{r.altitude_p2p_m:.6f}", r.passed, r.reason or ""])


def plot_traces(traces_of: dict[str, BatchTraces], levels: Sequence[Level], path: Path,
                seed: int) -> None:
    """True pitch and altitude of the first run (``seed``) of each law, the measured windows
    shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = {"ssmc": "tab:red", "pid": "tab:blue"}
    figure, (pitch_axis, z_axis) = plt.subplots(2, 1, sharex=True, figsize=(10, 6))
    for controller, traces in traces_of.items():
        colour = colours.get(controller, None)
        pitch_axis.plot(traces.time, np.degrees(traces.truth[:, 0, THETA]), color=colour,
                        lw=0.8, label=controller.upper())
        z_axis.plot(traces.time, 1000 * (traces.truth[:, 0, Z] - traces.target[:, 0, 2]),
                    color=colour, lw=0.8, label=controller.upper())
    for level in levels:
        for axis in (pitch_axis, z_axis):
            axis.axvspan(level.end_s - WINDOW_S, level.end_s, color="0.9", zorder=0)
        pitch_axis.annotate(f"{level.outlet_speed:.0f} m/s", (level.end_s - WINDOW_S, 1.0),
                            xycoords=("data", "axes fraction"), va="top", fontsize=8)
    pitch_axis.set_ylabel("true pitch θ [deg]")
    z_axis.set_ylabel("altitude error z − z_target [mm] (down +)")
    z_axis.set_xlabel("time [s]  (grey: the measured last 3 s of each level)")
    pitch_axis.legend(loc="upper right")
    pitch_axis.set_title(f"Steady FAWG levels: hover attitude and altitude (seed {seed}, "
                         "mocap noise on)")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def main(argv: Sequence[str] | None = None) -> int:
    """``stvtol-steady-wind``: run the check, print the table, write CSV/Markdown/PNG."""
    parser = argparse.ArgumentParser(
        prog="stvtol-steady-wind",
        description="Hover at each steady FAWG level (steady_wind scenario) with each control "
                    "law on the batch engine; report peak-to-peak pitch and altitude over the "
                    f"last {WINDOW_S:g} s of each level (requirement: ≤ {MAX_PITCH_P2P_DEG:g}° "
                    f"and ≤ {1000 * MAX_ALTITUDE_P2P_M:g} mm).")
    parser.add_argument("--controllers", nargs="+", default=["ssmc", "pid"],
                        choices=["ssmc", "pid"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[1])
    parser.add_argument("--out", type=Path, default=None,
                        help="directory for steady_wind.csv, steady_wind.md, steady_wind.png")
    args = parser.parse_args(argv)
    results, traces_of = steady_wind_check(args.controllers, args.seeds, show_progress=True)
    table = markdown_table(results)
    print(table)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        write_csv(results, args.out / "steady_wind.csv")
        (args.out / "steady_wind.md").write_text(table + "\n", encoding="utf-8")
        plot_traces(traces_of, held_levels(load_profile(PROFILE)), args.out / "steady_wind.png",
                    args.seeds[0])
        print(f"wrote {args.out}/steady_wind.{{csv,md,png}}")
    return 0 if all(r.passed for r in results) else 1
