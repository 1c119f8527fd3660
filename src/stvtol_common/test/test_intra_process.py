"""The hand-over between the nodes of one process (stvtol_common.intra_process)."""

from __future__ import annotations

import time

import pytest
from nav_msgs.msg import Odometry
from std_msgs.msg import String

from stvtol_common import wire
from stvtol_common.intra_process import IntraProcess
from stvtol_common.node import StvtolNode
from stvtol_common.qos import lockstep_qos, sensor_qos


def _odometry(stamp_ns: int, x: float) -> object:
    from builtin_interfaces.msg import Time

    stamp = Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)
    return wire.odometry(stamp, "map_ned", "base_link_frd", [x, 0.0, -1.0],
                         [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])


def _spin_until(executor, done, seconds: float = 5.0) -> None:
    deadline = time.monotonic() + seconds
    while not done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)


@pytest.fixture
def group(ros_context):
    """Two nodes of one intra-process group, and an outside node (DDS only); destroyed after."""
    intra = IntraProcess()
    talker = StvtolNode("talker", context=ros_context, intra_process=intra)
    listener = StvtolNode("listener", context=ros_context, intra_process=intra)
    outside = StvtolNode("outside", context=ros_context)
    yield intra, talker, listener, outside
    for node in (talker, listener, outside):
        node.destroy_node()


@pytest.mark.ros
def test_a_topic_published_in_the_process_is_handed_over_without_dds(group, ros_context):
    intra, talker, listener, outside = group
    fields, messages, strings = [], [], []
    odometry = talker.create_publisher(Odometry, "/odom", lockstep_qos())
    text = talker.create_publisher(String, "/text", lockstep_qos())
    listener.create_subscription(Odometry, "/odom", fields.append, lockstep_qos(),
                                 decode=wire.odometry_fields)
    talker.create_subscription(Odometry, "/odom", messages.append, lockstep_qos())
    handle = listener.create_subscription(String, "/text", strings.append, lockstep_qos())
    intra.connect()
    assert intra.dds == [] and not handle.over_dds  # both topics are local
    assert listener.count_subscribers("/odom") == 0  # no DDS reader was made
    odometry.publish(_odometry(5_000_000, 1.25))
    text.publish(String(data="hello"))
    # Delivered at once (published outside any callback), decoded as over DDS.
    assert fields[0][0] == 5_000_000 and fields[0][3][0] == 1.25
    assert messages[0].pose.pose.position.x == 1.25  # the rosbags message, as the node expects
    assert strings == [String(data="hello")]  # a non-raw subscription gets an rclpy message
    # The sample still goes out over DDS to other processes' readers.
    received = []
    outside.create_subscription(Odometry, "/odom", received.append, lockstep_qos(),
                                decode=wire.odometry_fields)
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(outside)
    deadline = time.monotonic() + 10.0
    while not received and time.monotonic() < deadline:
        if odometry.get_subscription_count() >= 1:
            odometry.publish(_odometry(10_000_000, 2.5))
        executor.spin_once(timeout_sec=0.05)
    executor.shutdown()
    assert received and received[0][3][0] == 2.5
    assert len(fields) == len(received) + 1  # every DDS sample was handed over too


@pytest.mark.ros
def test_a_topic_from_outside_is_one_dds_subscription_fanned_out(group, ros_context):
    intra, talker, listener, outside = group
    seen_talker, seen_listener = [], []
    talker.create_subscription(Odometry, "/imu_like", seen_talker.append, sensor_qos(),
                               decode=wire.odometry_fields)
    listener.create_subscription(Odometry, "/imu_like", seen_listener.append, sensor_qos(),
                                 decode=wire.odometry_fields)
    # A reliable subscriber cannot share a best-effort one's reader: it gets its own.
    reliable = []
    listener.create_subscription(Odometry, "/imu_like", reliable.append, lockstep_qos(),
                                 decode=wire.odometry_fields)
    intra.connect()
    assert intra.dds == [("/imu_like", "talker"), ("/imu_like", "listener")]
    publisher = outside.create_publisher(Odometry, "/imu_like", lockstep_qos())
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor(context=ros_context)
    for node in (talker, listener):
        executor.add_node(node)
    deadline = time.monotonic() + 10.0
    while publisher.get_subscription_count() < 2 and time.monotonic() < deadline:
        time.sleep(0.02)
    publisher.publish(_odometry(5_000_000, 3.0))
    _spin_until(executor, lambda: seen_talker and seen_listener and reliable)
    executor.shutdown()
    assert [f[3][0] for f in seen_talker] == [f[3][0] for f in seen_listener] == [3.0]
    assert [f[3][0] for f in reliable] == [3.0]


