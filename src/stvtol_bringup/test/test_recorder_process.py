"""The recorder console script as a process: SIGINT/SIGTERM close the bag, SIGKILL + repair."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from bringup_helpers import TYPESTORE, spin_for, spin_until
from mcap.exceptions import McapError
from mcap.records import Message
from mcap.stream_reader import StreamReader
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosbags.rosbag2 import Reader

from stvtol_common.qos import lockstep_qos

pytestmark = pytest.mark.ros

BIN = Path(sys.executable).parent
MESSAGES = 300


def start_recorder(output: Path, *params: str) -> subprocess.Popen:
    config = Path(__file__).parents[1] / "config" / "recorder.yaml"
    args = [str(BIN / "recorder"), "--ros-args", "--params-file", str(config),
            "-p", f"output:={output}",
            "-p", "prefixes:=['/stvtol/ground_truth']"]
    for param in params:
        args += ["-p", param]
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ))


def publish_burst(ros_context: object, count: int) -> None:
    """Publish odometry x = 0..count-1 once the recorder process has subscribed; wait for acks."""
    node = Node("burst", context=ros_context)
    publisher = node.create_publisher(Odometry, "/stvtol/ground_truth/odom", lockstep_qos())
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        assert spin_until(executor, lambda: publisher.get_subscription_count() > 0, 10.0)
        for index in range(count):
            message = Odometry()
            message.header.stamp.nanosec = index
            message.pose.pose.position.x = float(index)
            publisher.publish(message)
        assert publisher.wait_for_all_acked(Duration(seconds=5.0))
        spin_for(executor, 0.2)
    finally:
        node.destroy_node()


def recorded_x(bag: Path) -> list[float]:
    with Reader(bag) as reader:
        return [TYPESTORE.deserialize_cdr(raw, c.msgtype).pose.pose.position.x
                for c, _, raw in reader.messages()]


def stop(process: subprocess.Popen, sig: int) -> tuple[int, str]:
    process.send_signal(sig)
    try:
        _, stderr = process.communicate(timeout=15)
    except subprocess.TimeoutExpired:
        process.kill()
        raise
    return process.returncode, stderr


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_closes_a_complete_bag(ros_context, tmp_path, sig):
    bag = tmp_path / "signalled"
    process = start_recorder(bag)
    try:
        publish_burst(ros_context, MESSAGES)
        time.sleep(0.3)
    finally:
        status, stderr = stop(process, sig)
    assert status == 0, stderr
    assert "Traceback" not in stderr
    assert (bag / "metadata.yaml").is_file()
    mcap_file = next(bag.glob("*.mcap"))
    assert mcap_file.read_bytes()[-8:] == b"\x89MCAP0\r\n"  # footer magic: file complete
    assert recorded_x(bag) == [float(i) for i in range(MESSAGES)]


def test_sigkill_leaves_readable_chunks_and_repair_rebuilds_the_bag(ros_context, tmp_path):
    bag = tmp_path / "killed"
    process = start_recorder(bag, "flush_period_s:=0.1")
    try:
        publish_burst(ros_context, MESSAGES)
        time.sleep(0.8)  # ≥ several flush periods: every message is in a written chunk
    finally:
        status, _ = stop(process, signal.SIGKILL)
    assert status == -signal.SIGKILL
    assert not (bag / "metadata.yaml").exists()
    mcap_file = next(bag.glob("*.mcap"))
    assert mcap_file.read_bytes()[-8:] != b"\x89MCAP0\r\n"

    # Chunks already written are readable with the mcap library as they are.
    count = 0
    with open(mcap_file, "rb") as stream:
        try:
            for record in StreamReader(stream, validate_crcs=True).records:
                count += isinstance(record, Message)
        except McapError:
            pass  # the file ends where the process died
    assert count == MESSAGES

    repaired = subprocess.run([str(BIN / "stvtol-bag"), "repair", str(bag)],
                              capture_output=True, text=True, timeout=60)
    assert repaired.returncode == 0, repaired.stderr
    assert f"{MESSAGES} messages" in repaired.stdout
    assert (bag / "metadata.yaml").is_file()
    assert mcap_file.with_name(mcap_file.name + ".damaged").is_file()
    assert recorded_x(bag) == [float(i) for i in range(MESSAGES)]
