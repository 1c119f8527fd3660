"""Campaign files: scenario × controller × observer × parameter grid × seeds (validated).

    campaign: fawg_robustness            # name (results/<name> by default)
    description: ...
    scenarios: [paper_fawg_hover]        # built-in names or scenario file paths
    duration_s: 90                       # optional: override the scenarios' duration [s]
    controllers: [ssmc, pid]
    observers: [scfo]
    grid:                                # cartesian product; every key of planning.PARAMETERS
      omega_o: [15, 20, 25]              #   (plus the aliases K, epsilon, lesof_delta)
      mass_mismatch_pct: [-10, 0, 10]
    seeds: {start: 1, count: 100}        # or a list [1, 2, 3]
    shard_size: 50                       # runs vectorised together in one task
    metrics: {t_start_s: 0.0, window_s: 1.0}
    report: {metrics: [hover_total, hover_rmse, hover_max]}
    replay: {runs: 2, duration_s: 4.0}   # optional graph replay of sampled runs

Every problem is reported as ``<file>: '<key>': <problem>`` by :class:`CampaignError`.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from stvtol_bringup.scenario import CONTROLLERS, OBSERVERS, ScenarioError, load_scenario
from stvtol_campaign.metrics import METRICS
from stvtol_campaign.planning import ALIASES, INTEGER_PARAMETERS, PARAMETERS

TOP_LEVEL_KEYS = {"campaign", "description", "scenarios", "scenario", "duration_s",
                  "controllers", "observers", "grid", "seeds", "shard_size", "metrics",
                  "report", "replay"}
DEFAULT_REPORT_METRICS = ("hover_total", "hover_rmse", "hover_max", "track_theta", "track_Z",
                          "est_theta", "est_d_q", "est_d_w")
MAX_RUNS = 1_000_000


class CampaignError(ValueError):
    """A campaign file is invalid; the message names the file, the key and the problem."""


@dataclass(frozen=True)
class Configuration:
    """One cell of the campaign: scenario, controller, observer and grid values."""

    scenario: str
    controller: str
    observer: str
    point: tuple[tuple[str, float], ...]

    @property
    def values(self) -> dict[str, float]:
        """The grid values as a dict."""
        return dict(self.point)

    def label(self) -> str:
        """Short human label, e.g. ``ssmc/scfo omega_o=20``."""
        extra = " ".join(f"{k}={v:g}" for k, v in self.point)
        return f"{self.controller}/{self.observer}" + (f" {extra}" if extra else "")


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign file."""

    name: str
    description: str
    source: Path
    scenarios: tuple[str, ...]
    duration_s: float | None
    controllers: tuple[str, ...]
    observers: tuple[str, ...]
    grid: dict[str, tuple[float, ...]]
    seeds: tuple[int, ...]
    shard_size: int
    t_start_s: float
    window_s: float
    report_metrics: tuple[str, ...]
    replay_runs: int
    replay_duration_s: float
    raw: dict[str, Any] = field(default_factory=dict)

    def configurations(self) -> list[Configuration]:
        """Every cell, in file order (scenario, controller, observer, then the grid)."""
        keys = list(self.grid)
        cells = []
        for scenario, controller, observer in itertools.product(
                self.scenarios, self.controllers, self.observers):
            for values in itertools.product(*(self.grid[k] for k in keys)):
                cells.append(Configuration(scenario, controller, observer,
                                           tuple(zip(keys, values, strict=True))))
        return cells

    @property
    def run_count(self) -> int:
        """Number of runs (cells × seeds)."""
        return len(self.configurations()) * len(self.seeds)


def _fail(path: Path, key: str, problem: str) -> CampaignError:
    return CampaignError(f"{path}: '{key}': {problem}")


def _string_list(path: Path, data: dict, key: str, allowed: Any | None,
                 default: tuple[str, ...] | None = None) -> tuple[str, ...]:
    value = data.get(key, list(default) if default is not None else None)
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise _fail(path, key, f"must be a non-empty list of names, got {value!r}")
    if allowed is not None:
        bad = [v for v in value if v not in allowed]
        if bad:
            raise _fail(path, key, f"{bad} not among {sorted(allowed)}")
    if len(set(value)) != len(value):
        raise _fail(path, key, f"repeats a value: {value}")
    return tuple(value)


def _number(path: Path, key: str, value: Any, positive: bool = False,
            minimum: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _fail(path, key, f"must be a number, got {value!r}")
    if positive and not value > 0:
        raise _fail(path, key, f"must be > 0, got {value!r}")
    if minimum is not None and value < minimum:
        raise _fail(path, key, f"must be ≥ {minimum}, got {value!r}")
    return float(value)


def _seeds(path: Path, value: Any) -> tuple[int, ...]:
    if isinstance(value, dict):
        unknown = sorted(set(value) - {"start", "count"})
        if unknown or "count" not in value:
            raise _fail(path, "seeds", "a mapping needs 'count' (and optional 'start'), got "
                        f"{value!r}")
        start, count = value.get("start", 1), value["count"]
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in (start, count)) \
                or count < 1 or start < 0:
            raise _fail(path, "seeds", f"start ≥ 0 and count ≥ 1 must be integers, got {value!r}")
        return tuple(range(start, start + count))
    if not isinstance(value, list) or not value or not all(
            isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in value):
        raise _fail(path, "seeds", f"must be a list of integers ≥ 0 or {{start, count}}, got "
                    f"{value!r}")
    if len(set(value)) != len(value):
        raise _fail(path, "seeds", f"repeats a seed: {value}")
    return tuple(value)