@pytest.mark.ros
def test_a_sample_published_in_a_callback_is_delivered_after_it_returns(group):
    intra, talker, listener, _ = group
    order = []
    first = talker.create_publisher(String, "/first", lockstep_qos())
    second = listener.create_publisher(String, "/second", lockstep_qos())

    def on_first(message: String) -> None:
        order.append(f"first {message.data} starts")
        second.publish(String(data="from the callback"))
        order.append(f"first {message.data} ends")

    listener.create_subscription(String, "/first", on_first, lockstep_qos())
    talker.create_subscription(String, "/second", lambda m: order.append(m.data),
                               lockstep_qos())
    intra.connect()
    first.publish(String(data="a"))
    assert order == ["first a starts", "first a ends", "from the callback"]


@pytest.mark.ros
def test_a_callback_run_by_the_executor_hands_over_after_it_returns(group, ros_context):
    intra, talker, listener, _ = group
    order = []
    out = talker.create_publisher(String, "/tick", lockstep_qos())

    def on_timer() -> None:
        out.publish(String(data="tick"))
        order.append("timer returns")
        raise_after[0].cancel()

    listener.create_subscription(String, "/tick", lambda m: order.append(m.data),
                                 lockstep_qos())
    intra.connect()
    raise_after = [talker.create_timer(0.01, on_timer)]
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(talker)
    _spin_until(executor, lambda: len(order) >= 2)
    executor.shutdown()
    assert order == ["timer returns", "tick"]


@pytest.mark.ros
def test_a_subscription_after_connect_is_refused(group):
    intra, talker, _, _ = group
    intra.connect()
    with pytest.raises(RuntimeError, match="before IntraProcess.connect"):
        talker.create_subscription(String, "/late", lambda m: None, lockstep_qos())


@pytest.mark.ros
def test_an_undecodable_local_sample_is_dropped_and_counted(group):
    intra, talker, listener, _ = group
    fields = []
    raw = talker.create_publisher(Odometry, "/odom", lockstep_qos())
    listener.create_subscription(Odometry, "/odom", fields.append, lockstep_qos(),
                                 decode=wire.odometry_fields)
    intra.connect()
    raw.publish(b"\x00\x01\x00\x00garbage")
    assert fields == [] and listener.undecodable_messages == {"/odom": 1}


def test_inside_a_callback_only_prompt_topics_are_written_at_once():
    intra = IntraProcess(prompt_topics=frozenset({"/command"}))
    order = []

    def callback() -> None:
        intra.write("/state", lambda: order.append("write /state"))
        intra.write("/command", lambda: order.append("write /command"))
        intra.write("/reference", lambda: order.append("write /reference"))
        order.append("callback returns")

    intra.entry(callback)()
    # The prompt topic at once; the others after the callback, in publication order.
    assert order == ["write /command", "callback returns", "write /state", "write /reference"]
    intra.write("/state", lambda: order.append("outside a callback"))
    assert order[-1] == "outside a callback"  # no callback running: written at once


@pytest.mark.ros
def test_the_prompt_topic_leaves_first_and_every_sample_still_goes_out(ros_context):
    intra = IntraProcess(prompt_topics=frozenset({"/command"}))
    observer = StvtolNode("observer_like", context=ros_context, intra_process=intra)
    controller = StvtolNode("controller_like", context=ros_context, intra_process=intra)
    outside = StvtolNode("outside", context=ros_context)
    state = observer.create_publisher(String, "/state", lockstep_qos())
    command = controller.create_publisher(String, "/command", lockstep_qos())
    controller.create_subscription(
        String, "/state", lambda m: command.publish(String(data=f"command of {m.data}")),
        lockstep_qos())
    intra.connect()
    ticks = iter(range(3))

    def on_tick() -> None:  # the observer's tick: its state, handed to the controller
        tick = next(ticks, None)
        if tick is not None:
            state.publish(String(data=f"tick {tick}"))

    received = []
    for topic in ("/state", "/command"):
        outside.create_dds_subscription(
            String, topic, lambda m, info, t=topic: received.append(
                (info["source_timestamp"], t, m.data)), lockstep_qos())
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor(context=ros_context)
    for node in (observer, controller, outside):
        executor.add_node(node)
    deadline = time.monotonic() + 10.0
    while (state.get_subscription_count() < 1 or command.get_subscription_count() < 1) \
            and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)
    observer.create_timer(0.02, on_tick)
    _spin_until(executor, lambda: len(received) >= 6, 10.0)
    executor.shutdown()
    for node in (observer, controller, outside):
        node.destroy_node()
    by_source = [topic for _, topic, _ in sorted(received)]
    # Each tick: the command (prompt) was written before the state it was computed from.
    assert by_source == ["/command", "/state"] * 3
    assert [data for _, topic, data in sorted(received) if topic == "/command"] == \
        [f"command of tick {k}" for k in range(3)]
