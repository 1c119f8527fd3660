"""The built-in experiments (docs/design.md §10): scenario × configurations × seeds, then a report.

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

:func:`run_experiments` can run several graphs at once (``jobs``), each in a ROS domain of its
own: lockstep results do not depend on the machine's load, and one process graph leaves part of
the 2 cores idle while its messages travel the tick chain (docs/performance.md).
"""

from __future__ import annotations

import math
import queue
import re
import threading
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from tqdm import tqdm

from stvtol_bringup.launch import RunOutcome
from stvtol_bringup.scenario import RunPlan, Scenario, load_scenario, plan_run
from stvtol_common.domain import reserve_domain_id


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


#: Runs one planned graph: ``execute(plan, run_dir, **slot)`` → its outcome. ``slot`` is empty
#: when runs go one after another; when several go at once it holds the run's ``domain_id`` (a
#: ROS domain of its own), ``progress_position`` (the row of its progress bar) and ``stop`` (set
#: on Ctrl-C), which the callable hands on to :func:`stvtol_bringup.sim_cli.execute`.
Execute = Callable[..., RunOutcome]


@dataclass(frozen=True)
class PlannedRun:
    """One run to execute: which experiment and configuration it belongs to, and where."""

    experiment: str
    configuration: Configuration
    plan: RunPlan
    run_dir: Path


def _label(item: PlannedRun) -> str:
    return f"[{item.experiment}] {item.configuration.label} seed {item.plan.seed}"


def _announce(item: PlannedRun) -> None:
    tqdm.write(_label(item))


def _finished(item: PlannedRun, outcome: RunOutcome) -> ExperimentRun:
    status = "done" if outcome.ok else outcome.outcome.value.upper()
    tqdm.write(f"    {_label(item)} {status}: {outcome.reason} (wall {outcome.wall_time_s:.1f} s, "
               f"RTF {outcome.real_time_factor:.2f})")
    return ExperimentRun(item.configuration, item.plan, item.run_dir, outcome)


def run_plans(items: Sequence[PlannedRun], execute: Execute, jobs: int = 1) -> list[ExperimentRun]:
    """Execute every planned run, ``jobs`` at a time; the finished runs in ``items`` order.

    Lockstep runs do not depend on the machine's load, so running several at once changes
    their wall time, not their bags. Each concurrent run gets a ROS domain reserved for it
    (:func:`stvtol_common.domain.reserve_domain_id`) whatever ``ROS_DOMAIN_ID`` says, so the
    graphs never see each other. A failed run does not stop the others; Ctrl-C (a run ending
    with status 130) starts no further runs.
    """
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    if jobs == 1:
        runs = []
        for item in items:
            _announce(item)
            runs.append(_finished(item, execute(item.plan, item.run_dir)))
            if runs[-1].outcome.interrupted:  # Ctrl-C ends the whole batch, not just this run
                break
        return runs
    reservations = [reserve_domain_id() for _ in range(min(jobs, len(items)))]
    free_slots: queue.SimpleQueue[int] = queue.SimpleQueue()
    for slot in range(len(reservations)):
        free_slots.put(slot)
    stop = threading.Event()

    def work(item: PlannedRun) -> ExperimentRun | None:
        if stop.is_set():
            return None
        slot = free_slots.get()
        try:
            _announce(item)
            outcome = execute(item.plan, item.run_dir, domain_id=reservations[slot].domain_id,
                              progress_position=slot, stop=stop)
        finally:
            free_slots.put(slot)
        if outcome.interrupted:
            stop.set()
        return _finished(item, outcome)

    try:
        with ThreadPoolExecutor(max_workers=len(reservations)) as pool:
            futures = [pool.submit(work, item) for item in items]
            try:
                done = [future.result() for future in futures]
            except KeyboardInterrupt:
                stop.set()  # the running runs stop their nodes and close their bags
                done = [future.result() for future in futures]
    finally:
        for reservation in reservations:
            reservation.release()
    return [run for run in done if run is not None]


def report_experiment(experiment: Experiment, runs: Sequence[ExperimentRun], root: Path,
                      figures: bool = True) -> object | None:
    """The :class:`stvtol_analysis.report.Report` of the experiment (written to
    ``<root>/<experiment>/report``), every run in its outcome tally in words (completed,
    diverged, hit the wind wall, failed, with the reasons).

    Its metrics are over the completed runs, like a campaign's statistics. A configuration
    with no completed run is represented by its runs that the flight ended early (diverged or
    hit the wind wall) instead — each flagged, its metrics over the recorded part — so that an
    experiment whose runs hit the wind wall still reports what they did until then. None when
    the baseline has neither."""
    from stvtol_analysis.report import RunInput, RunOutcomeEntry, make_report

    analysed = [run for run in runs if run.outcome.ok]
    complete = {run.configuration.label for run in analysed}
    analysed += [run for run in runs if run.configuration.label not in complete
                 and run.outcome.outcome.ended_by_vehicle
                 and (run.bag / "metadata.yaml").is_file()]
    if experiment.baseline not in {run.configuration.label for run in analysed}:
        return None
    inputs = [RunInput(run.bag, run.configuration.label, run.outcome.outcome.value,
                       "" if run.outcome.ok else run.outcome.reason) for run in analysed]
    others = [RunOutcomeEntry(run.configuration.label, run.plan.seed, run.outcome.outcome.value,
                              run.outcome.reason, run.bag)
              for run in runs if not any(run is kept for kept in analysed)]
    return make_report(inputs, root / experiment.name / "report", experiment.baseline,
                       experiment.t_start_s, figures=figures, outcomes=others)


def run_experiments(
    experiments: Sequence[Experiment],
    root: Path,
    execute: Execute,
    seeds: Sequence[int] | None = None,
    duration_s: float | None = None,
    report: bool = True,
    figures: bool = True,
    jobs: int = 1,
) -> dict[str, tuple[list[ExperimentRun], object | None]]:
    """Run every configuration × seed of every experiment (``jobs`` at a time, longest plans
    first when concurrent) and report each experiment; {name: (runs, report)}.

    A report is None when ``report`` is False, the batch was interrupted, or the experiment's
    baseline has no completed run. A failed run is left out of its report and named in its
    outcome.
    """
    items = [PlannedRun(experiment.name, configuration, plan, run_dir)
             for experiment in experiments
             for configuration, plan, run_dir in plan_experiment(experiment, root, seeds,
                                                                 duration_s)]
    if jobs > 1:  # longest first: the last runs to start are the short ones
        items.sort(key=lambda item: -item.plan.scenario.duration_s)
    runs = run_plans(items, execute, jobs)
    interrupted = any(run.outcome.interrupted for run in runs)
    experiment_of = {item.run_dir: item.experiment for item in items}
    results = {}
    for experiment in experiments:
        own = [run for run in runs if experiment_of[run.run_dir] == experiment.name]
        made = None
        if report and not interrupted:
            made = report_experiment(experiment, own, root, figures)
        results[experiment.name] = (own, made)
    return results

