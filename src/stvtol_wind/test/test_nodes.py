"""dryden and fawg nodes over real DDS with an rclpy executor: one answer per lockstep tick
stamped like the tick, same seed → identical series, services, bad inputs, bad parameters."""

import math
import time

import numpy as np
import pytest
from geometry_msgs.msg import AccelStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float32MultiArray
from std_srvs.srv import Trigger

from stvtol_common.params import ParameterError
from stvtol_common.qos import lockstep_qos
from stvtol_common.timing import TickClock, stamp_to_nanoseconds
from stvtol_wind.dryden_node import DrydenNode
from stvtol_wind.fawg_node import FawgNode
from stvtol_wind.lumped import LumpedDryden, LumpedDrydenParameters

pytestmark = pytest.mark.ros
CLOCK = TickClock(200.0)
DEADLINE_S = 8.0


class FakePlant:
    """Publishes ground-truth ticks and waits for the wind answer of each (lockstep)."""

    def __init__(self, context, wind_topic, wind_type):
        self.node = Node("fake_plant", context=context)
        self.odom = self.node.create_publisher(Odometry, "/stvtol/ground_truth/odom",
                                               lockstep_qos())
        self.answers = []
        self.commands = []
        self.wind = self.node.create_subscription(wind_type, wind_topic, self.answers.append,
                                                  lockstep_qos())
        self.node.create_subscription(Float32MultiArray, "/fawg/fan_command",
                                      self.commands.append, lockstep_qos())

    def spin_until(self, executor, condition):
        deadline = time.monotonic() + DEADLINE_S
        while not condition():
            assert time.monotonic() < deadline, "timed out waiting for the wind node"
            executor.spin_once(timeout_sec=0.05)

    def run(self, executor, ticks, state=lambda k: ((0.0, 0.0, -2.0), (0.0, 0.0, 0.0)), first=0):
        self.spin_until(executor, lambda: self.odom.get_subscription_count() >= 1
                        and self.wind.get_publisher_count() >= 1)
        for k in range(first, first + ticks):
            position, velocity = state(k)
            expected = len(self.answers) + 1
            self.odom.publish(odometry(k, position, velocity))
            self.spin_until(executor, lambda expected=expected: len(self.answers) >= expected)


HOVER_QUATERNION = (0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4))  # θ = π/2


def odometry(k, position, velocity, quaternion=HOVER_QUATERNION):
    message = Odometry()
    message.header.stamp = CLOCK.stamp(k)
    message.header.frame_id = "map_ned"
    message.child_frame_id = "base_link_frd"
    p = message.pose.pose.position
    p.x, p.y, p.z = position
    o = message.pose.pose.orientation
    o.x, o.y, o.z, o.w = quaternion
    v = message.twist.twist.linear
    v.x, v.y, v.z = velocity
    return message


def run_node(context, node_class, overrides, topic, message_type, ticks, **kwargs):
    node = node_class(context=context, parameter_overrides=overrides)
    plant = FakePlant(context, topic, message_type)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(plant.node)
    try:
        plant.run(executor, ticks, **kwargs)
        return node, plant, executor
    except BaseException:
        node.destroy_node()
        plant.node.destroy_node()
        raise


def finish(node, plant):
    node.destroy_node()
    plant.node.destroy_node()


def vectors(answers):
    return np.array([[m.vector.x, m.vector.y, m.vector.z] for m in answers])


def test_dryden_answers_every_tick_with_its_stamp_and_same_seed_repeats(ros_context):
    series = []
    for seed in (3, 3, 4):
        node, plant, _ = run_node(ros_context, DrydenNode, [Parameter("seed", value=seed)],
                                  "/wind/dryden/velocity", Vector3Stamped, ticks=40)
        stamps = [stamp_to_nanoseconds(m.header.stamp) for m in plant.answers]
        assert stamps == [CLOCK.period_ns * k for k in range(40)]
        assert all(m.header.frame_id == "map_ned" for m in plant.answers)
        series.append(vectors(plant.answers))
        assert node.samples_published == 40
        finish(node, plant)
    np.testing.assert_array_equal(series[0], series[1])
    assert not np.allclose(series[0], series[2])
    assert np.all(np.isfinite(series[0])) and np.std(series[0][:, 0]) > 0.0


