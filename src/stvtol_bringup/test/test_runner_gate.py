"""The runner's start gate refuses a graph whose endpoints can never match (QoS)."""

from __future__ import annotations

import pytest
from bringup_helpers import spin_until
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from stvtol_bringup.runner_node import RunnerNode
from stvtol_common.node import StvtolNode


@pytest.mark.ros
def test_incompatible_qos_pair_is_named(ros_context):
    talker = StvtolNode("talker", context=ros_context)
    listener = StvtolNode("listener", context=ros_context)
    runner = RunnerNode({}, {}, duration_s=1.0, show_progress=False, context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (talker, listener, runner):
        executor.add_node(node)
    try:
        talker.create_publisher(String, "/gate/ok", 10)
        listener.create_subscription(String, "/gate/ok", lambda m: None, 10)
        assert spin_until(executor, lambda: runner.count_subscribers("/gate/ok") == 1)
        assert runner.incompatible() == []
        best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        talker.create_publisher(String, "/gate/bad", best_effort)
        listener.create_subscription(String, "/gate/bad", lambda m: None, 10)  # reliable
        assert spin_until(executor, lambda: bool(runner.incompatible()))
        (problem,) = runner.incompatible()
        assert problem.startswith("/gate/bad: 'listener' cannot receive from 'talker'")
        assert "Best effort publisher and reliable subscription" in problem
    finally:
        runner.close()
        for node in (talker, listener, runner):
            node.destroy_node()
