#!/usr/bin/env python3
"""Burst benchmark of the ``recorder`` node (not a test): can it keep up with ≥ 10 000 msg/s?

Starts the recorder console script as a subprocess on a reserved private ROS domain, publishes
``--messages`` pre-serialized Odometry messages spread over ``--topics`` topics as fast as this
process can (reliable, keep-last as deep as the burst), waits until every message is
acknowledged, stops the recorder with SIGINT and reads the bag back. Prints the offered publish
rate, the recorded rate (messages over the span of their receive times in the bag) and the loss
(must be 0).

    .venv/bin/python src/stvtol_bringup/benchmarks/recorder_burst.py --messages 50000 --topics 5
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> int:
    """Run the benchmark once and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--messages", type=int, default=50_000)
    parser.add_argument("--topics", type=int, default=5)
    args = parser.parse_args()
    from stvtol_common.domain import reserve_domain_id

    domain = reserve_domain_id()  # held until this process exits
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ["ROS_DOMAIN_ID"] = str(domain.domain_id)

    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message
    from rosbags.rosbag2 import Reader

    workdir = Path(tempfile.mkdtemp(prefix="stvtol-bench-"))
    bag = workdir / "burst"
    recorder_exe = Path(sys.executable).with_name("recorder")
    recorder = subprocess.Popen(
        [str(recorder_exe), "--ros-args", "-p", f"output:={bag}",
         "-p", f"queue_depth:={max(args.messages, 10)}", "-p", "prefixes:=['/bench']"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )
    rclpy.init()
    node = rclpy.create_node("burst_publisher")
    # Reliable, keep-last as deep as the burst: the publisher never overwrites an unacknowledged
    # sample and never blocks, so the offered rate is this process's publish speed and any loss
    # or slowness is the recorder's.
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=args.messages,
                     reliability=ReliabilityPolicy.RELIABLE)
    publishers = [node.create_publisher(Odometry, f"/bench/topic{i}", qos)
                  for i in range(args.topics)]
    payload = serialize_message(Odometry())
    deadline = time.monotonic() + 15.0
    while any(p.get_subscription_count() == 0 for p in publishers):
        if time.monotonic() > deadline:
            recorder.kill()
            print("error: recorder did not subscribe within 15 s", file=sys.stderr)
            return 1
        time.sleep(0.05)
    time.sleep(0.5)
    start = time.perf_counter()
    for index in range(args.messages):
        publishers[index % args.topics].publish(payload)
    offered = time.perf_counter() - start
    for publisher in publishers:
        publisher.wait_for_all_acked(rclpy.duration.Duration(seconds=30.0))
    acked = time.perf_counter() - start
    time.sleep(0.5)
    recorder.send_signal(signal.SIGINT)
    recorder.wait(timeout=30)
    node.destroy_node()
    rclpy.shutdown()

    with Reader(bag) as reader:
        stamps = [t for _, t, _ in reader.messages()]
    recorded = len(stamps)
    span = (max(stamps) - min(stamps)) / 1e9 if recorded > 1 else float("nan")
    print(f"messages published:   {args.messages} on {args.topics} topics")
    print(f"offered rate:         {args.messages / offered:,.0f} msg/s "
          f"(all acknowledged after {acked:.2f} s: {args.messages / acked:,.0f} msg/s)")
    print(f"recorded:             {recorded} (lost {args.messages - recorded})")
    print(f"recorded rate:        {(recorded - 1) / span:,.0f} msg/s over {span:.2f} s")
    print(f"recorder exit status: {recorder.returncode}")
    shutil.rmtree(workdir)
    return 0 if recorded == args.messages else 1


if __name__ == "__main__":
    sys.exit(main())
