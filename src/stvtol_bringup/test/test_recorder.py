"""recorder node over real DDS: round trip, lockstep counts, discovery, QoS, bad parameters."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from bringup_helpers import TYPESTORE, spin_for, spin_until
from geometry_msgs.msg import AccelStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosbags.rosbag2 import Reader
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64, String

from stvtol_bringup.recorder import Recorder
from stvtol_common.params import ParameterError
from stvtol_common.qos import latched_qos, lockstep_qos, sensor_qos
from stvtol_common.timing import TickClock, stamp_to_nanoseconds

pytestmark = pytest.mark.ros

RUN_INFO = "scenario: unit_test\nseed: 7\nparameters: {observer: scfo}\ncode_version: abc123\n"


def make_recorder(context: object, output: Path, **params: object) -> Recorder:
    overrides = [Parameter("output", value=str(output))]
    overrides += [Parameter(name, value=value) for name, value in params.items()]
    return Recorder(context=context, parameter_overrides=overrides)


def read_rosbags(bag: Path) -> dict[str, list]:
    """topic → decoded messages, read with rosbags (no ROS runtime)."""
    out: dict[str, list] = {}
    with Reader(bag) as reader:
        for connection, _, raw in reader.messages():
            out.setdefault(connection.topic, []).append(
                TYPESTORE.deserialize_cdr(raw, connection.msgtype)
            )
    return out


def test_round_trip_values_with_rosbags_and_mcap_ros2(ros_context, tmp_path):
    bag = tmp_path / "roundtrip"
    recorder = make_recorder(ros_context, bag)
    talker = Node("talker", context=ros_context)
    odom_pub = talker.create_publisher(Odometry, "/stvtol/ground_truth/odom", lockstep_qos())
    cmd_pub = talker.create_publisher(JointState, "/stvtol/actuators/command", lockstep_qos())
    info_pub = talker.create_publisher(String, "/stvtol/run/info", latched_qos())
    info_pub.publish(String(data=RUN_INFO))
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(recorder)
    executor.add_node(talker)
    assert spin_until(executor, lambda: odom_pub.get_subscription_count() > 0
                      and cmd_pub.get_subscription_count() > 0)
    clock = TickClock(200.0)
    for k in range(20):
        odom = Odometry()
        odom.header.stamp = clock.stamp(k)
        odom.header.frame_id = "map_ned"
        odom.child_frame_id = "base_link_frd"
        odom.pose.pose.position.x = 0.25 * k
        odom.pose.pose.position.z = -1.0 - 0.01 * k
        odom.twist.twist.angular.y = -0.5 * k
        odom_pub.publish(odom)
        command = JointState()
        command.header.stamp = clock.stamp(k)
        command.name = ["left_servo", "right_servo", "left_motor", "right_motor"]
        command.position = [0.01 * k, -0.01 * k, 0.5, 0.5 + 0.001 * k]
        cmd_pub.publish(command)
    assert spin_until(executor, lambda: recorder.counts().get("/stvtol/ground_truth/odom") == 20
                      and recorder.counts().get("/stvtol/actuators/command") == 20
                      and recorder.counts().get("/stvtol/run/info") == 1)
    recorder.close()
    for node in (recorder, talker):
        node.destroy_node()

    decoded = read_rosbags(bag)
    odoms = decoded["/stvtol/ground_truth/odom"]
    assert [o.pose.pose.position.x for o in odoms] == [0.25 * k for k in range(20)]
    assert [o.twist.twist.angular.y for o in odoms] == [-0.5 * k for k in range(20)]
    assert [o.header.stamp.nanosec for o in odoms] == [5_000_000 * k for k in range(20)]
    assert odoms[3].child_frame_id == "base_link_frd"
    commands = decoded["/stvtol/actuators/command"]
    assert list(commands[7].name) == ["left_servo", "right_servo", "left_motor", "right_motor"]
    assert list(commands[7].position) == [0.07, -0.07, 0.5, 0.5 + 0.007]
    assert decoded["/stvtol/run/info"][0].data == RUN_INFO

    # The same file through the mcap library's ROS 2 decoder.
    mcap_file = next(bag.glob("*.mcap"))
    via_mcap: dict[str, list] = {}
    with open(mcap_file, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, channel, _, ros_msg in reader.iter_decoded_messages():
            via_mcap.setdefault(channel.topic, []).append(ros_msg)
            assert schema.encoding == "ros2msg"
            assert channel.message_encoding == "cdr"
    assert [o.pose.pose.position.z for o in via_mcap["/stvtol/ground_truth/odom"]] == [
        -1.0 - 0.01 * k for k in range(20)
    ]
    assert list(via_mcap["/stvtol/actuators/command"][19].position) == [
        0.19, -0.19, 0.5, 0.5 + 0.019
    ]
    assert via_mcap["/stvtol/run/info"][0].data == RUN_INFO

    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["version"] == 9 and metadata["storage_identifier"] == "mcap"
    assert metadata["custom_data"]["stvtol/run_info"] == RUN_INFO
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in metadata["topics_with_message_count"]}
    assert counts == {"/stvtol/ground_truth/odom": 20, "/stvtol/actuators/command": 20,
                      "/stvtol/run/info": 1}
    latched = [t for t in metadata["topics_with_message_count"]
               if t["topic_metadata"]["name"] == "/stvtol/run/info"][0]
    assert latched["topic_metadata"]["offered_qos_profiles"][0]["durability"] == "transient_local"


class Stepper(Node):
    """A miniature lockstep plant: publishes tick k, waits for the tick-k command, steps."""

    def __init__(self, ticks: int, **kwargs: object) -> None:
        super().__init__("stepper", **kwargs)
        self.ticks = ticks
        self.clock = TickClock(200.0)
        self.clock_pub = self.create_publisher(Clock, "/clock", lockstep_qos())
        self.odom_pub = self.create_publisher(Odometry, "/stvtol/ground_truth/odom",
                                              lockstep_qos())
        self.dist_pub = self.create_publisher(AccelStamped, "/stvtol/ground_truth/disturbance",
                                              lockstep_qos())
        self.create_subscription(JointState, "/stvtol/actuators/command", self.on_command,
                                 lockstep_qos())
        self.next_tick = 0
        self.started = False

    def publish_tick(self) -> None:
        stamp = self.clock.stamp(self.next_tick)
        self.clock_pub.publish(Clock(clock=stamp))
        odom = Odometry()
        odom.header.stamp = stamp
        odom.pose.pose.position.x = float(self.next_tick)
        self.odom_pub.publish(odom)
        disturbance = AccelStamped()
        disturbance.header.stamp = stamp
        disturbance.accel.angular.y = 0.1 * self.next_tick
        self.dist_pub.publish(disturbance)

    def on_command(self, command: JointState) -> None:
        if self.clock.tick_of(command.header.stamp) != self.next_tick:
            return
        self.next_tick += 1
        if self.next_tick < self.ticks:
            self.publish_tick()


class Responder(Node):
    """The controller's role: answers each state with a command carrying the same stamp."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__("responder", **kwargs)
        self.pub = self.create_publisher(JointState, "/stvtol/actuators/command", lockstep_qos())
        self.create_subscription(Odometry, "/stvtol/ground_truth/odom", self.on_odom,
                                 lockstep_qos())

    def on_odom(self, odom: Odometry) -> None:
        command = JointState()
        command.header.stamp = odom.header.stamp
        command.name = ["left_servo", "right_servo", "left_motor", "right_motor"]
        command.position = [0.0, 0.0, 0.5, 0.5]
        self.pub.publish(command)


