"""Scenarios: a YAML file naming the nodes of a run and their ROS parameters (ROS-free).

    scenario: paper_fawg_hover            # name (bag directories are named after it)
    description: ...
    duration_s: 90.0                      # sim time
    control_rate_hz: 200.0
    controller: ssmc                      # ssmc (ESMC law) | pid   — overridable per run
    observer: scfo                        # scfo | leso | lesof     — overridable per run
    seeds: [1, 2, 3]                      # the seeds an experiment runs (``--seed`` picks one)
    nodes:                                # which nodes run, each with its ros__parameters
      plant: {wind_velocity_topics: ["/wind/fawg/velocity"]}
      fawg: {profile: paper}
      ...

:func:`plan_run` turns a scenario plus the per-run choices into a :class:`RunPlan`: every
node's final parameters (the scenario's, then what the run fixes: seeds, duration, timing
mode, observer kind, controller law, sim time, the recorder's output), ready to be written as
standard ``<node>: ros__parameters:`` files.

The plant's ``model`` (``3dof`` | ``6dof``, docs/design.md §5) is the one switch between the
longitudinal and the full rigid-body flight: the controller's ``model`` is set from it (it adds
the roll/yaw hold and the lateral position loop, docs/design.md §8); a scenario that gives the
controller a different model is refused. The observer stays longitudinal in both.

The wind wall has one source of truth, the ``fawg`` node's ``wall_center_ned`` and
``wall_azimuth_deg``: with a ``fawg`` node in the graph the plant gets ``wind_wall: true`` and
``wind_wall_x_m`` / ``wind_wall_azimuth_deg`` copied from them (crossing the wall plane ends the
run as "hit the wind wall"); without one there is no wall. A scenario may switch the plant's
wall off (``wind_wall: false``) but not place it (those two keys are refused on the plant).
"""

from __future__ import annotations

import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from stvtol_bringup.graph import NODES, plant_reader_counts, reader_counts
from stvtol_common.resources import package_file

CONTROLLERS = {"ssmc": "esmc", "pid": "pid"}
OBSERVERS = ("scfo", "leso", "lesof")
TOP_LEVEL_KEYS = {"scenario", "description", "duration_s", "control_rate_hz", "controller",
                  "observer", "seeds", "nodes"}
#: The plant's start timeout [s]; longer than the runner's gate so the runner reports first.
PLANT_START_TIMEOUT_S = 300.0
#: Wall time [s] the observer and controller wait for a lockstep tick's odometry / command.
LOCKSTEP_WAIT_TIMEOUT_S = 2.0
#: Real time: how long [s] the observer and controller hold a tick for the odometry the mocap
#: schedule expects. A capture reaches them through the mocap emulator and the bridge, after
#: the tick's IMU; waiting well under a tick (5 ms at 200 Hz) lets it count in its own tick
#: instead of the next (docs/design.md §4). A capture that is lost costs the tick that wait.
REALTIME_ODOM_WAIT_S = 0.003
#: Seed offsets so that each random source of a run has its own stream (documented).
SEED_OFFSETS = {"plant": 0, "dryden": 1000, "fawg": 2000, "mocap_emulator": 3000}
PLANT_MODELS = ("3dof", "6dof")
#: Plant parameters the plan copies from the fawg node (a scenario must not set them).
WALL_KEYS = ("wind_wall_x_m", "wind_wall_azimuth_deg")


class ScenarioError(ValueError):
    """A scenario file is malformed; the message names the file and the problem."""


@dataclass(frozen=True)
class Scenario:
    """A validated scenario file."""

    name: str
    description: str
    duration_s: float
    control_rate_hz: float
    controller: str
    observer: str
    seeds: tuple[int, ...]
    nodes: dict[str, dict[str, Any]]
    source: Path


@dataclass
class RunPlan:
    """Everything one run needs: per-node parameters, the output bag, the run info."""

    scenario: Scenario
    controller: str
    observer: str
    seed: int
    realtime: bool
    output: Path
    parameters: dict[str, dict[str, Any]] = field(default_factory=dict)
    display_label: str | None = None  # the report's label (default: controller/observer)
    #: Extra run-info entries describing the configuration (e.g. ``wind: {model, angle_deg}``
    #: of a crosswind experiment), read back by the analysis.
    tags: dict[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        """``<controller>_<observer>_seed<N>``: the bag directory name."""
        return f"{self.controller}_{self.observer}_seed{self.seed}"

    def run_info(self) -> dict[str, Any]:
        """What goes into ``/stvtol/run/info`` (and so into the bag).

        Everything that determines the run, nothing that depends on where it is stored (the
        recorder's output path is left out), so two runs of one plan record identical bags.
        """
        parameters = {name: dict(values) for name, values in self.parameters.items()}
        parameters.get("recorder", {}).pop("output", None)
        return {
            "label": self.display_label or f"{self.controller}/{self.observer}",
            "scenario": self.scenario.name,
            "description": self.scenario.description,
            "controller": self.controller,
            "observer": self.observer,
            "seed": self.seed,
            "mode": "realtime" if self.realtime else "lockstep",
            "duration_s": self.scenario.duration_s,
            "control_rate_hz": self.scenario.control_rate_hz,
            "code_version": code_version(),
            "parameters": parameters,
            **self.tags,
        }

    def write_parameter_files(self, directory: Path) -> dict[str, Path]:
        """One ``<node>.yaml`` per node in ``directory``; returns node → path."""
        directory.mkdir(parents=True, exist_ok=True)
        paths = {}
        for name, parameters in self.parameters.items():
            path = directory / f"{name}.yaml"
            path.write_text(yaml.safe_dump({name: {"ros__parameters": parameters}},
                                           sort_keys=True))
            paths[name] = path
        return paths


def code_version() -> str:
    """``git describe`` of the workspace, or 'unknown' outside a git checkout."""
    try:
        result = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True,
                                text=True, timeout=5, cwd=Path(__file__).resolve().parent)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return result.stdout.strip() or "unknown"


