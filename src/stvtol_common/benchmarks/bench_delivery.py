#!/usr/bin/env python3
"""CPU cost of one delivered ``nav_msgs/Odometry`` in a subscriber process (not a test).

A publisher process sends ``--messages`` samples 2 ms apart (about the graph's pace: the
subscriber sleeps between samples, as a node on the tick chain does); the subscriber process,
on rclpy's EventsExecutor, takes them one of three ways and reports its CPU time per sample:

* ``rclpy``  — a plain ``rclpy`` subscription (rclpy's message conversion);
* ``wire``   — a :class:`stvtol_common.node.StvtolNode` subscription (raw CDR decoded by
  rosbags, :mod:`stvtol_common.wire`), as every stvtol node receives its per-tick inputs;
* ``raw``    — the CDR bytes only (the floor: DDS, the executor, one Python callback).

    .venv/bin/python src/stvtol_common/benchmarks/bench_delivery.py [--messages N]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

from stvtol_common.domain import reserve_domain_id

PERIOD_S = 0.002
TOPIC = "/bench/odom"


def subscriber(kind: str, messages: int) -> None:
    """Take ``messages`` samples; print the CPU time per sample after the first [µs]."""
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.experimental import EventsExecutor

    from stvtol_common.node import StvtolNode
    from stvtol_common.qos import lockstep_qos

    rclpy.init()
    node = StvtolNode("bench_sub") if kind == "wire" else rclpy.create_node("bench_sub")
    taken = [0, 0.0]

    def on_sample(message: object) -> None:
        taken[0] += 1
        if taken[0] == 1:
            taken[1] = time.process_time()

    node.create_subscription(Odometry, TOPIC, on_sample, lockstep_qos(), raw=kind == "raw")
    executor = EventsExecutor()
    executor.add_node(node)
    deadline = time.monotonic() + 60.0 + messages * PERIOD_S * 4
    while taken[0] < messages and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
    print(f"{1e6 * (time.process_time() - taken[1]) / max(taken[0] - 1, 1):.0f}")
    rclpy.shutdown()


def publisher(messages: int) -> None:
    """Wait for the subscriber, then publish ``messages`` Odometry samples."""
    import rclpy
    from nav_msgs.msg import Odometry

    from stvtol_common.qos import lockstep_qos

    rclpy.init()
    node = rclpy.create_node("bench_pub")
    pub = node.create_publisher(Odometry, TOPIC, lockstep_qos())
    deadline = time.monotonic() + 30.0
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.5)
    message = Odometry(child_frame_id="base_link_frd")
    for tick in range(messages):
        message.header.stamp.nanosec = tick * 5_000_000 % 1_000_000_000
        pub.publish(message)
        time.sleep(PERIOD_S)
    rclpy.shutdown()


def measure(kind: str, messages: int, domain: int) -> float:
    """CPU µs per sample of the subscriber taking samples the ``kind`` way."""
    environment = {**os.environ, "ROS_DOMAIN_ID": str(domain),
                   "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    command = [sys.executable, __file__, "--messages", str(messages)]
    sub = subprocess.Popen([*command, "--role", kind], env=environment,
                           stdout=subprocess.PIPE, text=True)
    subprocess.run([*command, "--role", "publisher"], env=environment, check=True)
    output, _ = sub.communicate(timeout=120)
    return float(output.strip().splitlines()[-1])


def main() -> int:
    """Measure the three ways twice, interleaved, and print the lower figure of each."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=2000)
    parser.add_argument("--role", choices=("rclpy", "wire", "raw", "publisher"))
    args = parser.parse_args()
    if args.role == "publisher":
        publisher(args.messages)
        return 0
    if args.role:
        subscriber(args.role, args.messages)
        return 0
    reservation = reserve_domain_id()
    try:
        best: dict[str, float] = {}
        for _ in range(2):  # interleaved: the machine's speed drifts
            for kind in ("rclpy", "wire", "raw"):
                figure = measure(kind, args.messages, reservation.domain_id)
                best[kind] = min(best.get(kind, figure), figure)
    finally:
        reservation.release()
    print(f"Odometry delivery, subscriber CPU per sample: rclpy {best['rclpy']:.0f} µs, "
          f"stvtol wire (rosbags) {best['wire']:.0f} µs "
          f"({best['rclpy'] / best['wire']:.2f}× cheaper), raw floor {best['raw']:.0f} µs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