def test_lockstep_bag_holds_exactly_one_message_per_topic_per_tick(ros_context, tmp_path):
    ticks = 300
    bag = tmp_path / "lockstep"
    recorder = make_recorder(ros_context, bag)
    stepper = Stepper(ticks, context=ros_context)
    responder = Responder(context=ros_context)
    info = Node("runner", context=ros_context)
    info.create_publisher(String, "/stvtol/run/info", latched_qos()).publish(
        String(data=RUN_INFO))
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (recorder, stepper, responder, info):
        executor.add_node(node)
    # Like the plant: start only when every subscriber (the recorder included) is matched.
    pubs = (stepper.clock_pub, stepper.odom_pub, stepper.dist_pub, responder.pub)
    assert spin_until(executor, lambda: all(p.get_subscription_count() >= 1 for p in pubs)
                      and stepper.odom_pub.get_subscription_count() >= 2)
    stepper.publish_tick()
    assert spin_until(executor, lambda: stepper.next_tick >= ticks, timeout_s=20.0)
    topics = ("/clock", "/stvtol/ground_truth/odom", "/stvtol/ground_truth/disturbance",
              "/stvtol/actuators/command")
    assert spin_until(executor, lambda: all(recorder.counts().get(t, 0) >= ticks for t in topics))
    spin_for(executor, 0.3)  # anything extra (duplicates) would arrive now
    recorder.close()
    for node in (recorder, stepper, responder, info):
        node.destroy_node()

    decoded = read_rosbags(bag)
    expected = [TickClock(200.0).period_ns * k for k in range(ticks)]
    for topic in topics[1:]:
        stamps = [stamp_to_nanoseconds(m.header.stamp) for m in decoded[topic]]
        assert sorted(stamps) == expected, topic
    assert sorted(stamp_to_nanoseconds(m.clock) for m in decoded["/clock"]) == expected
    assert len(decoded["/stvtol/run/info"]) == 1


