"""Shared helpers of the graph integration tests: plan, run and read back a scenario."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import replace
from pathlib import Path

from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

from stvtol_bringup.launch import RunOutcome
from stvtol_bringup.scenario import RunPlan, load_scenario, plan_run
from stvtol_bringup.sim_cli import execute

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def make_plan(scenario: str, run_dir: Path, duration_s: float, seed: int = 1,
              controller: str | None = None, observer: str | None = None,
              node_overrides: dict[str, dict] | None = None) -> RunPlan:
    """A plan of a built-in scenario with a shorter duration and extra node parameters."""
    loaded = load_scenario(scenario)
    nodes = {name: dict(params) for name, params in loaded.nodes.items()}
    for name, params in (node_overrides or {}).items():
        nodes.setdefault(name, {}).update(params)
    loaded = replace(loaded, duration_s=duration_s, nodes=nodes)
    plan = plan_run(loaded, run_dir.parent, controller, observer, seed,
                    output=run_dir / "bag")
    plan.parameters["recorder"]["output"] = str(plan.output)
    return plan


def run(plan: RunPlan, run_dir: Path, composed: bool = True, **kwargs: object) -> RunOutcome:
    """Execute a plan without the progress bar."""
    return execute(plan, run_dir, composed=composed, show_progress=False, **kwargs)


def payloads(bag: Path, canonical: bool = False) -> dict[str, list[bytes]]:
    """Every message payload of the bag's MCAP file, per topic, in log order.

    ``canonical``: decode and re-encode each CDR payload (rosbags), which drops the trailing
    alignment bytes that Fast DDS appends — or not — depending on the transport (a message that
    crossed processes can carry up to 3 more zero bytes than the same message delivered inside
    one process, with the encapsulation options left at 0).
    """
    (mcap_file,) = sorted(bag.glob("*.mcap"))
    by_topic: dict[str, list[bytes]] = defaultdict(list)
    with mcap_file.open("rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages(log_time_order=True):
            data = message.data
            if canonical:
                data = bytes(TYPESTORE.serialize_cdr(
                    TYPESTORE.deserialize_cdr(data, schema.name), schema.name))
            by_topic[channel.topic].append(data)
    return dict(by_topic)
