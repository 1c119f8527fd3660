"""CPU per lockstep tick [µs] of the ``plant`` node's Python (not a test; prints one line).

Drives a :class:`PlantNode` in-process exactly as the graph does each tick — one wind sample
and one command stamped t_k, then the disturbance truth, the RK4 step, the checks and the next
tick's messages — with its publishers replaced by a sink (DDS and CDR encoding excluded). The
state is reset every 100 ticks (the open-loop hover is unstable). Usage:
    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST .venv/bin/python \\
        src/stvtol_dynamics/benchmarks/bench_plant_tick.py [--ticks N]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import rclpy
from rclpy.parameter import Parameter

from stvtol_common import wire
from stvtol_dynamics import layout as L
from stvtol_dynamics.plant_node import PlantNode

WIND_TOPIC = "/wind/fawg/velocity"
BLOCK = 100


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=2000)
    ticks = parser.parse_args().ticks
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init()
    node = PlantNode(parameter_overrides=[
        Parameter("duration_s", value=0.0),
        Parameter("wind_velocity_topics", value=[WIND_TOPIC]),
        Parameter("initial_position", value=[0.0, 0.0, -1.0]),
    ])
    sink: list[object] = []
    for publisher in (node.clock_pub, node.odom_pub, node.imu_pub, node.disturbance_pub,
                      node.status_pub):
        publisher.publish = sink.append
    node.started = True
    start_state = node.simulator.state.copy()
    trim_command = node.last_command.copy()
    commands, winds = [], []
    for k in range(ticks):
        stamp = wire.header(node.tick_clock.stamp(k), "").stamp
        command = trim_command + 0.002 * np.sin(0.01 * k + np.arange(4))
        commands.append(wire.joint_state(stamp, list(L.JOINT_NAMES), command))
        winds.append(wire.vector3_stamped(stamp, "map_ned", (-(k % BLOCK) / BLOCK, 0.0, 0.0)))
    node._publish_tick()
    blocks = []
    for k in range(ticks):
        if k % BLOCK == 0:
            started = time.thread_time()
        node._on_wind(WIND_TOPIC, winds[k])
        node._on_command(commands[k])
        if k % BLOCK == BLOCK - 1:
            blocks.append((time.thread_time() - started) / BLOCK * 1e6)
            node.simulator.state = start_state.copy()
    print(f"plant: {np.median(blocks):.0f} µs CPU per tick (median of {len(blocks)} blocks of "
          f"{BLOCK}; min {np.min(blocks):.0f})")
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
