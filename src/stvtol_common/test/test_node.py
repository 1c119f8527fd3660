"""StvtolNode: rclpy's Node without the default QoS event handlers (stvtol_common.node)."""

from __future__ import annotations

import pytest
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from std_msgs.msg import String

from stvtol_common.node import StvtolNode
from stvtol_common.qos import lockstep_qos


@pytest.mark.ros
def test_endpoints_carry_no_default_event_handlers(ros_context):
    plain = Node("plain", context=ros_context)
    lean = StvtolNode("lean", context=ros_context)
    try:
        # rclpy's default: handlers (incompatible QoS at least) on every endpoint.
        assert plain.create_publisher(String, "/a", lockstep_qos()).event_handlers
        assert plain.create_subscription(String, "/a", lambda m: None, 10).event_handlers
        assert lean.create_publisher(String, "/a", lockstep_qos()).event_handlers == []
        assert lean.create_subscription(String, "/a", lambda m: None, 10).event_handlers == []
        # The waitables the executor rebuilds into every wait set: the lean node has fewer.
        assert len(list(lean.waitables)) < len(list(plain.waitables))
    finally:
        plain.destroy_node()
        lean.destroy_node()


@pytest.mark.ros
def test_explicit_event_callbacks_are_kept(ros_context):
    lean = StvtolNode("lean", context=ros_context)
    try:
        seen = []
        callbacks = SubscriptionEventCallbacks(incompatible_qos=seen.append)
        subscription = lean.create_subscription(String, "/a", lambda m: None, 10,
                                                event_callbacks=callbacks)
        # The caller's own choice stands (rclpy adds its defaults for the events it left out).
        assert subscription.event_handlers
    finally:
        lean.destroy_node()
