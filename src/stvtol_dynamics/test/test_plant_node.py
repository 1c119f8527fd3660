"""The ``plant`` node over real DDS: lockstep protocol, timeouts, bad inputs, parameters."""

import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Imu, JointState

from stvtol_common.node import first_run_finished
from stvtol_common.qos import lockstep_qos
from stvtol_common.timing import TickClock, stamp_to_nanoseconds
from stvtol_dynamics.plant_node import PlantNode

pytestmark = pytest.mark.ros
NAMES = ["left_servo", "right_servo", "left_motor", "right_motor"]
CLOCK = TickClock(200.0)


class Commander(Node):
    """Answers each ground-truth tick with a command built by ``make_command(tick)``.

    ``make_command`` returns a JointState (stamped by this node with the tick's stamp), or None
    to stay silent. Also answers a lumped-disturbance topic when ``lumped`` is given: a
    (d_u, d_w, d_q) triple for every tick, or a function of the tick returning one.
    """

    def __init__(self, context, make_command, lumped=None):
        super().__init__("commander", context=context)
        self.make_command = make_command
        self.lumped = lumped
        self.odom_stamps = []
        self.disturbances = []
        self.imu_count = 0
        self.statuses = []
        self.command_pub = self.create_publisher(JointState, "/stvtol/actuators/command",
                                                 lockstep_qos())
        self.lumped_pub = self.create_publisher(AccelStamped, "/test/lumped", lockstep_qos())
        self.create_subscription(Odometry, "/stvtol/ground_truth/odom", self.on_odom,
                                 lockstep_qos())
        self.create_subscription(AccelStamped, "/stvtol/ground_truth/disturbance",
                                 self.disturbances.append, lockstep_qos())
        self.create_subscription(Imu, "/stvtol/imu", lambda _m: self._count_imu(),
                                 lockstep_qos())
        self.create_subscription(DiagnosticArray, "/stvtol/plant/status", self.statuses.append,
                                 lockstep_qos())
        self.last_odom = None

    def _count_imu(self):
        self.imu_count += 1

    def on_odom(self, message):
        self.last_odom = message
        tick = CLOCK.tick_of(message.header.stamp)
        self.odom_stamps.append(stamp_to_nanoseconds(message.header.stamp))
        if self.lumped is not None:
            out = AccelStamped()
            out.header.stamp = message.header.stamp
            sample = self.lumped(tick) if callable(self.lumped) else self.lumped
            out.accel.linear.x, out.accel.linear.z, out.accel.angular.y = sample
            self.lumped_pub.publish(out)
        command = self.make_command(tick)
        if command is not None:
            command.header.stamp = message.header.stamp
            self.command_pub.publish(command)

    def status_value(self, key):
        return int({kv.key: kv.value for kv in self.statuses[-1].status[0].values}[key])


def trim_command(plant):
    deflection, _, throttle, _ = plant.last_command
    return lambda tick: JointState(name=NAMES, position=[deflection, deflection, throttle,
                                                         throttle])


def run_until_finished(executor, seconds=20.0):
    deadline = time.monotonic() + seconds
    nodes = executor.get_nodes()
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
        # StvtolNode stores the plant's RunFinished instead of raising it into the executor.
        finished = first_run_finished(nodes)
        if finished is not None:
            # The plant waited for acknowledgements; deliver what is queued on our side.
            for _ in range(20):
                executor.spin_once(timeout_sec=0.01)
            return finished
    raise AssertionError("the plant did not finish in time")


def make_plant(context, **overrides):
    parameters = {"duration_s": 0.25, "input_timeout_s": 2.0, "start_timeout_s": 10.0,
                  **overrides}
    return PlantNode(context=context, parameter_overrides=[
        Parameter(k, value=v) for k, v in parameters.items()])


def spin_pair(context, plant, commander):
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(plant)
    executor.add_node(commander)
    try:
        return run_until_finished(executor)
    finally:
        executor.remove_node(plant)
        executor.remove_node(commander)
        plant.destroy_node()
        commander.destroy_node()


