"""``stvtol-demo``: the main job — the paper's two experiments through the real node graph.

Runs ``paper_fawg_hover`` (SSMC vs PID, 90 s in the fan-array wind) and ``paper_observers``
(the same ESMC fed by SCFO, LESOF and LESO under the lumped Dryden disturbance) with every node
in its own process, exactly as ``ros2 run`` starts it, in lockstep, each process spinning
rclpy's EventsExecutor (``--executor single`` for the SingleThreadedExecutor: same results,
about 1.4× slower; docs/performance.md), two graphs at a time (``--jobs``,
each in a ROS domain of its own: the 2 cores have room beside one graph's serial tick chain,
and lockstep bags do not depend on the load); records a bag per run under
``bags/``, writes the reports (Markdown, CSV tables, PNG figures) under ``bags/<experiment>/
report/`` and prints the headline comparison next to the paper's numbers (docs/design.md §10).
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Sequence
from pathlib import Path

from stvtol_analysis.metrics import change_words
from stvtol_bringup.experiments import EXPERIMENTS, run_experiments
from stvtol_bringup.sim_cli import execute, restore_ctrl_c

#: Graphs at once: the 2-core machine has idle time while one process graph's messages travel the
#: tick chain; a third graph would only compete for the same cores (docs/performance.md).
DEFAULT_JOBS = 2

#: The paper's figures (docs/reproduction.md maps each to what it measures): Table 4 hover
#: changes SSMC vs PID; Table 2 *state-estimation* RMSE changes SCFO vs LESO (θ̂, ẑ against the
#: true states — the abstract's 65 % and 88 %); Table 3 SCFO *tracking* RMSEs.
PAPER_FAWG = {"hover_total": -33.0, "hover_rmse": (0.65, 0.42), "hover_max": -27.0}
PAPER_OBSERVERS = {"est_theta": -65.0, "est_Z": -88.0,
                   "scfo_rmse": {"X": 0.4002, "u": 0.2562, "theta": 0.0325, "q": 0.0408,
                                 "Z": 0.1119, "w": 0.1008}}


class _Missing(dict):
    """A configuration without a report group: every metric reads as NaN."""

    def __missing__(self, key: str) -> float:
        return math.nan


def _group(report: object, label: str) -> dict[str, float]:
    for group in report.groups:
        if group.label == label:
            return _Missing(group.mean)
    return _Missing()


def _outcome_line(report: object | None) -> list[str]:
    """'  outcomes: SSMC 1 hit the wind wall; PID 1 completed' when a run did not complete."""
    from stvtol_analysis.report import outcome_tally, tally_text

    entries = getattr(report, "outcomes", [])
    if not any(entry.outcome != "completed" for entry in entries):
        return []
    return ["  outcomes: " + "; ".join(f"{label} {tally_text(counts)}" for label, counts
                                      in outcome_tally(entries).items())
            + " (an early end's metrics cover its recorded part)"]


def _signed(percent: float) -> str:
    """A paper change as "−33 %"."""
    return f"{percent:+.0f} %".replace("-", "−")


def headline(fawg: object | None, observers: object | None) -> str:
    """The comparison table printed at the end of the demo: each paper figure beside the
    same quantity of this run (changes of errors in words: "(better)" is lower)."""
    lines = ["", "Headline (this run vs the paper; the pre-registered 30-seed comparison with "
             "confidence intervals is docs/reproduction.md)", ""]
    if fawg is not None:
        ssmc, pid = _group(fawg, "SSMC"), _group(fawg, "PID")
        total = change_words(pid["hover_total"], ssmc["hover_total"])
        deviation = change_words(pid["hover_max"], ssmc["hover_max"])
        lines += [
            "FAWG hover, SSMC vs PID (Table 4)        this run                paper",
            f"  total error ∫e dt                {total:>20s}"
            f"    {_signed(PAPER_FAWG['hover_total'])}",
            f"  hover RMSE PID → SSMC            {pid['hover_rmse']:8.3f} → "
            f"{ssmc['hover_rmse']:.3f} m"
            f"    {PAPER_FAWG['hover_rmse'][0]:.2f} → {PAPER_FAWG['hover_rmse'][1]:.2f} m",
            f"  maximum deviation                {deviation:>20s}"
            f"    {_signed(PAPER_FAWG['hover_max'])}",
            *_outcome_line(fawg),
            "",
        ]
    if observers is not None:
        scfo, lesof, leso = (_group(observers, k) for k in ("SCFO", "LESOF", "LESO"))
        lines += [
            "Observers, state-estimation RMSE (Table 2)   SCFO      LESOF     LESO",
            f"  θ̂ [rad] {scfo['est_theta']:39.5f}{lesof['est_theta']:10.5f}"
            f"{leso['est_theta']:10.5f}",
            f"  ẑ [m]   {scfo['est_Z']:39.5f}{lesof['est_Z']:10.5f}{leso['est_Z']:10.5f}",
            f"  SCFO vs LESO: θ̂ {change_words(leso['est_theta'], scfo['est_theta'])}"
            f" (paper {_signed(PAPER_OBSERVERS['est_theta'])}), ẑ "
            f"{change_words(leso['est_Z'], scfo['est_Z'])} "
            f"(paper {_signed(PAPER_OBSERVERS['est_Z'])})",
            "",
            "Observers, tracking RMSE of the same ESMC (Table 3)  SCFO  LESOF  LESO  paper SCFO",
        ]
        for key, name in (("X", "X"), ("u", "u"), ("theta", "θ"), ("q", "q"), ("Z", "Z"),
                          ("w", "w")):
            metric = f"track_{key}"
            lines.append(f"  {name:5s} {scfo.get(metric, math.nan):10.4f}"
                         f"{lesof.get(metric, math.nan):10.4f}{leso.get(metric, math.nan):10.4f}"
                         f"    {PAPER_OBSERVERS['scfo_rmse'][key]:.4f}")
        lines.append(f"  SCFO vs LESO tracking: θ "
                     f"{change_words(leso['track_theta'], scfo['track_theta'])}, Z "
                     f"{change_words(leso['track_Z'], scfo['track_Z'])}")
    lines.append("Our vehicle parameters are not the paper's: compare orderings and sizes of the "
                 "changes, not absolute values.")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point."""
    restore_ctrl_c()
    parser = argparse.ArgumentParser(prog="stvtol-demo", description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1],
                        help="seeds of every configuration (default: 1)")
    parser.add_argument("--root", type=Path, default=Path("bags"))
    parser.add_argument("--composed", action="store_true",
                        help="all nodes in one process (faster; default: one process per node)")
    parser.add_argument("--executor", choices=("events", "single"), default="events",
                        help="rclpy executor of every node (default: events)")
    parser.add_argument("--jobs", type=int, default=DEFAULT_JOBS,
                        help="graphs running at once, each in a ROS domain of its own "
                             f"(default: {DEFAULT_JOBS}; 1 = one run after another)")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs must be at least 1, got {args.jobs}")
    started = time.monotonic()
    results = run_experiments(
        [EXPERIMENTS[name] for name in ("paper_fawg_hover", "paper_observers")], args.root,
        lambda plan, run_dir, **slot: execute(plan, run_dir, composed=args.composed,
                                              executor_kind=args.executor, **slot),
        args.seeds, jobs=args.jobs)
    reports = {}
    failed = 0
    tally: dict[str, int] = {}
    for name, (runs, report) in results.items():
        failed += sum(not run.outcome.ok for run in runs)
        for run in runs:
            tally[run.outcome.outcome.value] = tally.get(run.outcome.outcome.value, 0) + 1
        reports[name] = report
        if report is not None:
            print(report.summary())
            print(f"report: {args.root / name / 'report' / 'report.md'}")
    print(headline(reports["paper_fawg_hover"], reports["paper_observers"]))
    print(f"\nstvtol-demo finished in {time.monotonic() - started:.0f} s "
          f"({', '.join(f'{n} {word}' for word, n in tally.items()) or 'no runs'})")
    if any(run.outcome.interrupted for runs, _ in results.values() for run in runs):
        return 130
    return 1 if failed or None in reports.values() else 0
