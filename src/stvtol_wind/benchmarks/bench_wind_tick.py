"""CPU per lockstep tick [µs] of the ``fawg`` and ``dryden`` nodes' Python (not a test).

Drives each node in-process with one ground-truth Odometry per 5 ms tick (its odometry
callback: decode check, model advance, sample), publishers replaced by a sink (DDS and CDR
encoding excluded); the fawg runs the paper profile from t = 0. Usage:
    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST .venv/bin/python \\
        src/stvtol_wind/benchmarks/bench_wind_tick.py [--ticks N]
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np
import rclpy
from rclpy.parameter import Parameter

from stvtol_common import wire
from stvtol_common.timing import nanoseconds_to_stamp
from stvtol_wind.dryden_node import DrydenNode
from stvtol_wind.fawg_node import FawgNode

BLOCK = 100
PERIOD_NS = 5_000_000


def per_tick_us(node: object, ticks: int) -> list[float]:
    """CPU per tick [µs] in blocks of BLOCK ticks."""
    for name in dir(node):
        publisher = getattr(node, name)
        if name.endswith("_publisher") and hasattr(publisher, "publish"):
            publisher.publish = lambda message: None
    messages = []
    for k in range(ticks):
        stamp = wire.header(nanoseconds_to_stamp(k * PERIOD_NS), "").stamp
        half = 0.5 * (1.5 + 0.01 * math.sin(0.01 * k))
        messages.append(wire.odometry(
            stamp, "map_ned", "base_link_frd",
            (0.05 * math.sin(0.003 * k), 0.0, -1.0 + 0.02 * math.cos(0.002 * k)),
            (0.0, math.sin(half), 0.0, math.cos(half)), (0.1, 0.0, 0.05), (0.0, 0.01, 0.0)))
    blocks = []
    for k, message in enumerate(messages):
        if k % BLOCK == 0:
            started = time.thread_time()
        node._on_odometry(message)
        if k % BLOCK == BLOCK - 1:
            blocks.append((time.thread_time() - started) / BLOCK * 1e6)
    return blocks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=3000)
    ticks = parser.parse_args().ticks
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init()
    nodes = {
        "fawg": FawgNode,
        "dryden (velocity)": DrydenNode,
        "dryden (lumped)": lambda: DrydenNode(
            parameter_overrides=[Parameter("mode", value="lumped")]),
    }
    for label, make_node in nodes.items():
        node = make_node()
        blocks = per_tick_us(node, ticks)
        print(f"{label}: {np.median(blocks):.0f} µs CPU per tick (median of {len(blocks)} "
              f"blocks of {BLOCK}; min {np.min(blocks):.0f})")
        node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