def test_lockstep_run_publishes_exactly_one_sample_per_tick(ros_context):
    plant = make_plant(ros_context, wait_for_subscribers=["/stvtol/ground_truth/odom",
                                                          "/stvtol/imu"])
    commander = Commander(ros_context, trim_command(plant))
    finished = spin_pair(ros_context, plant, commander)
    assert finished.status == 0 and "50 ticks" in finished.reason
    assert commander.odom_stamps == [k * CLOCK.period_ns for k in range(50)]
    # Disturbances go out after each tick's inputs: all 50 arrive by the end, none extra.
    assert len(commander.disturbances) == 50
    assert commander.imu_count == 50
    # Holding the trim: the vehicle stays put and the disturbance truth stays ~0.
    position = commander.last_odom.pose.pose.position
    assert math.hypot(position.x, position.z) < 1e-6
    assert max(abs(d.accel.linear.z) for d in commander.disturbances) < 1e-6


def test_injected_lumped_disturbance_appears_in_ground_truth(ros_context):
    injected = (0.3, -0.4, 1.5)  # d_u, d_w, d_q
    plant = make_plant(ros_context, wind_lumped_topics=["/test/lumped"])
    commander = Commander(ros_context, trim_command(plant), lumped=injected)
    finished = spin_pair(ros_context, plant, commander)
    assert finished.status == 0
    measured = np.array([[d.accel.linear.x, d.accel.linear.z, d.accel.angular.y]
                         for d in commander.disturbances])
    # Actuators sit on the trim command, so the truth equals the injection (motion from the
    # injection itself changes aero a little over 0.25 s: stated tolerance 2 %).
    np.testing.assert_allclose(measured[0], injected, atol=1e-9)
    np.testing.assert_allclose(measured, np.tile(injected, (50, 1)), rtol=0.02, atol=0.02)
    assert commander.last_odom.twist.twist.angular.y > 0.2  # d_q really acted


def test_bad_wind_samples_are_rejected_the_last_valid_one_held_and_counted(ros_context):
    first, second = (0.3, -0.4, 1.5), (0.2, -0.2, 0.5)  # d_u, d_w, d_q

    def lumped(tick):
        if tick == 5:
            return (math.nan, 0.0, 0.0)  # non-finite
        if tick == 8:
            return (0.0, 0.0, 500.0)  # beyond max_lumped_disturbance (200)
        return first if tick < 6 else second

    plant = make_plant(ros_context, wind_lumped_topics=["/test/lumped"])
    commander = Commander(ros_context, trim_command(plant), lumped=lumped)
    finished = spin_pair(ros_context, plant, commander)
    assert finished.status == 0  # the run survives the bad samples
    assert commander.status_value("wind_rejected") == 2
    measured = np.array([[d.accel.linear.x, d.accel.linear.z, d.accel.angular.y]
                         for d in commander.disturbances])
    assert np.all(np.isfinite(measured))
    # Tick 5 holds tick 4's sample, tick 8 tick 7's (stated tolerance 0.02: the injection's own
    # motion changes the aerodynamics a little, as in the test above).
    np.testing.assert_allclose(measured[5], first, atol=0.02)
    np.testing.assert_allclose(measured[8], second, atol=0.02)
    np.testing.assert_allclose(measured[9], second, atol=0.02)


def test_missing_command_ends_the_run_naming_topic_and_tick(ros_context):
    plant = make_plant(ros_context, input_timeout_s=0.5)
    commander = Commander(ros_context, lambda tick: None if tick == 3 else
                          trim_command(plant)(tick))
    finished = spin_pair(ros_context, plant, commander)
    assert finished.status == 1
    assert "/stvtol/actuators/command" in finished.reason
    assert "tick 3" in finished.reason and "t=0.015 s" in finished.reason


def test_unconnected_wind_topic_is_named_at_start(ros_context):
    plant = make_plant(ros_context, start_timeout_s=0.5,
                       wind_velocity_topics=["/wind/nobody/velocity"])
    commander = Commander(ros_context, trim_command(plant))
    finished = spin_pair(ros_context, plant, commander)
    assert finished.status == 1
    assert "/wind/nobody/velocity (no publisher)" in finished.reason


def test_bad_commands_are_rejected_or_clamped_and_counted(ros_context):
    plant = make_plant(ros_context)
    good = trim_command(plant)

    def command(tick):
        if tick == 5:
            return JointState(name=NAMES, position=[float("nan"), 0.0, 0.5, 0.5])
        if tick == 6:
            return JointState(name=NAMES[:3], position=[0.0, 0.0, 0.5])
        if tick == 7:
            return JointState(name=NAMES, position=[0.0, 0.0, 1.7, float("inf")])
        if tick == 8:
            message = good(tick)
            message.position[2] = 1.5  # out of range: clamped to 1
            return message
        return good(tick)

    commander = Commander(ros_context, command)
    finished = spin_pair(ros_context, plant, commander)
    assert finished.status == 0  # the run survives: rejected ticks held the last command
    assert commander.status_value("commands_rejected") == 3
    assert commander.status_value("commands_clamped") == 1
    position = commander.last_odom.pose.pose.position
    assert all(math.isfinite(v) for v in (position.x, position.z))
    assert abs(position.z) < 0.01  # NaN never integrated; the clamped tick nudged it only