def test_discovers_topics_under_prefixes_and_follows_best_effort(ros_context, tmp_path):
    bag = tmp_path / "discovery"
    recorder = make_recorder(ros_context, bag, discovery_period_s=0.05)
    talker = Node("talker", context=ros_context)
    extra = talker.create_publisher(Float64, "/stvtol/extra/value", lockstep_qos())
    outside = talker.create_publisher(Float64, "/other/value", lockstep_qos())
    imu = talker.create_publisher(Imu, "/stvtol/imu", sensor_qos())  # best effort
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(recorder)
    executor.add_node(talker)
    assert spin_until(executor, lambda: extra.get_subscription_count() > 0
                      and imu.get_subscription_count() > 0)
    spin_for(executor, 0.2)
    for i in range(10):
        extra.publish(Float64(data=float(i)))
        outside.publish(Float64(data=-1.0))
        sample = Imu()
        sample.angular_velocity.y = 0.5 + i
        imu.publish(sample)
        spin_for(executor, 0.01)
    assert spin_until(executor, lambda: recorder.counts().get("/stvtol/extra/value") == 10
                      and recorder.counts().get("/stvtol/imu", 0) >= 8)
    assert outside.get_subscription_count() == 0
    recorder.close()
    for node in (recorder, talker):
        node.destroy_node()
    decoded = read_rosbags(bag)
    assert [m.data for m in decoded["/stvtol/extra/value"]] == [float(i) for i in range(10)]
    assert "/other/value" not in decoded
    # Best-effort stream recorded (≥ 8 of 10: best effort on loopback may drop; values exact).
    values = [m.angular_velocity.y for m in decoded["/stvtol/imu"]]
    assert set(values) <= {0.5 + i for i in range(10)} and len(values) >= 8


def test_existing_output_directory_is_refused(ros_context, tmp_path):
    occupied = tmp_path / "occupied"
    occupied.mkdir()
    (occupied / "keep.txt").write_text("precious")
    with pytest.raises(ParameterError, match="output.*occupied.*not empty"):
        make_recorder(ros_context, occupied)
    assert (occupied / "keep.txt").read_text() == "precious"


def test_bad_runtime_change_is_refused(ros_context, tmp_path):
    recorder = make_recorder(ros_context, tmp_path / "params")
    result = recorder.set_parameters([Parameter("flush_period_s", value=0.0)])[0]
    assert not result.successful and "flush_period_s" in result.reason
    assert recorder._flush_timer.timer_period_ns == 500_000_000  # unchanged
    result = recorder.set_parameters([Parameter("flush_period_s", value=0.2)])[0]
    assert result.successful
    assert recorder._flush_timer.timer_period_ns == 200_000_000
    result = recorder.set_parameters([Parameter("queue_depth", value=50)])[0]
    assert not result.successful  # read-only
    recorder.close()
    recorder.destroy_node()


