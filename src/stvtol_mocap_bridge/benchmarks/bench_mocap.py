"""Benchmark of the mocap package: per-sample cost of the emulator core (batch 1 and batch 256,
per run), of the bridge estimator, and of both nodes' pose callbacks (message in → core → wire
message out; the publisher only encodes, no DDS). Prints figures; asserts nothing (speed is
not a test).

The stream is a 200 Hz hover (nose up, NED/FRD, docs/design.md §3) with a few cm of motion and a
±0.1 rad pitch oscillation, seen through the emulator's default noise in the ENU convention.

    .venv/bin/python src/stvtol_mocap_bridge/benchmarks/bench_mocap.py [--samples N] [--no-nodes]
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from stvtol_common import wire
from stvtol_common.frames import pitch_to_quaternion
from stvtol_common.timing import nanoseconds_to_stamp
from stvtol_mocap_bridge.emulator_core import EmulatorConfig, MocapEmulator
from stvtol_mocap_bridge.pose_estimator import MocapPoseEstimator

PERIOD_NS = 5_000_000


def hover_truth(tick: int) -> tuple[np.ndarray, np.ndarray]:
    """True NED position [m] and FRD→NED quaternion (x, y, z, w) of a hover with small motion."""
    t = tick * PERIOD_NS / 1e9
    position = np.array([0.05 * math.sin(math.pi * t), 0.02 * math.cos(1.3 * t),
                         -1.0 + 0.03 * math.sin(2.0 * t)])
    attitude = (Rotation.from_quat(pitch_to_quaternion(math.pi / 2 + 0.1 * math.sin(3.0 * t)))
                * Rotation.from_rotvec([0.02 * math.sin(t), 0.0, 0.03 * math.cos(0.7 * t)]))
    return position, attitude.as_quat(canonical=True)


def per_call(function: Callable[[Any], Any], inputs: list[Any], chunk: int = 250) -> float:
    """Seconds of thread CPU time per call of ``function`` over ``inputs`` in order (after one
    warm-up call): the fastest chunk of ``chunk`` calls. CPU time, not wall time, and the fastest
    chunk, because the shared machine's other work only adds to both."""
    function(inputs[0])
    fastest = float("inf")
    for first in range(1, len(inputs) - chunk + 1, chunk):
        start = time.thread_time()
        for item in inputs[first:first + chunk]:
            function(item)
        fastest = min(fastest, (time.thread_time() - start) / chunk)
    return fastest


def bench_emulator(batch: int, ticks: int) -> float:
    """Seconds per tick per run."""
    emulator = MocapEmulator(EmulatorConfig(), seeds=list(range(batch)))
    truth = [hover_truth(k) for k in range(ticks)]
    position = [np.broadcast_to(p, (batch, 3)) for p, _ in truth]
    quaternion = [np.broadcast_to(q, (batch, 4)) for _, q in truth]
    return per_call(lambda k: emulator.step(k, k * PERIOD_NS, position[k], quaternion[k]),
                    list(range(ticks)), chunk=max(1, min(250, ticks // 8))) / batch


def mocap_stream(samples: int) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """(stamp [ns], ENU position, ENU quaternion) of the emulated hover, one per tick."""
    emulator = MocapEmulator(EmulatorConfig(), seeds=0)
    return [(s.stamp_ns, s.position[0], s.quaternion_xyzw[0]) for k in range(samples)
            for s in emulator.step(k, k * PERIOD_NS, *hover_truth(k))]


def bench_estimator(samples: int) -> float:
    """Seconds per accepted sample."""
    stream = mocap_stream(samples)
    estimator = MocapPoseEstimator()
    return per_call(lambda sample: estimator.update(*sample), stream)


def bench_nodes(samples: int) -> dict[str, float]:
    """Seconds per tick of the bridge's callbacks (``/clock``, then the pose, as in lockstep;
    from the fields its decoders read, its odometry encoded by its preallocated image) and of
    the emulator's ground-truth callback (from the fields its decoder reads, its pose encoded
    by its preallocated image), each with its publisher replaced by a list (no DDS)."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    import rclpy
    from rclpy.parameter import Parameter

    from stvtol_mocap_bridge.bridge_node import MocapBridgeNode
    from stvtol_mocap_bridge.emulator_node import MocapEmulatorNode

    poses = [(stamp, wire.pose_stamped_fields(wire.encode(wire.pose_stamped(
              nanoseconds_to_stamp(stamp), "world", position, quaternion))))
             for stamp, position, quaternion in mocap_stream(samples)]
    truths = [wire.odometry_fields(wire.encode(wire.odometry(
        nanoseconds_to_stamp(k * PERIOD_NS), "map_ned", "base_link_frd", *hover_truth(k),
        np.zeros(3), np.zeros(3)))) for k in range(samples)]
    encoded: list[Any] = []
    rclpy.init()
    try:
        bridge = MocapBridgeNode(parameter_overrides=[Parameter("use_sim_time", value=True)])
        emulator = MocapEmulatorNode()
        bridge._odom_pub.publish = encoded.append
        emulator._pose_pub.publish = encoded.append

        def bridge_tick(messages: tuple[Any, Any]) -> None:
            bridge._on_clock(messages[0])
            bridge._on_pose(messages[1])

        figures = {"bridge _on_clock + _on_pose (with its encoding)": per_call(bridge_tick,
                                                                               poses)}
        figures["mocap_emulator _on_ground_truth (with its encoding)"] = per_call(
            emulator._on_ground_truth, truths)
        bridge.destroy_node()
        emulator.destroy_node()
    finally:
        rclpy.shutdown()
    return figures


def main() -> None:
    """Print the figures (µs)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=4000)
    parser.add_argument("--no-nodes", action="store_true", help="cores only (no rclpy)")
    args = parser.parse_args()
    print(f"mocap_emulator core, batch 1:   {bench_emulator(1, args.samples) * 1e6:8.1f} "
          "µs/tick/run")
    print(f"mocap_emulator core, batch 256: {bench_emulator(256, 100) * 1e6:8.1f} µs/tick/run")
    print(f"bridge estimator:               {bench_estimator(args.samples) * 1e6:8.1f} "
          "µs/sample")
    if not args.no_nodes:
        for label, seconds in bench_nodes(args.samples).items():
            print(f"{label + ':':<48}{seconds * 1e6:8.1f} µs/sample")


if __name__ == "__main__":
    main()