def test_persistent_bad_commands_end_the_run(ros_context):
    plant = make_plant(ros_context, max_consecutive_rejections=4)
    commander = Commander(ros_context, lambda tick: JointState(name=NAMES,
                                                               position=[math.nan] * 4))
    finished = spin_pair(ros_context, plant, commander)
    assert finished.status == 1 and "5 consecutive commands rejected" in finished.reason


def test_divergence_ends_the_run_with_the_reason(ros_context):
    plant = make_plant(ros_context, duration_s=5.0, ground_z_m=0.5)
    commander = Commander(ros_context, lambda tick: JointState(name=NAMES, position=[0.0] * 4))
    finished = spin_pair(ros_context, plant, commander)
    assert finished.status == 1 and "ground impact" in finished.reason


def test_invalid_parameters_are_refused(ros_context):
    with pytest.raises(ValueError, match="not an integer multiple"):
        make_plant(ros_context, physics_rate_hz=1100.0)
    with pytest.raises(ValueError, match="'mode' = 'fast' is not one of"):
        make_plant(ros_context, mode="fast")
    plant = make_plant(ros_context)
    result: SetParametersResult = plant.set_parameters(
        [Parameter("input_timeout_s", value=-1.0)])[0]
    assert not result.successful and "input_timeout_s" in result.reason
    result = plant.set_parameters([Parameter("model", value="6dof")])[0]
    assert not result.successful and "read-only" in result.reason
    assert plant.set_parameters([Parameter("input_timeout_s", value=3.0)])[0].successful
    plant.destroy_node()


def test_realtime_command_timeout_triggers_failsafe(ros_context):
    plant = make_plant(ros_context, mode="realtime", duration_s=0.3, command_timeout_s=0.05,
                       wait_for_subscribers=[""])
    commander = Commander(ros_context, lambda tick: None)
    finished = spin_pair(ros_context, plant, commander)
    assert finished.status == 0
    assert commander.status_value("failsafe_activations") >= 1
    # Motors off: the vehicle has started to fall (NED z grows).
    assert commander.last_odom.pose.pose.position.z > 0.0


def test_params_file_from_config_is_accepted(ros_context):
    from stvtol_dynamics.parameters import default_vehicle_file

    config = default_vehicle_file().parent / "plant.yaml"
    plant = PlantNode(context=ros_context, cli_args=["--ros-args", "--params-file", str(config)])
    assert plant.config["mode"] == "lockstep" and plant.velocity_topics == []
    assert plant.total_ticks == 2000
    plant.destroy_node()


def test_wrong_params_file_is_refused_with_the_key(ros_context, tmp_path):
    bad = tmp_path / "plant.yaml"
    bad.write_text("plant:\n  ros__parameters:\n    control_rate_hz: 5000.0\n")
    with pytest.raises(ValueError, match="control_rate_hz"):
        PlantNode(context=ros_context, cli_args=["--ros-args", "--params-file", str(bad)])
    bad.write_text("plant:\n  ros__parameters:\n    duration_s: fast\n")
    with pytest.raises(ValueError, match="duration_s"):
        PlantNode(context=ros_context, cli_args=["--ros-args", "--params-file", str(bad)])
    vehicle = tmp_path / "vehicle.yaml"
    vehicle.write_text("mass: {value: 0.359, unit: kg, source: paper}\n")
    with pytest.raises(ValueError, match="missing parameter"):
        make_plant(ros_context, vehicle_file=str(vehicle))


def test_plant_waits_for_the_run_info_when_asked(ros_context):
    from std_msgs.msg import String

    from stvtol_common.qos import latched_qos

    plant = make_plant(ros_context, wait_for_run_info=True, start_timeout_s=0.6)
    commander = Commander(ros_context, trim_command(plant))
    finished = spin_pair(ros_context, plant, commander)
    assert finished.status == 1 and "/stvtol/run/info (not yet published)" in finished.reason
    assert commander.odom_stamps == []  # no tick went out

    plant = make_plant(ros_context, wait_for_run_info=True)
    commander = Commander(ros_context, trim_command(plant))
    runner = Node("runner", context=ros_context)
    info = runner.create_publisher(String, "/stvtol/run/info", latched_qos())
    info.publish(String(data="scenario: test"))  # latched: reaches the plant whenever it joins
    try:
        finished = spin_pair(ros_context, plant, commander)
    finally:
        runner.destroy_node()
    assert finished.status == 0 and plant.run_info == "scenario: test"
    assert len(commander.odom_stamps) == 50