def _grid(path: Path, value: Any) -> dict[str, tuple[float, ...]]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise _fail(path, "grid", f"must be a mapping parameter → list of values, got {value!r}")
    known = set(PARAMETERS) | set(ALIASES)
    grid: dict[str, tuple[float, ...]] = {}
    for key, values in value.items():
        where = f"grid.{key}"
        if key not in known:
            raise _fail(path, where, f"unknown parameter; known: {sorted(known)}")
        if not isinstance(values, list):
            values = [values]
        if not values:
            raise _fail(path, where, "needs at least one value")
        numbers = tuple(_number(path, where, v) for v in values)
        targets = ALIASES.get(key, (key,))
        if any(t in INTEGER_PARAMETERS for t in targets) and any(
                n != int(n) or n < 0 for n in numbers):
            raise _fail(path, where, f"values must be integers ≥ 0, got {list(values)}")
        if "mocap_rate_divisor" in targets and any(n < 1 for n in numbers):
            raise _fail(path, where, "the rate divisor must be ≥ 1")
        if key.endswith("_pct") and any(n <= -100 for n in numbers):
            raise _fail(path, where, "a mismatch must be > −100 %")
        if len(set(numbers)) != len(numbers):
            raise _fail(path, where, f"repeats a value: {list(values)}")
        grid[key] = numbers
    expanded = [t for key in grid for t in ALIASES.get(key, (key,))]
    twice = sorted({t for t in expanded if expanded.count(t) > 1})
    if twice:
        raise _fail(path, "grid", f"{twice} set twice (directly and through an alias)")
    return grid


def load_campaign(path: str | Path) -> CampaignSpec:
    """Read and validate a campaign file."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as error:
        raise CampaignError(f"{path}: cannot read: {error.strerror or error}") from error
    except yaml.YAMLError as error:
        raise CampaignError(f"{path}: not valid YAML: {error}") from error
    if not isinstance(data, dict):
        raise CampaignError(f"{path}: a campaign is a mapping, got {type(data).__name__}")
    unknown = sorted(set(data) - TOP_LEVEL_KEYS)
    if unknown:
        raise _fail(path, unknown[0], f"unknown key; allowed: {sorted(TOP_LEVEL_KEYS)}")
    if "scenario" in data and "scenarios" in data:
        raise _fail(path, "scenario", "give 'scenario' or 'scenarios', not both")
    scenario_key = "scenario" if "scenario" in data else "scenarios"
    scenarios = _string_list(path, data, scenario_key, None)
    for name in scenarios:
        candidate = Path(name)
        if not candidate.is_absolute() and (path.parent / candidate).is_file():
            name = str(path.parent / candidate)
        try:
            load_scenario(name)
        except ScenarioError as error:
            raise _fail(path, scenario_key, str(error)) from error
    scenarios = tuple(str(path.parent / s) if (path.parent / s).is_file()
                      and not Path(s).is_absolute() else s for s in scenarios)
    duration = data.get("duration_s")
    if duration is not None:
        duration = _number(path, "duration_s", duration, positive=True)
    controllers = _string_list(path, data, "controllers", CONTROLLERS, ("ssmc",))
    observers = _string_list(path, data, "observers", OBSERVERS, ("scfo",))
    grid = _grid(path, data.get("grid"))
    seeds = _seeds(path, data.get("seeds", [1]))
    shard_size = data.get("shard_size", 50)
    if isinstance(shard_size, bool) or not isinstance(shard_size, int) or shard_size < 1:
        raise _fail(path, "shard_size", f"must be an integer ≥ 1, got {shard_size!r}")
    metrics = data.get("metrics") or {}
    if not isinstance(metrics, dict) or set(metrics) - {"t_start_s", "window_s"}:
        raise _fail(path, "metrics", f"allowed keys: t_start_s, window_s; got {metrics!r}")
    t_start = _number(path, "metrics.t_start_s", metrics.get("t_start_s", 0.0), minimum=0.0)
    window = _number(path, "metrics.window_s", metrics.get("window_s", 1.0), positive=True)
    report = data.get("report") or {}
    if not isinstance(report, dict) or set(report) - {"metrics"}:
        raise _fail(path, "report", f"allowed key: metrics; got {report!r}")
    report_metrics = tuple(report.get("metrics", DEFAULT_REPORT_METRICS))
    bad = [m for m in report_metrics if m not in METRICS]
    if bad:
        raise _fail(path, "report.metrics", f"{bad} not among {list(METRICS)}")
    replay = data.get("replay") or {}
    if not isinstance(replay, dict) or set(replay) - {"runs", "duration_s"}:
        raise _fail(path, "replay", f"allowed keys: runs, duration_s; got {replay!r}")
    runs = replay.get("runs", 0)
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 0:
        raise _fail(path, "replay.runs", f"must be an integer ≥ 0, got {runs!r}")
    replay_duration = _number(path, "replay.duration_s", replay.get("duration_s", 4.0),
                              positive=True)
    name = data.get("campaign", path.stem)
    if not isinstance(name, str) or not name or "/" in name:
        raise _fail(path, "campaign", f"must be a name without '/', got {name!r}")
    spec = CampaignSpec(
        name=name, description=str(data.get("description", "")), source=path,
        scenarios=scenarios, duration_s=duration, controllers=controllers, observers=observers,
        grid=grid, seeds=seeds, shard_size=shard_size, t_start_s=t_start, window_s=window,
        report_metrics=report_metrics, replay_runs=runs, replay_duration_s=replay_duration,
        raw=data)
    if spec.run_count > MAX_RUNS:
        raise _fail(path, "grid", f"{spec.run_count} runs exceed the limit of {MAX_RUNS}")
    return spec
