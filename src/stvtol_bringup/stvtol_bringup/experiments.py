"""The built-in experiments (DESIGN.md §10): scenario × configurations × seeds, then a report.

| experiment | scenario | configurations (label: controller/observer) | baseline |
|---|---|---|---|
| paper_observers | paper_observers | SCFO: ssmc/scfo, LESOF: ssmc/lesof, LESO: ssmc/leso | LESO |
| paper_fawg_hover | paper_fawg_hover | SSMC: ssmc/scfo, PID: pid/scfo | PID |
| dryden_hover | dryden_hover | ESMC+SCFO, ESMC+LESOF, ESMC+LESO, PID | PID |
| crosswind | crosswind_fawg, crosswind_dryden | FAWG, Dryden at 0/15/30/45° (SSMC) | FAWG 0° |

A configuration may name its own scenario and override node parameters (the crosswind angle:
``fawg.wall_azimuth_deg`` [deg], ``dryden.mean_wind_from_direction`` [rad]); its ``tags`` go
into the run info (``wind: {model, angle_deg}``), from which the report draws hover error
against wind angle. Such runs go to ``<root>/<scenario>/<slug>_<controller>_<observer>_seed<N>``.

Each configuration runs over the seeds (the scenario's list unless given); the runs share the
seeds, so comparisons are paired. Bags go to ``<root>/<scenario>/<controller>_<observer>_seed<N>``,
the report (Markdown, CSV tables like the paper's Tables 2–4, PNG figures) to
``<root>/<experiment>/report`` by :func:`stvtol_analysis.report.make_report`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from stvtol_bringup.launch import RunOutcome
from stvtol_bringup.scenario import RunPlan, Scenario, load_scenario, plan_run


@dataclass(frozen=True)
class Configuration:
    """One compared configuration of an experiment: label, law, observer, and optionally its
    own scenario, node-parameter overrides and run-info tags."""

    label: str
    controller: str
    observer: str
    scenario: str | None = None
    overrides: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    tags: Mapping[str, Any] = field(default_factory=dict)

    @property
    def slug(self) -> str:
        """The label as a directory-name fragment (``FAWG 15°`` → ``fawg_15deg``)."""
        text = self.label.lower().replace("°", "deg")
        return re.sub(r"[^a-z0-9]+", "_", text).strip("_")


#: Wind angles off the heading of the crosswind experiment [deg] (issue 8).
CROSSWIND_ANGLES_DEG = (0, 15, 30, 45)


def crosswind_configurations(controller: str = "ssmc", observer: str = "scfo",
                             prefix: str = "") -> tuple[Configuration, ...]:
    """FAWG and Dryden at every :data:`CROSSWIND_ANGLES_DEG` (azimuth the wind comes from,
    clockwise from north; the vehicle's belly faces north)."""
    configurations = []
    for angle in CROSSWIND_ANGLES_DEG:
        configurations.append(Configuration(
            f"{prefix}FAWG {angle}°", controller, observer, "crosswind_fawg",
            {"fawg": {"wall_azimuth_deg": float(angle)}},
            {"wind": {"model": "FAWG", "angle_deg": float(angle)}}))
    for angle in CROSSWIND_ANGLES_DEG:
        configurations.append(Configuration(
            f"{prefix}Dryden {angle}°", controller, observer, "crosswind_dryden",
            {"dryden": {"mean_wind_from_direction": math.radians(angle)}},
            {"wind": {"model": "Dryden", "angle_deg": float(angle)}}))
    return tuple(configurations)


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
        Experiment("crosswind", "crosswind_fawg", crosswind_configurations(),
                   baseline="FAWG 0°"),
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
    loaded: dict[str, Scenario] = {}

    def scenario_of(configuration: Configuration) -> Scenario:
        name = configuration.scenario or experiment.scenario
        if name not in loaded:
            scenario = load_scenario(name)
            if duration_s is not None:
                scenario = replace(scenario, duration_s=duration_s)
            loaded[name] = scenario
        scenario = loaded[name]
        if configuration.overrides:
            nodes = {node: dict(values) for node, values in scenario.nodes.items()}
            for node, values in configuration.overrides.items():
                nodes.setdefault(node, {}).update(values)
            scenario = replace(scenario, nodes=nodes)
        return scenario

    plans = []
    for seed in seeds or scenario_of(experiment.configurations[0]).seeds:
        for configuration in experiment.configurations:
            scenario = scenario_of(configuration)
            plan = plan_run(scenario, root, configuration.controller, configuration.observer,
                            seed)
            name = (f"{configuration.slug}_{plan.label}" if configuration.scenario
                    or configuration.overrides else plan.label)
            run_dir = root / scenario.name / name
            plan.output = run_dir / "bag"
            plan.parameters["recorder"]["output"] = str(plan.output)
            plan.display_label = configuration.label
            plan.tags = dict(configuration.tags)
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