def test_tick_zero_inputs_are_timed_from_tick_zero_not_from_the_start(ros_context):
    # The start gate (here: the run info, published 1.5 s late) may take longer than the input
    # timeout; tick 0's inputs are only overdue input_timeout_s after tick 0 went out. Tick 0 is
    # answered 0.3 s late, as a graph's first samples are (they wait for their readers).
    from std_msgs.msg import String

    from stvtol_common.qos import latched_qos

    plant = make_plant(ros_context, wait_for_run_info=True, input_timeout_s=1.0)
    trim = trim_command(plant)
    commander = Commander(ros_context, lambda tick: None if tick == 0 else trim(tick))
    runner = Node("runner", context=ros_context)
    info = runner.create_publisher(String, "/stvtol/run/info", latched_qos())
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(plant)
    executor.add_node(commander)

    def spin_for(seconds: float) -> None:
        until = time.monotonic() + seconds
        while time.monotonic() < until:
            executor.spin_once(timeout_sec=0.02)

    try:
        spin_for(1.5)
        assert commander.odom_stamps == []  # still held at the gate
        info.publish(String(data="scenario: late"))
        deadline = time.monotonic() + 10.0
        while not commander.odom_stamps and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
        spin_for(0.3)
        assert first_run_finished([plant]) is None, first_run_finished([plant]).reason
        command = trim(0)
        command.header.stamp = CLOCK.stamp(0)
        commander.command_pub.publish(command)
        finished = run_until_finished(executor)
    finally:
        executor.remove_node(plant)
        executor.remove_node(commander)
        plant.destroy_node()
        commander.destroy_node()
        runner.destroy_node()
    assert finished.status == 0, finished.reason
    assert len(commander.odom_stamps) == 50


def test_crossing_the_wind_wall_ends_the_run_with_that_outcome(ros_context):
    from stvtol_dynamics.simulator import Outcome

    # A lumped d_u of +4 m/s² pushes the trimmed vehicle north into a wall 5 cm away.
    plant = make_plant(ros_context, duration_s=2.0, wind_lumped_topics=["/test/lumped"],
                       wind_wall=True, wind_wall_x_m=0.05)
    commander = Commander(ros_context, trim_command(plant), lumped=(4.0, 0.0, 0.0))
    finished = spin_pair(ros_context, plant, commander)
    assert finished.status == 1
    assert finished.reason.startswith("plant: run stopped, hit the wind wall at t=")
    assert "past the wall plane at x=0.05 m" in finished.reason
    assert Outcome.of_reason(finished.reason, finished.status) is Outcome.HIT_WIND_WALL
    final = commander.statuses[-1].status[0]
    values = {kv.key: kv.value for kv in final.values}
    assert final.level == DiagnosticStatus.ERROR and values["outcome"] == "hit the wind wall"
    assert final.message.startswith("hit the wind wall")
    # It stopped at the wall: about 0.16 s of 4 m/s² (½·4·t² = 0.05 m), not at the duration.
    assert len(commander.odom_stamps) < 60


def test_wind_wall_parameters_are_range_checked_and_read_only(ros_context):
    with pytest.raises(ValueError, match="wind_wall_azimuth_deg"):
        make_plant(ros_context, wind_wall=True, wind_wall_azimuth_deg=400.0)
    with pytest.raises(ValueError, match="wind_wall_x_m"):
        make_plant(ros_context, wind_wall=True, wind_wall_x_m=float("nan"))
    plant = make_plant(ros_context, wind_wall=True, wind_wall_x_m=1.5,
                       wind_wall_azimuth_deg=30.0)
    assert plant.simulator.limits.wall.describe() == (
        "the wall plane 1.5 m from the origin at azimuth 30°")
    for name, value in (("wind_wall_x_m", 3.0), ("wind_wall", False)):
        result = plant.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful and "read-only" in result.reason
    plant.destroy_node()
    assert make_plant(ros_context).simulator.limits.wall is None  # no FAWG, no wall
