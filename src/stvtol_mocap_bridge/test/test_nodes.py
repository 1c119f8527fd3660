"""Node tests over real DDS: a lockstep test plant → mocap_emulator → bridge, bad inputs, params.

The test plant plays docs/design.md §4's plant: at tick k it publishes ``/clock`` = t_k, waits until
the bridge has seen that clock, publishes the tick-k ground truth, and waits until the emulator
has processed tick k and every odometry due for this tick (the capture of tick k − n) is in.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from scipy.spatial.transform import Rotation

from stvtol_common.frames import BASE_LINK_FRD, MAP_NED, pitch_to_quaternion
from stvtol_common.params import ParameterError
from stvtol_common.qos import lockstep_qos
from stvtol_common.timing import TickClock, stamp_to_nanoseconds
from stvtol_mocap_bridge.bridge_node import MocapBridgeNode
from stvtol_mocap_bridge.emulator_node import MocapEmulatorNode
from stvtol_mocap_bridge.mocap_frames import ned_to_mocap

pytestmark = pytest.mark.ros

CLOCK = TickClock(200.0)
SIM = [Parameter("use_sim_time", value=True)]


def overrides(values: dict) -> list[Parameter]:
    return SIM + [Parameter(name, value=value) for name, value in values.items()]


def truth(t: float):
    """Hover manoeuvre: NED position, NED velocity, pitch."""
    position = np.array([0.2 * math.sin(math.pi * t), 0.0, -1.0 + 0.1 * math.sin(2.0 * t)])
    velocity = np.array([0.2 * math.pi * math.cos(math.pi * t), 0.0, 0.2 * math.cos(2.0 * t)])
    return position, velocity, math.pi / 2 + 0.1 * math.sin(3.0 * t)


def status_values(msg: DiagnosticArray) -> dict[str, str]:
    return {kv.key: kv.value for kv in msg.status[0].values}


class TestPlant:
    """Publishes /clock and ground truth per tick; records the bridge's outputs."""

    __test__ = False

    def __init__(self, context) -> None:
        self.node = Node("test_plant", context=context)
        self.clock_pub = self.node.create_publisher(Clock, "/clock", lockstep_qos())
        self.truth_pub = self.node.create_publisher(
            Odometry, "/stvtol/ground_truth/odom", lockstep_qos())
        self.pose_pub = self.node.create_publisher(PoseStamped, "/mocap/stvtol/pose",
                                                   lockstep_qos())
        self.odoms: list[Odometry] = []
        self.statuses: list[DiagnosticArray] = []
        self.node.create_subscription(Odometry, "/stvtol/odom", self.odoms.append, lockstep_qos())
        self.node.create_subscription(DiagnosticArray, "/stvtol/mocap/status",
                                      self.statuses.append, lockstep_qos(100))

    def publish_truth(self, tick: int) -> None:
        position, _, pitch = truth(CLOCK.seconds(tick))
        msg = Odometry()
        msg.header.stamp = CLOCK.stamp(tick)
        msg.header.frame_id = MAP_NED
        msg.child_frame_id = BASE_LINK_FRD
        p = msg.pose.pose.position
        p.x, p.y, p.z = (float(v) for v in position)
        q = msg.pose.pose.orientation
        q.x, q.y, q.z, q.w = (float(v) for v in pitch_to_quaternion(pitch))
        self.truth_pub.publish(msg)

    def publish_clock(self, tick: int) -> None:
        self.clock_pub.publish(Clock(clock=CLOCK.stamp(tick)))


def spin_until(executor: SingleThreadedExecutor, condition, timeout_s: float = 5.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"condition not met within {timeout_s} s")
        executor.spin_once(timeout_sec=0.05)


