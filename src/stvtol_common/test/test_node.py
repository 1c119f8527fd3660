"""StvtolNode: rclpy's Node without the default QoS event handlers (stvtol_common.node)."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator

import pytest
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from std_msgs.msg import String

from stvtol_common.node import StvtolNode
from stvtol_common.qos import lockstep_qos


@contextlib.contextmanager
def _spinning_listener(ros_context, talker: Node, listener: Node) -> Iterator[object]:
    """An executor spinning ``listener`` (the caller spins it); both nodes destroyed after."""
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(listener)
    try:
        yield executor
    finally:
        executor.shutdown()
        talker.destroy_node()
        listener.destroy_node()


def _spin_until(executor, done: Callable[[], bool], seconds: float = 5.0) -> None:
    deadline = time.monotonic() + seconds
    while not done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)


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


@pytest.mark.ros
def test_first_sample_waits_for_the_writer_to_match_a_new_reader(ros_context):
    # Reader and writer created back to back and the sample published at once: a volatile
    # sample sent before the writer has matched the reader would be lost for good.
    talker = StvtolNode("talker", context=ros_context)
    listener = StvtolNode("listener", context=ros_context)
    with _spinning_listener(ros_context, talker, listener) as executor:
        received: list[str] = []
        listener.create_subscription(String, "/first", lambda m: received.append(m.data),
                                     lockstep_qos())
        publisher = talker.create_publisher(String, "/first", lockstep_qos())
        deadline = time.monotonic() + 5.0
        while talker.count_subscribers("/first") < 1 and time.monotonic() < deadline:
            time.sleep(0.001)  # the graph shows the reader; the writer may not have matched it
        publisher.publish(String(data="tick 0"))
        assert publisher.get_subscription_count() == 1
        _spin_until(executor, lambda: bool(received))
        assert received == ["tick 0"]


@pytest.mark.ros
def test_a_sample_that_does_not_decode_is_dropped_counted_and_the_next_one_arrives(ros_context):
    # Per-tick types arrive raw over DDS and are decoded by rosbags (stvtol_common.wire): a
    # truncated payload is refused with the topic, counted, and does not stop the node.
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message

    talker = Node("talker", context=ros_context)
    listener = StvtolNode("listener", context=ros_context)
    with _spinning_listener(ros_context, talker, listener) as executor:
        received = []
        listener.create_subscription(Odometry, "/odom_in", received.append, lockstep_qos())
        publisher = talker.create_publisher(Odometry, "/odom_in", lockstep_qos())
        deadline = time.monotonic() + 5.0
        while publisher.get_subscription_count() < 1 and time.monotonic() < deadline:
            time.sleep(0.01)
        good = Odometry(child_frame_id="base_link_frd")
        good.header.stamp.sec, good.pose.pose.position.z = 3, -1.25
        data = serialize_message(good)
        publisher.publish(data[: len(data) // 3])  # truncated CDR, sent as it is
        publisher.publish(good)
        _spin_until(executor, lambda: bool(received))
        assert listener.undecodable_messages == {"/odom_in": 1}
        assert len(received) == 1
        (message,) = received
        assert (message.header.stamp.sec, message.pose.pose.position.z) == (3, -1.25)
        assert message.child_frame_id == "base_link_frd"


@pytest.mark.ros
def test_first_sample_waits_for_the_readers_the_runner_expects(ros_context):
    # The reader appears 1.5 s after the first publish, past the 1 s the graph count alone
    # would wait: with expected_readers naming it, the sample is held until it has matched.
    import threading

    from rclpy.parameter import Parameter

    talker = StvtolNode("talker", context=ros_context, parameter_overrides=[
        Parameter("expected_readers", Parameter.Type.STRING_ARRAY, ["/late:1", "/other:3"])])
    assert talker.expected_readers() == {"/late": 1, "/other": 3}
    listener = StvtolNode("listener", context=ros_context)
    received: list[str] = []

    def subscribe_late() -> None:
        time.sleep(1.5)
        listener.create_subscription(String, "/late", lambda m: received.append(m.data),
                                     lockstep_qos())

    with _spinning_listener(ros_context, talker, listener) as executor:
        publisher = talker.create_publisher(String, "/late", lockstep_qos())
        thread = threading.Thread(target=subscribe_late)
        thread.start()
        started = time.monotonic()
        publisher.publish(String(data="tick 0"))
        held = time.monotonic() - started
        thread.join()
        assert 1.4 < held < 9.0, held
        _spin_until(executor, lambda: bool(received))
        assert received == ["tick 0"]
        # Without an expected reader the first sample waits for the graph's count only.
        assert StvtolNode("plain", context=ros_context).expected_readers() == {}


@pytest.mark.ros
def test_a_publisher_sends_wire_messages_and_rclpy_messages_alike(ros_context):
    # stvtol_common.wire builders make rosbags objects; a StvtolNode publisher sends their CDR,
    # and a plain rclpy subscriber receives an ordinary message.
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import PoseStamped

    from stvtol_common import wire

    talker = StvtolNode("talker", context=ros_context)
    listener = Node("listener", context=ros_context)
    with _spinning_listener(ros_context, talker, listener) as executor:
        received = []
        listener.create_subscription(PoseStamped, "/pose_out", received.append, lockstep_qos())
        publisher = talker.create_publisher(PoseStamped, "/pose_out", lockstep_qos())
        publisher.publish(wire.pose_stamped(Time(sec=2), "mocap", (1.0, 2.0, 3.0),
                                            (0.0, 0.0, 0.0, 1.0)))
        plain = PoseStamped()
        plain.header.frame_id, plain.pose.position.x = "rclpy", -4.0
        publisher.publish(plain)
        _spin_until(executor, lambda: len(received) >= 2)
        assert [(m.header.frame_id, m.pose.position.x) for m in received] == [
            ("mocap", 1.0), ("rclpy", -4.0)]
        assert (received[0].header.stamp.sec, received[0].pose.position.z) == (2, 3.0)
