"""Shared helpers of the graph integration tests: plan, run and read back a scenario."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import replace
from pathlib import Path

from mcap.reader import make_reader

from stvtol_bringup.launch import RunOutcome
from stvtol_bringup.scenario import RunPlan, load_scenario, plan_run
from stvtol_bringup.sim_cli import execute

#: Topics whose payloads carry wall-clock health figures (rates, latencies measured on the wall
#: clock), so they legitimately differ between two runs of the same seed.
WALL_CLOCK_TOPICS = frozenset()


def make_plan(scenario: str, run_dir: Path, duration_s: float, seed: int = 1,
              controller: str | None = None, observer: str | None = None,
              **node_overrides: dict) -> RunPlan:
    """A plan of a built-in scenario with a shorter duration and extra node parameters."""
    loaded = load_scenario(scenario)
    nodes = {name: dict(params) for name, params in loaded.nodes.items()}
    for name, params in node_overrides.items():
        nodes.setdefault(name, {}).update(params)
    loaded = replace(loaded, duration_s=duration_s, nodes=nodes)
    plan = plan_run(loaded, run_dir.parent, controller, observer, seed,
                    output=run_dir / "bag")
    plan.parameters["recorder"]["output"] = str(plan.output)
    return plan


def run(plan: RunPlan, run_dir: Path, composed: bool = True, **kwargs: object) -> RunOutcome:
    """Execute a plan without the progress bar."""
    return execute(plan, run_dir, composed=composed, show_progress=False, **kwargs)


def payloads(bag: Path) -> dict[str, list[bytes]]:
    """Every message payload of the bag's MCAP file, per topic, in log order."""
    (mcap_file,) = sorted(bag.glob("*.mcap"))
    by_topic: dict[str, list[bytes]] = defaultdict(list)
    with mcap_file.open("rb") as stream:
        for _schema, channel, message in make_reader(stream).iter_messages(log_time_order=True):
            by_topic[channel.topic].append(message.data)
    return dict(by_topic)
