#!/usr/bin/env python3
"""What the tick chain's messaging alone costs: the planned graph with relay nodes (not a test).

Each node of a planned lockstep run (``paper_fawg_hover`` by default) is replaced by a *relay*
process: a plain rclpy node on the EventsExecutor with exactly the real node's subscriptions
(:func:`stvtol_bringup.graph.expected_subscriptions`, the same reliable lockstep QoS) that, once
it holds tick k on each of its trigger topics, publishes its per-tick outputs as pre-serialized
CDR of the real message types (docs/design.md §3, §4). No decoding, no numerics, no message
building: what is left is DDS, the executor and one Python callback per delivery — the floor
under the real graph's per-tick cost. The real graph then runs the same plan twice
(``--seconds`` and twice that, one process per node, EventsExecutor); the difference of the two
gives its per-tick CPU and wall time without start-up and shutdown.

Prints per-tick CPU [ms] (all processes) and the real-time factor of both, and the messaging
floor's share of the real graph's cost. The machine's own speed moves (docs/performance.md): the
figures of one run are comparable with each other, not across runs.

    .venv/bin/python src/stvtol_bringup/benchmarks/bench_plumbing.py [--seconds S] [--scenario N]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from stvtol_bringup.contract import CONTRACT_TYPES
from stvtol_bringup.graph import (
    COMMAND,
    FLIGHT_STACK_PROCESS,
    GROUND_TRUTH,
    IMU,
    expected_subscriptions,
    flight_stack_members,
    processes,
    reader_counts,
)
from stvtol_bringup.ros_types import import_message_type
from stvtol_common.domain import reserve_domain_id
from stvtol_common.wire import TYPESTORE, encode

#: Per-tick outputs of every node in lockstep (docs/design.md §3; the 10 Hz fan command and the
#: status arrays are left out: they are not per tick). The dryden node's depend on its mode
#: (:func:`_outputs`).
OUTPUTS: dict[str, tuple[str, ...]] = {
    "plant": ("/clock", GROUND_TRUTH, IMU, "/stvtol/ground_truth/disturbance"),
    "fawg": ("/wind/fawg/velocity",),
    "mocap_emulator": ("/mocap/stvtol/pose",),
    "bridge": ("/stvtol/odom",),
    "observer": ("/stvtol/observer/state", "/stvtol/observer/disturbance"),
    "controller": (COMMAND, "/stvtol/controller/reference"),
    "setpoint": ("/stvtol/setpoint",),
    "recorder": (),
}


def _outputs(name: str, params: dict) -> tuple[str, ...]:
    """The per-tick topics node ``name`` publishes with ``params``."""
    if name == "dryden":
        lumped = params.get("mode") == "lumped"
        return ("/wind/dryden/lumped" if lumped else "/wind/dryden/velocity",)
    return OUTPUTS[name]


#: Type of every relayed topic: the contract's, and the mocap pose of the default body.
TYPES = {**CONTRACT_TYPES, "/mocap/stvtol/pose": "geometry_msgs/msg/PoseStamped"}

#: Inputs a relay takes without waiting for them (the observer uses the previous tick's command;
#: the bridge reads /clock for its node clock only).
NOT_TRIGGERS: dict[str, frozenset[str]] = {
    "observer": frozenset({COMMAND}),
    "bridge": frozenset({"/clock"}),
    "flight_stack": frozenset({"/clock"}),
}


def _payload(type_name: str) -> bytes:
    """The CDR of a zero-valued message of ``type_name`` with the real stream's shape (frame
    ids, the four joint names and values): about the size the real node publishes."""
    return encode(_zero(TYPESTORE, type_name))


def _zero(store: object, type_name: str) -> object:
    import numpy as np
    from rosbags.typesys.base import Nodetype

    values = []
    for name, (kind, spec) in store.fielddefs[type_name][1]:
        if kind == Nodetype.BASE:
            values.append("base_link_frd" if spec[0] == "string" else
                          0.0 if spec[0].startswith("float") else 0)
        elif kind == Nodetype.NAME:
            values.append(_zero(store, spec))
        elif kind == Nodetype.ARRAY:
            values.append(np.zeros(spec[1], dtype=np.float64))
        elif spec[0] == (Nodetype.BASE, ("string", 0)):  # sequence of strings: joint names
            values.append(["left_servo", "right_servo", "left_motor", "right_motor"])
        else:
            values.append(np.zeros(4 if name == "position" else 0, dtype=np.float64))
    return store.types[type_name](*values)


def relay(spec_json: str) -> None:
    """One relay process: subscribe, wait for the planned readers, forward ticks, report CPU."""
    import rclpy
    from rclpy.experimental import EventsExecutor

    from stvtol_common.qos import lockstep_qos

    spec = json.loads(spec_json)
    ticks, inputs, triggers = spec["ticks"], spec["inputs"], set(spec["triggers"])
    rclpy.init()
    node = rclpy.create_node(f"relay_{spec['name']}")
    msg_types = {t: import_message_type(TYPES[t]) for t in {*inputs, *spec["outputs"]}}
    publishers = {t: node.create_publisher(msg_types[t], t, lockstep_qos())
                  for t in spec["outputs"]}
    payloads = {t: _payload(TYPES[t]) for t in spec["outputs"]}
    received = dict.fromkeys(inputs, 0)
    is_plant = spec["name"] == "plant"
    state = {"sent": 0, "cpu0": 0.0, "wall0": 0.0, "done": False}

    def publish_tick() -> None:
        for topic in spec["outputs"]:
            publishers[topic].publish(payloads[topic])
        state["sent"] += 1

    def on_sample(topic: str) -> None:
        received[topic] += 1
        if not spec["outputs"]:  # the recorder: every sample of every tick
            state["done"] = sum(received.values()) >= ticks * len(inputs)
            return
        complete = min(received[t] for t in triggers)  # ticks held on every trigger topic
        if is_plant:  # tick k's inputs in: publish tick k + 1
            if complete == state["sent"] < ticks:
                publish_tick()
            state["done"] = complete >= ticks
        else:
            while state["sent"] < complete:
                publish_tick()
            state["done"] = state["sent"] >= ticks

    for topic in inputs:
        node.create_subscription(msg_types[topic], topic,
                                 lambda _raw, topic=topic: on_sample(topic), lockstep_qos(),
                                 raw=True)
    executor = EventsExecutor()
    executor.add_node(node)
    deadline = time.monotonic() + 60.0
    while any(p.get_subscription_count() < spec["readers"][t] for t, p in publishers.items()):
        executor.spin_once(timeout_sec=0.05)
        if time.monotonic() > deadline:
            raise SystemExit(f"relay {spec['name']}: readers did not match")
    time.sleep(1.0)  # every relay has matched its own writers by now
    state["cpu0"], state["wall0"] = time.process_time(), time.monotonic()
    if is_plant:
        publish_tick()  # tick 0
    deadline = time.monotonic() + 30.0 + 0.1 * ticks
    while not state["done"] and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
    cpu, wall = time.process_time() - state["cpu0"], time.monotonic() - state["wall0"]
    print(json.dumps({"name": spec["name"], "cpu_s": cpu, "wall_s": wall,
                      "done": state["done"], "sent": state["sent"],
                      "received": received}), flush=True)
    if spec["name"] != "recorder":  # let the last samples be acknowledged
        time.sleep(1.0)
    rclpy.shutdown()


def relay_graph(parameters: dict, ticks: int) -> tuple[float, float]:
    """(CPU [s] of all relays over the ticks, the plant's wall time [s]) of one relay graph."""
    pairs = expected_subscriptions(parameters)
    outputs = {name: _outputs(name, params) for name, params in parameters.items()}
    published = {t for topics in outputs.values() for t in topics}
    inputs = {name: sorted(t for t, n in pairs if n == name and t in published)
              for name in parameters}
    inputs["recorder"] = sorted(published)
    # The flight stack is one process (stvtol_bringup.flight_stack): one relay with its
    # members' DDS subscriptions, publishing all their outputs once it holds tick k on them.
    members = flight_stack_members(parameters)
    if members:
        outputs[FLIGHT_STACK_PROCESS] = tuple(t for m in members for t in outputs.pop(m))
        inputs[FLIGHT_STACK_PROCESS] = sorted({t for m in members for t in inputs.pop(m)})
    readers = reader_counts(parameters)
    readers.update({t: readers.get(t, 0) for t in published})
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    reservation = reserve_domain_id()
    env["ROS_DOMAIN_ID"] = str(reservation.domain_id)
    try:
        processes = []
        for name in inputs:
            triggers = [t for t in inputs[name] if t not in NOT_TRIGGERS.get(name, ())]
            spec = {"name": name, "ticks": ticks, "inputs": inputs[name], "triggers": triggers,
                    "outputs": list(outputs[name]),
                    "readers": {t: readers[t] for t in outputs[name]}}
            processes.append(subprocess.Popen([sys.executable, __file__, "--relay",
                                               json.dumps(spec)], env=env,
                                              stdout=subprocess.PIPE, text=True))
        reports = [json.loads(p.communicate(timeout=900)[0].strip().splitlines()[-1])
                   for p in processes]
    finally:
        reservation.release()
    missing = [r for r in reports if not r["done"]]
    if missing:
        raise SystemExit(f"relays did not finish: {missing}")
    plant = next(r for r in reports if r["name"] == "plant")
    per_node = ", ".join(f"{r['name']} {1e3 * r['cpu_s'] / ticks:.2f}" for r in reports)
    print(f"   relays, ms CPU/tick: {per_node}")
    return sum(r["cpu_s"] for r in reports), plant["wall_s"]


def real_graph(scenario: object, seconds: float) -> tuple[float, float]:
    """(CPU [s] of the node processes, wall time [s] of the plant's ticks) of one real run of
    ``scenario`` lasting ``seconds`` of sim time (seed 1)."""
    from stvtol_bringup.scenario import plan_run
    from stvtol_bringup.sim_cli import execute

    run_dir = Path(tempfile.mkdtemp(prefix="stvtol-bench-plumbing-"))
    plan = plan_run(replace(scenario, duration_s=seconds), run_dir, seed=1,
                    output=run_dir / "bag")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    outcome = execute(plan, run_dir, executor_kind="events", show_progress=False)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if not outcome.ok:
        raise SystemExit(f"real graph: {outcome.reason}")
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return cpu, seconds / outcome.real_time_factor


def main() -> int:
    """Relay graph, then the real graph at two lengths; print the comparison."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="sim time per run [s]")
    parser.add_argument("--scenario", default="paper_fawg_hover")
    parser.add_argument("--relay", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.relay:
        relay(args.relay)
        return 0
    from stvtol_bringup.scenario import load_scenario, plan_run

    scenario = load_scenario(args.scenario)
    plan = plan_run(scenario, Path(tempfile.mkdtemp()), seed=1)
    rate = float(scenario.control_rate_hz)
    ticks = int(round(args.seconds * rate))
    relay_cpu, relay_wall = relay_graph(plan.parameters, ticks)
    short_cpu, short_wall = real_graph(scenario, args.seconds)
    long_cpu, long_wall = real_graph(scenario, 2 * args.seconds)
    real_cpu, real_wall = long_cpu - short_cpu, long_wall - short_wall
    per_tick = {"relays": relay_cpu / ticks, "real": real_cpu / ticks}
    print(f"{args.scenario}, {len(processes(plan.parameters))} processes, {ticks} ticks at "
          f"{rate:g} Hz")
    print(f"   relay graph (messaging only): {1e3 * per_tick['relays']:6.2f} ms CPU/tick, "
          f"real-time factor {args.seconds / relay_wall:5.2f}")
    print(f"   real graph:                   {1e3 * per_tick['real']:6.2f} ms CPU/tick, "
          f"real-time factor {args.seconds / real_wall:5.2f}")
    print(f"   messaging floor = {100 * per_tick['relays'] / per_tick['real']:.0f} % of the real "
          f"graph's CPU per tick, {100 * relay_wall / real_wall:.0f} % of its wall time")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