def test_status_diagnostics_and_config_file_match_the_parameters(ros_context, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray

    from stvtol_bringup.recorder import SPECS, STATUS_TOPIC

    config = yaml.safe_load((Path(__file__).parents[1] / "config" / "recorder.yaml").read_text())
    values = config["recorder"]["ros__parameters"]
    assert values == {spec.name: spec.default for spec in SPECS}

    recorder = make_recorder(ros_context, tmp_path / "status", status_period_s=0.1,
                             discovery_period_s=0.05)
    watcher = Node("watcher", context=ros_context)
    statuses: list = []
    watcher.create_subscription(DiagnosticArray, STATUS_TOPIC, statuses.append, 10)
    odom_pub = watcher.create_publisher(Odometry, "/stvtol/ground_truth/odom", lockstep_qos())
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(recorder)
    executor.add_node(watcher)
    assert spin_until(executor, lambda: odom_pub.get_subscription_count() > 0)
    for _ in range(5):
        odom_pub.publish(Odometry())
    assert spin_until(executor, lambda: any(
        kv.key == "count /stvtol/ground_truth/odom" and kv.value == "5"
        for array in statuses for kv in array.status[0].values))
    assert STATUS_TOPIC not in recorder.recorded  # its own diagnostics are not recorded
    recorder.close()
    for node in (recorder, watcher):
        node.destroy_node()


def test_contract_topic_published_with_another_type_is_followed(ros_context, tmp_path):
    import os

    import rclpy
    from rclpy.context import Context

    # A second context = a second DDS participant (one participant refuses two types per topic).
    other = Context()
    rclpy.init(context=other, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        recorder = make_recorder(ros_context, tmp_path / "retyped", discovery_period_s=0.05)
        talker = Node("talker", context=other)
        odd = talker.create_publisher(String, "/stvtol/setpoint", lockstep_qos())  # not a pose
        executor = SingleThreadedExecutor(context=ros_context)
        executor.add_node(recorder)
        talker_executor = SingleThreadedExecutor(context=other)
        talker_executor.add_node(talker)

        def both_spun() -> bool:
            talker_executor.spin_once(timeout_sec=0.0)
            return odd.get_subscription_count() > 0

        assert spin_until(executor, both_spun)
        odd.publish(String(data="not a pose"))
        assert spin_until(executor, lambda: recorder.counts().get("/stvtol/setpoint") == 1)
        recorder.close()
        recorder.destroy_node()
        talker.destroy_node()
    finally:
        rclpy.shutdown(context=other)
    assert read_rosbags(tmp_path / "retyped")["/stvtol/setpoint"][0].data == "not a pose"


def test_discovery_inspects_a_topic_again_only_when_its_publishers_change(ros_context, tmp_path):
    # Inspecting publishers (types, QoS) is the costly part of a poll: an unchanged topic is
    # skipped, and a new publisher on it — here a best-effort one — is still followed.
    recorder = make_recorder(ros_context, tmp_path / "inspect", discovery_period_s=10.0)
    talker = Node("talker", context=ros_context)
    reliable = talker.create_publisher(Float64, "/stvtol/extra/value", lockstep_qos())
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(recorder)
    executor.add_node(talker)
    inspected: list[str] = []
    original = recorder.get_publishers_info_by_topic

    def counting(topic: str, *args: object, **kwargs: object) -> object:
        inspected.append(topic)
        return original(topic, *args, **kwargs)

    recorder.get_publishers_info_by_topic = counting

    def discover_until(predicate: object) -> bool:
        def step() -> bool:
            recorder.discover()
            return predicate()
        return spin_until(executor, step)

    assert discover_until(lambda: reliable.get_subscription_count() > 0)
    assert not recorder.recorded["/stvtol/extra/value"].best_effort
    inspected.clear()
    for _ in range(5):
        recorder.discover()
    assert "/stvtol/extra/value" not in inspected  # nothing changed: not inspected again
    talker.create_publisher(Float64, "/stvtol/extra/value", sensor_qos())
    assert discover_until(lambda: recorder.recorded["/stvtol/extra/value"].best_effort)
    assert "/stvtol/extra/value" in inspected
    recorder.close()
    for node in (recorder, talker):
        node.destroy_node()
