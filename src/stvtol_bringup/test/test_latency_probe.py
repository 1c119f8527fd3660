"""make bench item 3's latency analysis (src/stvtol_bringup/benchmarks/latency_probe.py) on a
made-up record whose times are known: the capture → command matching through the observer's
x, the clock checks catching samples out of order, the deadline and the CPU per tick."""

from __future__ import annotations

import base64
import importlib.util
import math
from pathlib import Path

import numpy as np

from stvtol_common import wire
from stvtol_common.frames import BASE_LINK_FRD, MAP_NED
from stvtol_common.timing import nanoseconds_to_stamp

PROBE = Path(__file__).resolve().parents[1] / "benchmarks" / "latency_probe.py"
PERIOD = 5_000_000
MS = 1_000_000


def _probe():
    spec = importlib.util.spec_from_file_location("latency_probe", PROBE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _row(source: int, data: bytes, received: int | None = None) -> list:
    received = source + 100_000 if received is None else received
    return [source, received, received + 10_000, base64.b64encode(data).decode()]


def _record(ticks: int = 40, late_command_of: int | None = None) -> dict:
    """Tick k starts at wall 1e12 + k·5 ms; the capture of tick k − 1 is published 0.3 ms into
    tick k; the command of tick k 1.0 ms later (capture → command 1.0 ms), then — in the
    flight stack's write order, the command first — the observer's state of tick k, which
    carries the capture's x (from tick 1 on), and the capture's odometry."""
    rng = np.random.default_rng(1)
    start = 10**12
    topics = {name: [] for name in ("/clock", "/mocap/stvtol/pose", "/stvtol/odom",
                                    "/stvtol/observer/state", "/stvtol/actuators/command")}
    quaternion = (0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4))
    xs = rng.normal(size=ticks)
    for k in range(ticks):
        wall = start + k * PERIOD
        stamp = nanoseconds_to_stamp(k * PERIOD)
        topics["/clock"].append(_row(wall, wire.encode(wire.clock(stamp))))
        used = k - 1
        if k >= 1:
            capture = nanoseconds_to_stamp(used * PERIOD)
            topics["/mocap/stvtol/pose"].append(_row(wall + 300_000, wire.encode(
                wire.pose_stamped(capture, "world", (0.0, xs[used], 1.0), quaternion))))
            topics["/stvtol/odom"].append(_row(wall + 1_400_000, wire.encode(wire.odometry(
                capture, MAP_NED, BASE_LINK_FRD, (xs[used], 0.0, -1.0), quaternion,
                np.zeros(3), np.zeros(3)))))
        command_at = wall + 1_300_000
        if k == late_command_of:
            command_at = wall + 6 * MS  # after the next step's /clock
        x = xs[used] if k >= 1 else 0.5
        topics["/stvtol/observer/state"].append(_row(command_at + 50_000, wire.encode(
            wire.odometry(stamp, MAP_NED, MAP_NED, (x, 0.0, -1.0), quaternion, np.zeros(3),
                          np.zeros(3)))))
        topics["/stvtol/actuators/command"].append(_row(command_at, wire.encode(
            wire.joint_state(stamp, ["left_servo", "right_servo", "left_motor", "right_motor"],
                             [0.0, 0.0, 0.5, 0.5]))))
    cpu = [{"clock_ns": None, "cpu_ns": {}},
           {"clock_ns": 10 * PERIOD, "cpu_ns": {"bridge": 0, "observer": 0, "controller": 0}},
           {"clock_ns": 30 * PERIOD, "cpu_ns": {"bridge": 20 * 200_000,
                                               "observer": 20 * 300_000,
                                               "controller": 20 * 400_000}},
           {"clock_ns": 30 * PERIOD, "cpu_ns": {"bridge": 10**12}}]  # after the end: ignored
    return {"topics": topics, "cpu": cpu, "pids": {}, "probe_cpu_s": 0.0}


def test_capture_to_command_is_matched_through_the_observers_x():
    figures = _probe().analyse(_record(), latency_ticks=1)
    assert figures["captures"] == 39 and figures["measured"] == 39
    assert figures["ambiguous"] == figures["unmatched"] == 0
    assert math.isclose(figures["latency_ms"]["p50"], 1.0, abs_tol=1e-9)
    assert math.isclose(figures["latency_ms"]["max"], 1.0, abs_tol=1e-9)
    assert figures["order_violations"] == figures["causal_violations"] == 0
    # clock→pose, pose→odom, pose→state and pose→command per capture; clock→command per tick
    assert figures["causal_checked"] == 4 * 39 + 40
    assert figures["late_commands"] == 0 and figures["missed_ticks"] == 0
    assert figures["cpu_us_per_tick"] == {"bridge": 200.0, "observer": 300.0,
                                          "controller": 400.0}


def test_the_checks_catch_samples_out_of_order_and_a_command_after_the_next_step():
    probe = _probe()
    record = _record(late_command_of=7)
    figures = probe.analyse(record, latency_ticks=1)
    assert figures["late_commands"] == 1
    assert math.isclose(figures["latency_ms"]["max"], 6.0 - 0.3, abs_tol=1e-9)
    # A pose "published" before the /clock of the tick that releases it, and a sample
    # received before it was published: both counted, not averaged away.
    record["topics"]["/mocap/stvtol/pose"][3][0] -= 2 * PERIOD
    source, _, handled, data = record["topics"]["/stvtol/odom"][5]
    record["topics"]["/stvtol/odom"][5] = [source, source - 1, handled, data]
    figures = probe.analyse(record, latency_ticks=1)
    assert figures["causal_violations"] == 1
    assert figures["order_violations"] == 1
