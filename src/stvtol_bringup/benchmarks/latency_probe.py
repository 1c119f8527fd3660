#!/usr/bin/env python3
"""The flight stack's latency and CPU in a real-time run, from DDS publish times (not a test).

Run beside a real-time graph, in its ROS domain (``make bench`` item 3 starts it; it stops when
its standard input closes). It subscribes best effort — it never slows a writer down — to the
mocap pose, the bridge's odometry, the observer's state, the actuator command and ``/clock``,
and keeps each sample's raw CDR with the two times DDS attaches to it: the **source
timestamp**, which the publishing process's DDS writer sets when the sample is published (Fast
DDS: the system clock of that process), and the **received timestamp** this reader's DDS sets
on arrival, plus this process's own clock when it took the sample. It takes them in batches every
50 ms (no callback, no wake-up per sample: the probe's own CPU stays off the cores it
measures). The processes share one
machine, so these clocks are one clock; :func:`analyse` checks that they are consistent.

Every second it also reads the CPU time of the flight stack — the bridge, observer and
controller nodes, one ``flight_stack`` process as the graph runner starts them, found by the
params files of the run they were started with
(``/proc/<pid>/cmdline``) — summed over their threads (``/proc/<pid>/task/*/schedstat``, ns),
together with the newest ``/clock`` tick: CPU per tick is the growth between the first and the
last sample taken while the clock advanced.

:func:`analyse` turns the record into the latency of each mocap capture to the first actuator
command computed from it: the observer's state of tick k carries the newest measured x it used
(``/stvtol/observer/state`` pose.position.x = that odometry's x, docs/design.md §3), so the
first state whose x equals the x of capture c's odometry (exactly, and only where that x is
unique) names the tick k whose command first reflects capture c; the latency is
source(command k) − source(pose c). (It is not split by stage from these times: the flight
stack writes the command to DDS before the odometry and state it was computed from,
:mod:`stvtol_bringup.flight_stack`.) A command is late when it is published after the plant's
next step has begun (its ``/clock``): the plant then steps on the command before it.

    latency_probe.py --run-dir RUN_DIR --out probe.json   (ROS_DOMAIN_ID set)
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import sys
import threading
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from stvtol_bringup.graph import FLIGHT_STACK, FLIGHT_STACK_PROCESS

#: The recorded topics: (topic, rclpy type as "package.msg:Name", wire type name).
TOPICS = (
    ("/clock", "rosgraph_msgs.msg:Clock", "rosgraph_msgs/msg/Clock"),
    ("/stvtol/ground_truth/odom", "nav_msgs.msg:Odometry", "nav_msgs/msg/Odometry"),
    ("/stvtol/imu", "sensor_msgs.msg:Imu", "sensor_msgs/msg/Imu"),
    ("/mocap/stvtol/pose", "geometry_msgs.msg:PoseStamped", "geometry_msgs/msg/PoseStamped"),
    ("/stvtol/odom", "nav_msgs.msg:Odometry", "nav_msgs/msg/Odometry"),
    ("/stvtol/observer/state", "nav_msgs.msg:Odometry", "nav_msgs/msg/Odometry"),
    ("/stvtol/actuators/command", "sensor_msgs.msg:JointState", "sensor_msgs/msg/JointState"),
    ("/stvtol/plant/status", "diagnostic_msgs.msg:DiagnosticArray",
     "diagnostic_msgs/msg/DiagnosticArray"),
)
#: How often [s] the probe takes what its subscriptions hold. DDS sets each sample's received
#: timestamp on arrival, so batching costs no precision, only the per-sample wake-ups
#: (depth 1000 holds 5 s of a 200 Hz topic).
TAKE_PERIOD_S = 0.05


def _cpu_ns(pid: int) -> int | None:
    """CPU time [ns] of process ``pid`` summed over its threads; None once it is gone."""
    total = 0
    try:
        for task in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{task}/schedstat") as stream:
                total += int(stream.read().split()[0])
    except (OSError, ValueError, IndexError):
        return None
    return total


def _find_pids(run_dir: Path, names: Iterable[str]) -> dict[str, int]:
    """The pid of each node started with ``run_dir/params/<name>.yaml`` (its command line)."""
    wanted = {str(run_dir / "params" / f"{name}.yaml"): name for name in names}
    found: dict[str, int] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/cmdline", "rb") as stream:
                arguments = stream.read().decode(errors="replace").split("\0")
        except OSError:
            continue
        for argument in arguments:
            if argument in wanted:
                found[wanted[argument]] = int(entry)
    return found


def probe(run_dir: Path, out: Path) -> None:
    """Record until standard input closes, then write ``out`` (JSON)."""
    import importlib

    import rclpy
    from rclpy.node import Node
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from stvtol_common.timing import stamp_to_nanoseconds

    rclpy.init()
    node = Node("stvtol_latency_probe")
    qos = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_LAST,
                     reliability=ReliabilityPolicy.BEST_EFFORT)
    samples: dict[str, list[tuple[int, int, int, bytes]]] = {topic: [] for topic, *_ in TOPICS}
    state: dict[str, Any] = {"pids": {}}
    cpu_samples: list[dict[str, Any]] = []
    subscriptions = {}

    for topic, rclpy_type, _ in TOPICS:
        module, name = rclpy_type.split(":")
        message_type = getattr(importlib.import_module(module), name)
        # No callback is ever dispatched: the samples are taken in batches below.
        subscriptions[topic] = node.create_subscription(message_type, topic, lambda *_: None,
                                                        qos, raw=True)

    def take_all() -> None:
        for topic, subscription in subscriptions.items():
            rows = samples[topic]
            with subscription.handle:
                while (taken := subscription.handle.take_message(subscription.msg_type,
                                                                 True)) is not None:
                    info = taken[1]
                    rows.append((int(info["source_timestamp"]), int(info["received_timestamp"]),
                                 time.time_ns(), bytes(taken[0])))

    def sample_cpu() -> None:
        missing = [n for n in FLIGHT_STACK if n not in state["pids"]]
        if missing:
            state["pids"].update(_find_pids(run_dir, missing))
        clock = samples["/clock"]
        newest = (stamp_to_nanoseconds(_decode("rosgraph_msgs/msg/Clock", clock[-1][3]).clock)
                  if clock else None)
        processes: dict[int, list[str]] = {}
        for name, pid in state["pids"].items():
            processes.setdefault(pid, []).append(name)
        # One entry per process: "flight_stack" when the three share one (the graph runner's
        # way), else one per node.
        cpu = {(FLIGHT_STACK_PROCESS if len(names) == len(FLIGHT_STACK) else "+".join(names)):
               _cpu_ns(pid) for pid, names in processes.items()}
        cpu_samples.append({"clock_ns": newest, "cpu_ns": cpu})

    stop = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), stop.set()), daemon=True).start()
    print("ready", flush=True)
    next_cpu = time.monotonic()
    while not stop.is_set():
        stop.wait(TAKE_PERIOD_S)
        take_all()
        if time.monotonic() >= next_cpu:
            sample_cpu()
            next_cpu += 1.0
    take_all()
    record = {"topics": {topic: [(s, r, c, base64.b64encode(d).decode()) for s, r, c, d in rows]
                         for topic, rows in samples.items()},
              "cpu": cpu_samples, "pids": state["pids"], "probe_cpu_s": time.process_time()}
    out.write_text(json.dumps(record))
    node.destroy_node()
    rclpy.shutdown()


def _decode(type_name: str, data: bytes) -> Any:
    from stvtol_common import wire

    return wire.decoder(type_name)(data)


def analyse(record: dict[str, Any], latency_ticks: int, period_ns: int = 5_000_000
            ) -> dict[str, Any]:
    """Latency of capture → command [ms], the clock checks and the flight stack's CPU per tick
    from a probe record (see the module docstring)."""
    from stvtol_common import wire
    from stvtol_common.timing import stamp_to_nanoseconds

    decoders = {topic: (lambda data, n=name: wire.TYPESTORE.deserialize_cdr(data, n))
                if topic.endswith("/status") else wire.decoder(name)
                for topic, _, name in TOPICS}
    rows: dict[str, list[tuple[int, int, int, Any]]] = {}
    for topic, entries in record["topics"].items():
        rows[topic] = [(s, r, c, decoders[topic](base64.b64decode(d))) for s, r, c, d in entries]

    def stamp(message: Any) -> int:
        return stamp_to_nanoseconds(message.clock if hasattr(message, "clock")
                                    else message.header.stamp)

    # Check 1: each sample was published before this reader's DDS received it, and received
    # before its callback ran (source ≤ received ≤ callback, one machine's clock).
    statuses = rows.pop("/stvtol/plant/status", [])
    plant = {v.key: v.value for v in statuses[-1][3].status[0].values} if statuses else {}
    order_violations = sum(not (s <= r <= c) for entries in rows.values() for s, r, c, _ in entries)
    by_stamp = {topic: {stamp(m): s for s, _, _, m in entries} for topic, entries in rows.items()}
    clock, pose = by_stamp["/clock"], by_stamp["/mocap/stvtol/pose"]
    odom, state_source = by_stamp["/stvtol/odom"], by_stamp["/stvtol/observer/state"]
    command = by_stamp["/stvtol/actuators/command"]
    odom_x = {stamp(m): m.pose.pose.position.x for _, _, _, m in rows["/stvtol/odom"]}
    state_x = sorted((stamp(m), m.pose.pose.position.x)
                     for _, _, _, m in rows["/stvtol/observer/state"])
    # Check 2: causality across processes. The emulator publishes capture c on the ground
    # truth of tick c + ℓ, which the plant publishes after /clock of that tick; the bridge's
    # odometry follows its pose; the command of tick k follows /clock of tick k (its IMU
    # sample triggered the observer's tick); the command and the observer's state of tick k
    # follow the pose whose x that state carries (below).
    causal = [(clock.get(c + latency_ticks * period_ns), p) for c, p in pose.items()]
    causal += [(pose.get(c), o) for c, o in odom.items()]
    causal += [(clock.get(k), s) for k, s in command.items()]
    # Check 3: the plant's real-time steps: /clock source times against t_k on one grid.
    ticks = np.array(sorted(clock))
    offsets = np.array([clock[t] - t for t in ticks], dtype=np.int64)
    jitter_ms = ((offsets - offsets.min()) / 1e6) if offsets.size else np.zeros(0)

    x_count: dict[float, int] = {}
    for x in odom_x.values():
        x_count[x] = x_count.get(x, 0) + 1
    first_state = {}
    for k, x in state_x:
        first_state.setdefault(x, k)
    latency = []
    ambiguous = unmatched = 0
    for c, p in sorted(pose.items()):
        if c not in odom:
            unmatched += 1
            continue
        x = odom_x[c]
        if x_count[x] > 1:
            ambiguous += 1
            continue
        k = first_state.get(x)
        if k is None or k < c or k not in command:
            unmatched += 1
            continue
        latency.append(command[k] - p)
        causal += [(p, state_source[k]), (p, command[k])]
    compared = [(a, b) for a, b in causal if a is not None]
    causal_violations = sum(a > b for a, b in compared)

    def percentiles(values: list[int]) -> dict[str, float]:
        if not values:
            return {"p50": float("nan"), "p99": float("nan"), "max": float("nan")}
        array = np.array(values) / 1e6
        return {"p50": float(np.percentile(array, 50)), "p99": float(np.percentile(array, 99)),
                "max": float(array.max())}

    # A command meets its deadline when it is out before the plant's next step, which takes the
    # newest command it holds and then publishes /clock of its tick: command k before /clock
    # k + 1 (a command published later is applied a tick late, or never).
    deadline = [(command[k], clock[k + period_ns]) for k in command if k + period_ns in clock]
    late = sum(c > d for c, d in deadline)
    command_ticks = set(command)
    span = [t for t in ticks if min(command_ticks, default=0) <= t <= max(command_ticks,
                                                                            default=-1)]
    missed = sum(t not in command_ticks for t in span)
    running = [s for s in record["cpu"] if s["clock_ns"] is not None]
    changing = [s for i, s in enumerate(running)
                if i == 0 or s["clock_ns"] > running[i - 1]["clock_ns"]]
    cpu_per_tick: dict[str, float] = {}
    if len(changing) >= 2:
        first, last = changing[0], changing[-1]
        elapsed_ticks = (last["clock_ns"] - first["clock_ns"]) / period_ns
        for name in last["cpu_ns"]:
            a, b = first["cpu_ns"].get(name), last["cpu_ns"].get(name)
            if a is not None and b is not None and elapsed_ticks > 0:
                cpu_per_tick[name] = (b - a) / elapsed_ticks / 1e3  # µs
    return {
        "captures": len(pose), "measured": len(latency), "ambiguous": ambiguous,
        "unmatched": unmatched, "latency_ms": percentiles(latency),
        "order_violations": order_violations, "causal_checked": len(compared),
        "causal_violations": causal_violations,
        "plant_step_late_ms": {"p99": float(np.percentile(jitter_ms, 99)) if jitter_ms.size
                               else float("nan"),
                               "max": float(jitter_ms.max()) if jitter_ms.size
                               else float("nan")},
        "ticks": int(ticks.size), "commands": len(command), "missed_ticks": missed,
        "late_commands": late, "deadline_checked": len(deadline),
        "failsafe_trips": int(plant.get("failsafe_activations", -1)),
        "plant_overruns": int(plant.get("overruns", -1)),
        "cpu_us_per_tick": cpu_per_tick,
        "probe_cpu_us_per_tick": record.get("probe_cpu_s", 0.0) / max(1, ticks.size) * 1e6,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run-dir", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    probe(args.run_dir, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