def test_dryden_lumped_mode_matches_the_core(ros_context):
    overrides = [Parameter("mode", value="lumped"), Parameter("seed", value=9),
                 Parameter("sigma_q", value=2.0), Parameter("length_q", value=4.0)]
    node, plant, _ = run_node(ros_context, DrydenNode, overrides, "/wind/dryden/lumped",
                              AccelStamped, ticks=30)
    got = np.array([[m.accel.angular.y, m.accel.linear.z] for m in plant.answers])
    assert all(m.accel.linear.x == 0.0 for m in plant.answers)
    core = LumpedDryden(LumpedDrydenParameters(sigma_q=2.0, length_q=4.0), 9)
    expected = [core.value.copy()] + [core.step(CLOCK.period_s).copy() for _ in range(29)]
    np.testing.assert_allclose(got, np.array(expected), rtol=1e-12)
    finish(node, plant)


def test_dryden_bad_state_and_repeated_tick_are_counted_and_answered(ros_context):
    node, plant, executor = run_node(ros_context, DrydenNode, [], "/wind/dryden/velocity",
                                     Vector3Stamped, ticks=3)
    plant.odom.publish(odometry(3, (math.nan, 0.0, -2.0), (0.0, 0.0, 0.0)))
    plant.spin_until(executor, lambda: len(plant.answers) >= 4)
    plant.odom.publish(odometry(3, (0.0, 0.0, -2.0), (0.0, 0.0, 0.0)))  # same tick again
    plant.spin_until(executor, lambda: len(plant.answers) >= 5)
    assert node.fault_counts["invalid_state"] == 1
    assert node.fault_counts["duplicate_tick"] == 1
    assert np.all(np.isfinite(vectors(plant.answers)))
    np.testing.assert_array_equal(vectors(plant.answers[3:4]), vectors(plant.answers[4:5]))
    finish(node, plant)


def test_fawg_answers_every_tick_and_commands_at_10_hz(ros_context):
    overrides = [Parameter("profile", value="paper")]
    # 2 s of sim time: 401 ticks, positioned 0.5 m in front of the wall centre
    state = lambda k: ((1.0, 0.0, -1.0), (0.0, 0.0, 0.0))  # noqa: E731
    node, plant, executor = run_node(ros_context, FawgNode, overrides, "/wind/fawg/velocity",
                                     Vector3Stamped, ticks=401, state=state)
    plant.spin_until(executor, lambda: len(plant.commands) >= 21)
    stamps = [stamp_to_nanoseconds(m.header.stamp) for m in plant.answers]
    assert stamps == [CLOCK.period_ns * k for k in range(401)]
    assert len(plant.commands) == node.commands_published == 21
    layout = plant.commands[0].layout
    assert [d.label for d in layout.dim] == ["fan_row_bottom_to_top", "fan_col_west_to_east"]
    assert [d.size for d in layout.dim] == [12, 12] and len(plant.commands[0].data) == 144
    assert all(value == 0.0 for value in plant.commands[0].data)  # first layer: 0 m/s
    finish(node, plant)