def builtin_scenarios() -> dict[str, Path]:
    """Name → path of the scenarios shipped in ``share/stvtol_bringup/scenarios``."""
    directory = package_file("stvtol_bringup", "scenarios", Path(__file__).resolve().parent.parent)
    return {path.stem: path for path in sorted(directory.glob("*.yaml"))}


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a built-in scenario by name or a scenario file by path, validated."""
    path = Path(name_or_path)
    if not path.is_file():
        known = builtin_scenarios()
        if str(name_or_path) not in known:
            raise ScenarioError(f"no scenario file or built-in scenario '{name_or_path}' "
                                f"(built-in: {', '.join(known) or 'none'})")
        path = known[str(name_or_path)]
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ScenarioError(f"{path}: cannot read scenario: {error}") from error
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: a scenario is a mapping, got {type(data).__name__}")
    unknown = sorted(set(data) - TOP_LEVEL_KEYS)
    if unknown:
        raise ScenarioError(f"{path}: unknown key(s) {unknown}; allowed: {sorted(TOP_LEVEL_KEYS)}")
    nodes = data.get("nodes")
    if not isinstance(nodes, dict) or "plant" not in nodes:
        raise ScenarioError(f"{path}: 'nodes' must be a mapping that includes 'plant'")
    unknown_nodes = sorted(set(nodes) - set(NODES))
    if unknown_nodes:
        raise ScenarioError(f"{path}: unknown node(s) {unknown_nodes}; known: {sorted(NODES)}")
    for node, parameters in nodes.items():
        if parameters is not None and not isinstance(parameters, dict):
            raise ScenarioError(f"{path}: parameters of node '{node}' must be a mapping")
    model = (nodes["plant"] or {}).get("model", "3dof")
    if model not in PLANT_MODELS:
        raise ScenarioError(f"{path}: plant 'model' = {model!r} is not one of "
                            f"{list(PLANT_MODELS)}")
    controller_model = (nodes.get("controller") or {}).get("model", model)
    if controller_model != model:
        raise ScenarioError(f"{path}: controller 'model' = {controller_model!r} differs from "
                            f"the plant's {model!r} (it follows the plant; leave it out)")
    placed = sorted(set(nodes["plant"] or {}) & set(WALL_KEYS))
    if placed:
        raise ScenarioError(f"{path}: plant {placed} follow the fawg node's wall_center_ned and "
                            "wall_azimuth_deg; leave them out")
    if (nodes["plant"] or {}).get("wind_wall") and "fawg" not in nodes:
        raise ScenarioError(f"{path}: plant 'wind_wall' needs a fawg node (the wall is its)")
    controller = data.get("controller", "ssmc")
    observer = data.get("observer", "scfo")
    _check_choice(path, "controller", controller, CONTROLLERS)
    _check_choice(path, "observer", observer, OBSERVERS)
    duration, rate = data.get("duration_s", 10.0), data.get("control_rate_hz", 200.0)
    for key, value in (("duration_s", duration), ("control_rate_hz", rate)):
        if isinstance(value, bool) or not isinstance(value, int | float) or value <= 0:
            raise ScenarioError(f"{path}: '{key}' must be a positive number, got {value!r}")
    seeds = data.get("seeds", [1])
    if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) for s in seeds):
        raise ScenarioError(f"{path}: 'seeds' must be a non-empty list of integers")
    return Scenario(
        name=str(data.get("scenario", path.stem)),
        description=str(data.get("description", "")),
        duration_s=float(duration),
        control_rate_hz=float(rate),
        controller=controller,
        observer=observer,
        seeds=tuple(seeds),
        nodes={node: dict(parameters or {}) for node, parameters in nodes.items()},
        source=path,
    )


def _check_choice(path: Path, key: str, value: Any, allowed: Any) -> None:
    if value not in allowed:
        raise ScenarioError(f"{path}: '{key}' = {value!r} is not one of {sorted(allowed)}")


def fawg_value(parameters: dict[str, Any], name: str) -> Any:
    """The fawg node's parameter ``name``: the scenario's value, else the node's declared
    default (its own ParamSpec table)."""
    if name in parameters:
        return parameters[name]
    from stvtol_wind.fawg_node import SPECS

    return next(spec.default for spec in SPECS if spec.name == name)


def wind_wall_parameters(nodes: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The plant's wind-wall parameters for a graph with these nodes (module docstring)."""
    if "fawg" not in nodes:
        return {"wind_wall": False}
    fawg = nodes["fawg"] or {}
    center = fawg_value(fawg, "wall_center_ned")
    return {"wind_wall": bool((nodes.get("plant") or {}).get("wind_wall", True)),
            "wind_wall_x_m": float(center[0]),
            "wind_wall_azimuth_deg": float(fawg_value(fawg, "wall_azimuth_deg"))}


