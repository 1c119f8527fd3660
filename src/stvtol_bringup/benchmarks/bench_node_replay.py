#!/usr/bin/env python3
"""The Python a node spends per tick: a recorded run replayed into its callbacks (not a test).

A planned lockstep run (``paper_fawg_hover`` by default, ``--seconds`` of sim time) is recorded
once with the composed graph. Then each per-tick node (setpoint, fawg, mocap emulator, bridge,
observer, controller; docs/design.md §3, §4) is built in a fresh process, exactly as ``ros2 run``
builds it from that run's parameter file, and every recorded message on a topic it subscribes
to is handed to its subscription callback directly, in the recorder's receive order: the raw
CDR bytes for the types the nodes decode themselves (:mod:`stvtol_common.wire`), rclpy messages
for the others. The node decodes, computes and publishes as in the graph — to DDS writers with
no reader, so nothing is delivered — and the main thread's CPU over the replay, divided by the
ticks, is what the node's own Python costs per tick: message conversion, numerics, bookkeeping,
encoding and the publish call, without DDS delivery and the executor (``bench_plumbing.py``
measures those). The plant (the lockstep master, started by the graph's start gate) and the
recorder are left out; the plant's step has its own micro-benchmarks.

Prints, per node, the messages fed per tick and the CPU [µs] per tick (best of ``--repeats``).
The machine's own speed moves (docs/performance.md): compare figures of one run with each other.

    .venv/bin/python src/stvtol_bringup/benchmarks/bench_node_replay.py [--seconds S]
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

#: The replayed nodes, in tick-chain order.
REPLAYED = ("setpoint", "fawg", "mocap_emulator", "bridge", "observer", "controller")


def record(scenario_name: str, seconds: float, run_dir: Path) -> None:
    """Record ``seconds`` of the scenario with the composed graph into ``run_dir``."""
    from stvtol_bringup.scenario import load_scenario, plan_run
    from stvtol_bringup.sim_cli import execute

    scenario = replace(load_scenario(scenario_name), duration_s=seconds)
    plan = plan_run(scenario, run_dir, output=run_dir / "bag")
    plan.parameters["recorder"]["output"] = str(plan.output)
    outcome = execute(plan, run_dir, composed=True, executor_kind="events", show_progress=False)
    if not outcome.ok:
        raise SystemExit(f"recording failed: {outcome.reason}")


def replay(name: str, run_dir: Path) -> dict[str, float]:
    """Build node ``name`` from the run's parameter file, feed it the bag; CPU per tick."""
    import rclpy
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message

    from stvtol_bringup.graph import NODES

    rclpy.init(args=["--ros-args", "--params-file", str(run_dir / "params" / f"{name}.yaml")])
    module_name, class_name = NODES[name].node_class.split(":")
    node = getattr(importlib.import_module(module_name), class_name)()
    node.expected_readers = dict  # no reader will come: the first publish need not wait
    subscriptions = {s.topic_name: s for s in node.subscriptions}
    calls = []
    ticks = 0
    (bag,) = (run_dir / "bag").glob("*.mcap")
    with bag.open("rb") as stream:
        for _, channel, message in make_reader(stream).iter_messages(log_time_order=True):
            ticks += channel.topic == "/clock"
            subscription = subscriptions.get(channel.topic)
            if subscription is not None:
                payload = (message.data if subscription.raw
                           else deserialize_message(message.data, subscription.msg_type))
                calls.append((subscription.callback, payload))
    started = time.thread_time()
    for callback, payload in calls:
        callback(payload)
    cpu = time.thread_time() - started
    node.destroy_node()
    rclpy.shutdown()
    return {"messages_per_tick": len(calls) / ticks, "cpu_us_per_tick": cpu / ticks * 1e6}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper_fawg_hover")
    parser.add_argument("--seconds", type=float, default=5.0, help="sim time recorded [s]")
    parser.add_argument("--repeats", type=int, default=2, help="replays per node (best kept)")
    parser.add_argument("--replay", nargs=2, metavar=("NODE", "RUN_DIR"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if args.replay:
        print(json.dumps(replay(args.replay[0], Path(args.replay[1]))))
        return 0
    from stvtol_common.domain import reserve_domain_id

    reservation = reserve_domain_id()
    environment = dict(os.environ, ROS_DOMAIN_ID=str(reservation.domain_id))
    os.environ["ROS_DOMAIN_ID"] = environment["ROS_DOMAIN_ID"]
    run_dir = Path(tempfile.mkdtemp(prefix="stvtol-bench-replay-"))
    try:
        record(args.scenario, args.seconds, run_dir)
        print(f"{args.scenario}, {args.seconds:g} s recorded ({args.seconds * 200:.0f} ticks at "
              "200 Hz); node Python per tick, replayed into the callbacks (no DDS delivery):")
        total = 0.0
        for name in REPLAYED:
            best = None
            for _ in range(args.repeats):
                output = subprocess.run(
                    [sys.executable, __file__, "--replay", name, str(run_dir)], env=environment,
                    capture_output=True, text=True, check=True)
                figures = json.loads(output.stdout.strip().splitlines()[-1])
                if best is None or figures["cpu_us_per_tick"] < best["cpu_us_per_tick"]:
                    best = figures
            total += best["cpu_us_per_tick"]
            print(f"  {name:15s} {best['messages_per_tick']:4.1f} messages/tick  "
                  f"{best['cpu_us_per_tick']:7.0f} µs CPU per tick")
        print(f"  {'sum':15s} {'':18s} {total:7.0f} µs CPU per tick")
    finally:
        reservation.release()
        shutil.rmtree(run_dir, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