def run_lockstep(ros_context, emulator_params: dict, bridge_params: dict, ticks: int,
                 delivered) -> tuple[TestPlant, MocapEmulatorNode, MocapBridgeNode]:
    """Run ``ticks`` lockstep ticks; ``delivered(capture_tick)`` says if a capture arrives."""
    emulator = MocapEmulatorNode(context=ros_context,
                                 parameter_overrides=overrides(emulator_params))
    bridge = MocapBridgeNode(context=ros_context, parameter_overrides=overrides(bridge_params))
    plant = TestPlant(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (emulator, bridge, plant.node):
        executor.add_node(node)
    try:
        spin_until(executor, lambda: plant.truth_pub.get_subscription_count() >= 1
                   and plant.clock_pub.get_subscription_count() >= 1
                   and bridge.count_publishers(bridge.pose_topic) >= 1
                   and bridge.count_subscribers("/stvtol/odom") >= 1)
        latency = emulator_params.get("latency_ticks", 0)
        divisor = emulator_params.get("rate_divisor", 1)
        expected = 0
        for k in range(ticks):
            plant.publish_clock(k)
            spin_until(executor, lambda k=k: bridge.clock_ns == k * CLOCK.period_ns)
            plant.publish_truth(k)
            capture = k - latency
            if capture >= 0 and capture % divisor == 0 and delivered(capture):
                expected += 1
            spin_until(executor, lambda k=k, n=expected: emulator.last_tick == k
                       and len(plant.odoms) == n)
        return plant, emulator, bridge
    finally:
        executor.shutdown()


def destroy(*nodes) -> None:
    for node in nodes:
        node.destroy_node()


@pytest.mark.parametrize("frame", ["enu", "yup"])
def test_lockstep_emulator_to_bridge(ros_context, frame):
    latency = 2
    plant, emulator, bridge = run_lockstep(
        ros_context,
        {"mocap_frame": frame, "latency_ticks": latency, "seed": 4},
        {"mocap_frame": frame, "status_period_s": 0.1},
        ticks=160, delivered=lambda capture: True)
    try:
        # One odometry per accepted pose, stamped with the capture time t_{k−n}, in order.
        stamps = [stamp_to_nanoseconds(m.header.stamp) for m in plant.odoms]
        assert stamps == [CLOCK.period_ns * c for c in range(160 - latency)]
        assert emulator.published == bridge.estimator.counters.accepted == len(plant.odoms)
        assert bridge.estimator.counters.rejected == 0
        assert all(m.header.frame_id == MAP_NED and m.child_frame_id == BASE_LINK_FRD
                   for m in plant.odoms)
        velocity_errors = []
        for msg, stamp in zip(plant.odoms, stamps, strict=True):
            position, velocity, pitch = truth(stamp / 1e9)
            p = msg.pose.pose.position
            assert np.linalg.norm([p.x - position[0], p.y - position[1], p.z - position[2]]) \
                < 0.006  # 1 mm noise per axis: 6σ of the 3-D norm
            o = msg.pose.pose.orientation
            measured = Rotation.from_quat([o.x, o.y, o.z, o.w])
            error = (Rotation.from_quat(pitch_to_quaternion(pitch)).inv() * measured).magnitude()
            assert error < 0.012  # 2 mrad noise per axis: 6σ
            if stamp >= 300_000_000:  # after the filter's start-up transient
                body_velocity = measured.inv().apply(velocity)
                v = msg.twist.twist.linear
                velocity_errors.append(np.array([v.x, v.y, v.z]) - body_velocity)
        assert np.sqrt(np.mean(np.square(velocity_errors))) < 0.06
        last = plant.odoms[-1]
        assert last.pose.covariance[0] == pytest.approx(1e-6)
        assert 0.0 < last.twist.covariance[0] < 0.01 and last.twist.covariance[21] > 0.0
        # Diagnostics: OK, the latency is exactly n ticks, the rate 200 Hz.
        values = status_values(plant.statuses[-1])
        assert plant.statuses[-1].status[0].level == DiagnosticStatus.OK
        assert values["state"] == "OK"
        assert float(values["latency_mean_s"]) == pytest.approx(latency * CLOCK.period_s)
        assert float(values["rate_hz"]) == pytest.approx(200.0, rel=1e-6)
        assert values["dropouts"] == "0" and values["rejected"] == "0"
    finally:
        destroy(emulator, bridge, plant.node)


def test_dropout_goes_stale_within_the_bound_and_recovers(ros_context):
    # 100 Hz mocap (divisor 2), one tick of latency, a blackout of the captures in [0.3, 0.6) s.
    timeout_s = 0.05
    plant, emulator, bridge = run_lockstep(
        ros_context,
        {"rate_divisor": 2, "latency_ticks": 1, "dropout_windows_s": [0.3, 0.6], "seed": 1},
        {"expected_rate_hz": 100.0, "stale_timeout_s": timeout_s, "status_period_s": 0.1},
        ticks=200, delivered=lambda capture: not 0.3 <= CLOCK.seconds(capture) < 0.6)
    try:
        events = []  # (status stamp [ns], state) at every change of state
        for msg in plant.statuses:
            state = status_values(msg)["state"]
            if not events or events[-1][1] != state:
                events.append((stamp_to_nanoseconds(msg.header.stamp), state))
        assert [state for _, state in events] == ["STALE", "OK", "STALE", "OK"]
        # Bound: STALE at the first /clock after (last stamp + timeout), i.e. within one tick.
        last_before_gap_ns = 290_000_000  # capture stamp of the last pose before the blackout
        timeout_ns = round(timeout_s * 1e9)
        stale_at_ns = events[2][0]
        assert last_before_gap_ns + timeout_ns < stale_at_ns
        assert stale_at_ns <= last_before_gap_ns + timeout_ns + CLOCK.period_ns
        stale_msg = next(m for m in plant.statuses if status_values(m)["state"] == "STALE"
                         and stamp_to_nanoseconds(m.header.stamp) == stale_at_ns)
        assert stale_msg.status[0].level == DiagnosticStatus.STALE
        assert events[3][0] == 605_000_000  # capture 0.600 s delivered at tick 0.605 s
        values = status_values(plant.statuses[-1])
        # Gap 0.29 → 0.60 s at 100 Hz: 30 captures missing; 0.31 s > reset_gap_s → reset.
        assert values["dropouts"] == "30" and values["gaps"] == "1"
        assert values["resets"] == "2" and values["stale_events"] == "1"
        assert values["recoveries"] == "1"
        assert emulator.dropped == 30 and len(plant.odoms) == emulator.published
    finally:
        destroy(emulator, bridge, plant.node)


def pose_msg(tick: int, position_ned, quaternion_ned=None, raw_quaternion=None) -> PoseStamped:
    p, q = ned_to_mocap(position_ned, pitch_to_quaternion(math.pi / 2)
                        if quaternion_ned is None else quaternion_ned, "enu")
    if raw_quaternion is not None:
        q = raw_quaternion
    msg = PoseStamped()
    msg.header.stamp = CLOCK.stamp(tick)
    msg.header.frame_id = "world"
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in p)
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in q)
    return msg