def plan_run(
    scenario: Scenario,
    output_root: Path,
    controller: str | None = None,
    observer: str | None = None,
    seed: int | None = None,
    realtime: bool = False,
    output: Path | None = None,
) -> RunPlan:
    """Resolve a run of ``scenario``: per-node parameters and the bag path.

    The bag goes to ``output`` or ``<output_root>/<scenario>/<controller>_<observer>_seed<N>``.
    """
    controller = controller or scenario.controller
    observer = observer or scenario.observer
    if controller not in CONTROLLERS:
        raise ScenarioError(f"controller '{controller}' is not one of {sorted(CONTROLLERS)}")
    if observer not in OBSERVERS:
        raise ScenarioError(f"observer '{observer}' is not one of {list(OBSERVERS)}")
    seed = scenario.seeds[0] if seed is None else seed
    plan = RunPlan(scenario, controller, observer, seed, realtime, Path())
    plan.output = output or Path(output_root) / scenario.name / plan.label
    lockstep = not realtime
    for name in NODES:  # registry order = start order
        if name not in scenario.nodes:
            continue
        parameters = dict(scenario.nodes[name])
        if NODES[name].use_sim_time(realtime):
            parameters["use_sim_time"] = True
        if name in SEED_OFFSETS:
            parameters["seed"] = seed + SEED_OFFSETS[name]
        if name == "plant":
            parameters.update(duration_s=scenario.duration_s,
                              control_rate_hz=scenario.control_rate_hz,
                              mode="realtime" if realtime else "lockstep",
                              wait_for_run_info=True,
                              # the runner's own start gate gives up first, with the details
                              start_timeout_s=PLANT_START_TIMEOUT_S,
                              **wind_wall_parameters(scenario.nodes))
        elif name in ("dryden", "fawg", "mocap_emulator", "bridge", "observer", "controller",
                      "setpoint"):
            parameters["lockstep"] = lockstep
        if name in ("observer", "controller", "mocap_emulator"):
            parameters["control_rate_hz"] = scenario.control_rate_hz
        if name in ("observer", "controller") and realtime:
            parameters.setdefault("odom_wait_timeout_s", REALTIME_ODOM_WAIT_S)
        if name in ("observer", "controller") and lockstep:
            # In a lockstep graph every expected input is produced; the node defaults (0.2 s)
            # expire on a loaded 2-core machine and make a run depend on the load. The plant
            # still ends a stalled run (input_timeout_s 5 s) and the runner names a dead node.
            parameters.setdefault("odom_wait_timeout_s", LOCKSTEP_WAIT_TIMEOUT_S)
            if name == "observer":
                parameters.setdefault("command_wait_timeout_s", LOCKSTEP_WAIT_TIMEOUT_S)
        if name in ("observer", "controller", "bridge") and "mocap_emulator" in scenario.nodes:
            # Consumers of /stvtol/odom must know when a mocap sample belongs to a tick.
            mocap = scenario.nodes["mocap_emulator"]
            divisor, latency = int(mocap.get("rate_divisor", 1)), int(mocap.get("latency_ticks", 1))
            if name == "bridge":
                parameters["expected_rate_hz"] = scenario.control_rate_hz / divisor
            else:
                parameters["odom_divisor"] = divisor
                parameters["odom_latency_ticks"] = latency
        if name == "observer":
            parameters["kind"] = observer
        if name == "controller":
            parameters["law"] = CONTROLLERS[controller]
            parameters["model"] = scenario.nodes["plant"].get("model", "3dof")
            # With a setpoint node in the graph, each tick uses its own target (determinism).
            parameters["wait_for_setpoint"] = lockstep and "setpoint" in scenario.nodes
        if name == "recorder":
            parameters["output"] = str(plan.output)
        plan.parameters[name] = parameters
    plan.parameters["plant"]["wait_for_subscribers"] = [
        f"{topic}:{count}" for topic, count in plant_reader_counts(plan.parameters).items()]
    readers = [f"{topic}:{count}" for topic, count in reader_counts(plan.parameters).items()]
    for parameters in plan.parameters.values():
        parameters["expected_readers"] = readers
    return plan