def test_fawg_start_stop_services(ros_context):
    overrides = [Parameter("profile", value="paper"), Parameter("autostart", value=False)]
    node, plant, executor = run_node(ros_context, FawgNode, overrides, "/wind/fawg/velocity",
                                     Vector3Stamped, ticks=2)
    client = plant.node.create_client(Trigger, "/fawg/start")
    plant.spin_until(executor, client.service_is_ready)
    future = client.call_async(Trigger.Request())
    plant.spin_until(executor, future.done)
    assert future.result().success and "paper" in future.result().message
    plant.run(executor, 1, first=2)
    assert node._generator.running and node._generator.start_ns == 2 * CLOCK.period_ns
    stop = plant.node.create_client(Trigger, "/fawg/stop")
    plant.spin_until(executor, stop.service_is_ready)
    future = stop.call_async(Trigger.Request())
    plant.spin_until(executor, future.done)
    plant.run(executor, 1, first=3)
    assert future.result().success and not node._generator.running
    finish(node, plant)


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        ([Parameter("sigma_w", value=-1.0)], "sigma_w"),
        ([Parameter("length_q", value=0.0)], "length_q"),
        ([Parameter("wind_speed_20ft", value=-3.0)], "wind_speed_20ft"),
        ([Parameter("mode", value="gusty")], "mode"),
    ],
)
def test_dryden_refuses_invalid_parameters(ros_context, overrides, key):
    with pytest.raises(ParameterError, match=key):
        DrydenNode(context=ros_context, parameter_overrides=overrides)


def test_fawg_refuses_a_malformed_profile_file(ros_context, tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("envelope: [{type: ramp, start: 0.0, to: 3.0}]\n")
    with pytest.raises(ParameterError, match=r"broken.yaml: envelope\[0\]: missing"):
        FawgNode(context=ros_context, parameter_overrides=[Parameter("profile", value=str(path))])


def test_dryden_refuses_a_runtime_change_with_the_reason(ros_context):
    node = DrydenNode(context=ros_context)
    result = node.set_parameters([Parameter("sigma_q", value=-2.0)])[0]
    assert not result.successful and "sigma_q" in result.reason
    assert node.set_parameters([Parameter("wind_speed_20ft", value=8.0)])[0].successful
    assert node._dryden.parameters.wind_speed_20ft == 8.0
    node.destroy_node()


def test_dryden_real_time_mode_publishes_on_its_timer(ros_context):
    overrides = [Parameter("mode", value="lumped"), Parameter("lockstep", value=False),
                 Parameter("rate_hz", value=50.0)]
    node = DrydenNode(context=ros_context, parameter_overrides=overrides)
    plant = FakePlant(ros_context, "/wind/dryden/lumped", AccelStamped)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    executor.add_node(plant.node)
    plant.spin_until(executor, lambda: len(plant.answers) >= 5)  # no odometry needed
    stamps = [stamp_to_nanoseconds(m.header.stamp) for m in plant.answers]
    assert all(b > a for a, b in zip(stamps, stamps[1:], strict=False))
    finish(node, plant)


def test_an_undecodable_state_sample_is_dropped_and_shown_in_the_status(ros_context):
    """A truncated ground-truth sample gets no answer, is counted per topic and appears in the
    node's diagnostics array (with WARN); the next ticks are answered as usual."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.serialization import serialize_message

    node, plant, executor = run_node(
        ros_context, DrydenNode, [Parameter("status_period_ticks", value=2)],
        "/wind/dryden/velocity", Vector3Stamped, ticks=2)
    statuses = []
    plant.node.create_subscription(DiagnosticArray, "/wind/dryden/status", statuses.append, 10)
    plant.spin_until(executor, lambda: plant.node.count_publishers("/wind/dryden/status") >= 1)
    data = serialize_message(odometry(2, (0.0, 0.0, -2.0), (0.0, 0.0, 0.0)))
    plant.odom.publish(data[: len(data) // 3])  # truncated CDR, sent as it is
    plant.run(executor, 4, first=2)
    key = "undecodable /stvtol/ground_truth/odom"

    def reported():
        return [s for array in statuses for s in array.status
                if any(v.key == key for v in s.values)]

    plant.spin_until(executor, lambda: bool(reported()))
    assert node.undecodable_messages == {"/stvtol/ground_truth/odom": 1}
    status = reported()[-1]
    assert {v.key: v.value for v in status.values}[key] == "1"
    assert status.level == DiagnosticStatus.WARN
    assert len(plant.answers) == 6
    finish(node, plant)