def test_bad_inputs_are_rejected_counted_and_reported(ros_context):
    bridge = MocapBridgeNode(context=ros_context,
                             parameter_overrides=overrides({"status_period_s": 0.01}))
    plant = TestPlant(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(bridge)
    executor.add_node(plant.node)
    hover = np.array([0.0, 0.0, -1.0])
    nan = float("nan")
    bad = [
        pose_msg(19, hover),  # duplicate stamp
        pose_msg(15, hover),  # out of order
        pose_msg(20, [nan, 0.0, -1.0]),  # NaN position
        pose_msg(20, hover, raw_quaternion=[0.0, 0.0, 0.0, float("inf")]),  # Inf quaternion
        pose_msg(20, hover, raw_quaternion=[0.0, 0.0, 0.0, 2.0]),  # non-unit quaternion
        pose_msg(20, hover + [0.5, 0.0, 0.0]),  # marker swap: 0.5 m in 5 ms
    ]
    try:
        spin_until(executor, lambda: plant.pose_pub.get_subscription_count() >= 1
                   and bridge.count_subscribers("/stvtol/odom") >= 1)
        sequence = [pose_msg(k, hover) for k in range(20)] + bad + [
            pose_msg(k, hover) for k in range(20, 25)]
        clock_tick = 0
        for msg in sequence:  # /clock never goes back, even for the out-of-order sample
            clock_tick = max(clock_tick, stamp_to_nanoseconds(msg.header.stamp) // CLOCK.period_ns)
            plant.publish_clock(clock_tick)
            plant.pose_pub.publish(msg)
        spin_until(executor, lambda: bridge.estimator.counters.received == len(sequence)
                   and len(plant.odoms) == 25)
        plant.publish_clock(40)  # > status_period_s after the last report
        spin_until(executor, lambda: plant.statuses and status_values(
            plant.statuses[-1])["received"] == str(len(sequence)))
        values = status_values(plant.statuses[-1])
        expected = {"duplicate_stamp": "1", "out_of_order": "1", "non_finite": "2",
                    "bad_quaternion": "1", "jump": "1", "rejected": "6", "accepted": "25",
                    "dropouts": "0", "state": "OK"}
        assert {key: values[key] for key in expected} == expected
        assert bridge.odom_published == 25
        levels = [m.status[0].level for m in plant.statuses]
        assert DiagnosticStatus.WARN in levels  # the report after the rejections flags them
        assert stamp_to_nanoseconds(plant.odoms[-1].header.stamp) == 24 * CLOCK.period_ns
    finally:
        executor.shutdown()
        destroy(bridge, plant.node)


def test_emulator_skips_bad_ground_truth(ros_context):
    emulator = MocapEmulatorNode(context=ros_context, parameter_overrides=overrides({}))
    plant = TestPlant(ros_context)
    poses: list[PoseStamped] = []
    plant.node.create_subscription(PoseStamped, "/mocap/stvtol/pose", poses.append,
                                   lockstep_qos())
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(emulator)
    executor.add_node(plant.node)
    try:
        spin_until(executor, lambda: plant.truth_pub.get_subscription_count() >= 1
                   and emulator.count_subscribers("/mocap/stvtol/pose") >= 1)
        plant.publish_truth(0)
        off_grid = Odometry()
        off_grid.header.stamp = CLOCK.stamp(1)
        off_grid.header.stamp.nanosec += 1
        off_grid.pose.pose.orientation.w = 1.0
        plant.truth_pub.publish(off_grid)
        plant.publish_truth(0)  # repeated tick
        not_finite = Odometry()
        not_finite.header.stamp = CLOCK.stamp(2)
        not_finite.pose.pose.position.x = float("nan")
        not_finite.pose.pose.orientation.w = 1.0
        plant.truth_pub.publish(not_finite)
        plant.publish_truth(3)
        spin_until(executor, lambda: emulator.skipped_ground_truth == 3 and len(poses) == 2)
        assert [stamp_to_nanoseconds(p.header.stamp) for p in poses] == [
            0, 3 * CLOCK.period_ns]
        assert all(p.header.frame_id == "world" for p in poses)
    finally:
        executor.shutdown()
        destroy(emulator, plant.node)


def test_emulator_drops_and_counts_an_undecodable_ground_truth_and_takes_the_next(
        ros_context):
    from stvtol_common import wire

    emulator = MocapEmulatorNode(context=ros_context, parameter_overrides=overrides({}))
    published: list[bytes] = []
    emulator._pose_pub.publish = published.append  # no DDS: the callback's output
    (truth,) = [s for s in emulator.subscriptions
                if s.topic_name == "/stvtol/ground_truth/odom"]

    def ground_truth(tick: int) -> bytes:
        return wire.encode(wire.odometry(CLOCK.stamp(tick), MAP_NED, BASE_LINK_FRD,
                                         (0.0, 0.0, -1.0), (0.0, 0.0, 0.0, 1.0), np.zeros(3),
                                         np.zeros(3)))

    try:
        truth.callback(ground_truth(0))
        truth.callback(ground_truth(1)[:60])  # truncated inside the pose
        truth.callback(ground_truth(2))
        assert emulator.undecodable_messages == {"/stvtol/ground_truth/odom": 1}
        assert emulator.skipped_ground_truth == 0
        assert [wire.pose_stamped_fields(data)[0] for data in published] == [
            0, 2 * CLOCK.period_ns]  # latency 0 in these parameters: each capture at once
    finally:
        destroy(emulator)


@pytest.mark.parametrize(
    ("node_class", "values", "message"),
    [
        (MocapBridgeNode, {"mocap_frame": "zup"}, "mocap_frame"),
        (MocapBridgeNode, {"reset_gap_s": 0.005}, "reset_gap_s"),
        (MocapBridgeNode, {"stale_timeout_s": 0.005}, "stale_timeout_s"),
        (MocapBridgeNode, {"max_speed_mps": -3.0}, "max_speed_mps"),
        (MocapEmulatorNode, {"dropout_windows_s": [1.0, 2.0, 3.0]}, "pairs"),
        (MocapEmulatorNode, {"dropout_windows_s": [2.0, 1.0]}, "dropout_windows_s"),
        (MocapEmulatorNode, {"rate_divisor": 0}, "rate_divisor"),
    ],
)
def test_invalid_startup_parameters_raise_naming_the_key(ros_context, node_class, values,
                                                          message):
    with pytest.raises(ParameterError, match=message):
        node_class(context=ros_context, parameter_overrides=overrides(values))


def test_runtime_parameter_changes_are_validated_and_applied(ros_context):
    bridge = MocapBridgeNode(context=ros_context, parameter_overrides=overrides({}))
    try:
        refused = bridge.set_parameters([Parameter("max_speed_mps", value=-1.0)])[0]
        assert not refused.successful and "max_speed_mps" in refused.reason
        refused = bridge.set_parameters([Parameter("reset_gap_s", value=0.002)])[0]
        assert not refused.successful and "reset_gap_s" in refused.reason
        refused = bridge.set_parameters([Parameter("mocap_frame", value="yup")])[0]
        assert not refused.successful  # read-only
        assert bridge.estimator.config.max_speed_mps == 15.0
        accepted = bridge.set_parameters([Parameter("max_speed_mps", value=5.0),
                                          Parameter("stale_timeout_s", value=0.2)])
        assert all(result.successful for result in accepted)
        assert bridge.estimator.config.max_speed_mps == 5.0
        assert bridge.health.stale_timeout_ns == 200_000_000
    finally:
        destroy(bridge)
