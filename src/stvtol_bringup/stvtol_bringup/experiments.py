"""The built-in experiments (DESIGN.md §10): scenario × configurations × seeds, then a report.

| experiment | scenario | configurations (label: controller/observer) | baseline |
|---|---|---|---|
| paper_observers | paper_observers | SCFO: ssmc/scfo, LESOF: ssmc/lesof, LESO: ssmc/leso | LESO |
| paper_fawg_hover | paper_fawg_hover | SSMC: ssmc/scfo, PID: pid/scfo | PID |
| dryden_hover | dryden_hover | ESMC+SCFO, ESMC+LESOF, ESMC+LESO, PID | PID |

Each configuration runs over the seeds (the scenario's list unless given); the runs share the
seeds, so comparisons are paired. Bags go to ``<root>/<scenario>/<controller>_<observer>_seed<N>``,
the report (Markdown, CSV tables like the paper's Tables 2–4, PNG figures) to
``<root>/<experiment>/report`` by :func:`stvtol_analysis.report.make_report`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from stvtol_bringup.launch import RunOutcome
from stvtol_bringup.scenario import RunPlan, load_scenario, plan_run


@dataclass(frozen=True)
class Configuration:
    """One compared configuration of an experiment."""

    label: str
    controller: str
    observer: str


@dataclass(frozen=True)
class Experiment:
    """A scenario, the configurations compared on it, and how the report reads it."""

    name: str
    scenario: str
    configurations: tuple[Configuration, ...]
    baseline: str
    t_start_s: float = 0.0  # ignore the start-up transient in the metrics


EXPERIMENTS: dict[str, Experiment] = {
    e.name: e
    for e in (
        Experiment("paper_observers", "paper_observers",
                   (Configuration("SCFO", "ssmc", "scfo"), Configuration("LESOF", "ssmc", "lesof"),
                    Configuration("LESO", "ssmc", "leso")), baseline="LESO", t_start_s=1.0),
        Experiment("paper_fawg_hover", "paper_fawg_hover",
                   (Configuration("SSMC", "ssmc", "scfo"), Configuration("PID", "pid", "scfo")),
                   baseline="PID"),
        Experiment("dryden_hover", "dryden_hover",
                   (Configuration("ESMC+SCFO", "ssmc", "scfo"),
                    Configuration("ESMC+LESOF", "ssmc", "lesof"),
                    Configuration("ESMC+LESO", "ssmc", "leso"),
                    Configuration("PID", "pid", "scfo")), baseline="PID", t_start_s=1.0),
    )
}


@dataclass
class ExperimentRun:
    """One finished run of an experiment."""

    configuration: Configuration
    plan: RunPlan
    run_dir: Path
    outcome: RunOutcome

    @property
    def bag(self) -> Path:
        """The run's rosbag2 directory."""
        return self.run_dir / "bag"


def plan_experiment(
    experiment: Experiment, root: Path, seeds: Sequence[int] | None = None,
    duration_s: float | None = None,
) -> list[tuple[Configuration, RunPlan, Path]]:
    """Every (configuration, plan, run directory) of the experiment, seed-major order."""
    scenario = load_scenario(experiment.scenario)
    if duration_s is not None:
        scenario = replace(scenario, duration_s=duration_s)
    plans = []
    for seed in seeds or scenario.seeds:
        for configuration in experiment.configurations:
            plan = plan_run(scenario, root, configuration.controller, configuration.observer,
                            seed)
            run_dir = root / scenario.name / plan.label
            plan.output = run_dir / "bag"
            plan.parameters["recorder"]["output"] = str(plan.output)
            plan.display_label = configuration.label
            plans.append((configuration, plan, run_dir))
    return plans


def run_experiment(
    experiment: Experiment,
    root: Path,
    execute: Callable[[RunPlan, Path], RunOutcome],
    seeds: Sequence[int] | None = None,
    duration_s: float | None = None,
    report: bool = True,
    figures: bool = True,
) -> tuple[list[ExperimentRun], object | None]:
    """Run every configuration × seed with ``execute`` and (if all completed) report.

    Returns the runs and the :class:`stvtol_analysis.report.Report` (None when a run failed or
    ``report`` is False). A failed run does not stop the others; it is left out of the report
    and named in the outcome.
    """
    runs = []
    for configuration, plan, run_dir in plan_experiment(experiment, root, seeds, duration_s):
        print(f"[{experiment.name}] {configuration.label} seed {plan.seed}", flush=True)
        outcome = execute(plan, run_dir)
        status = "done" if outcome.ok else "FAILED"
        print(f"    {status}: {outcome.reason} (wall {outcome.wall_time_s:.1f} s, "
              f"RTF {outcome.real_time_factor:.2f})", flush=True)
        runs.append(ExperimentRun(configuration, plan, run_dir, outcome))
        if outcome.status == 130:  # Ctrl-C ends the whole experiment, not just this run
            return runs, None
    if not report:
        return runs, None
    from stvtol_analysis.report import RunInput, make_report

    inputs = [RunInput(run.bag, run.configuration.label) for run in runs if run.outcome.ok]
    labels = {run.configuration.label for run in runs if run.outcome.ok}
    if not inputs or experiment.baseline not in labels:
        return runs, None
    result = make_report(inputs, root / experiment.name / "report", experiment.baseline,
                         experiment.t_start_s, figures=figures)
    return runs, result
