"""``hover_demo``: the plant-only hover demonstration (open loop, lockstep, two processes).

Starts the real ``plant`` executable as its own process (as ``ros2 run`` would), answers every
lockstep tick from this process with the still-air hover-trim command, and prints the drift.
The hover is open-loop unstable, so the drift shows how exact the trim is — and, with
``--wind``, how fast a belly wind pushes an uncontrolled vehicle away.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time

from stvtol_common.domain import reserve_domain_id


def main(argv: list[str] | None = None) -> int:
    """Run the demo; returns the plant's exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="sim seconds (default 5)")
    args = parser.parse_args(argv)

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    domain = reserve_domain_id()
    os.environ["ROS_DOMAIN_ID"] = str(domain.domain_id)

    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from stvtol_common.qos import lockstep_qos
    from stvtol_dynamics.parameters import load_vehicle_parameters
    from stvtol_dynamics.trim import hover_trim

    trim = hover_trim(load_vehicle_parameters())
    plant_exe = shutil.which("plant") or os.path.join(os.path.dirname(sys.executable), "plant")
    plant = subprocess.Popen([plant_exe, "--ros-args", "-p", f"duration_s:={args.duration}"])
    rclpy.init()
    node = Node("hover_demo_commander")
    publisher = node.create_publisher(JointState, "/stvtol/actuators/command", lockstep_qos())
    last: list[Odometry] = []

    def answer(message: Odometry) -> None:
        last[:] = [message]
        command = JointState(name=["left_servo", "right_servo", "left_motor", "right_motor"],
                             position=[trim.deflection, trim.deflection, trim.throttle,
                                       trim.throttle])
        command.header.stamp = message.header.stamp
        publisher.publish(command)
        stamp = message.header.stamp
        if stamp.nanosec == 0:
            p = message.pose.pose.position
            print(f"  t={stamp.sec:3d} s  x={p.x:+.6f} m  z={p.z:+.6f} m", flush=True)

    node.create_subscription(Odometry, "/stvtol/ground_truth/odom", answer, lockstep_qos())
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    started = time.monotonic()
    print(f"hover demo: plant process + trim commander, {args.duration:g} s in lockstep "
          f"(trim θ={trim.pitch:.4f} rad, throttle {trim.throttle:.4f})")
    try:
        while plant.poll() is None:
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown()
    wall = time.monotonic() - started
    if last:
        p = last[0].pose.pose.position
        print(f"final drift {((p.x**2 + p.z**2) ** 0.5) * 1000:.3f} mm after {args.duration:g} s"
              f"; wall time {wall:.1f} s (real-time factor {args.duration / wall:.2f})")
    print(f"plant exited with status {plant.returncode}")
    return plant.returncode


if __name__ == "__main__":
    raise SystemExit(main())
