"""Node tests over real DDS: the real plant + observer + controller in lockstep, switching,
refused parameter changes, stale odometry → documented safe output."""

import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped, PoseStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Imu, JointState

from stvtol_common.node import first_run_finished
from stvtol_common.qos import lockstep_qos
from stvtol_common.timing import TickClock, stamp_to_nanoseconds
from stvtol_control.controller_node import ControllerNode
from stvtol_control.observer_node import ObserverNode
from stvtol_control.setpoint_node import SetpointNode
from stvtol_dynamics.plant_node import PlantNode

pytestmark = pytest.mark.ros
CLOCK = TickClock(200.0)
GROUND_TRUTH = "/stvtol/ground_truth/odom"


class Recorder(Node):
    def __init__(self, context):
        super().__init__("recorder", context=context)
        self.states, self.disturbances, self.commands, self.references = [], [], [], []
        self.status = []
        qos = lockstep_qos()
        self.create_subscription(Odometry, "/stvtol/observer/state", self.states.append, qos)
        self.create_subscription(AccelStamped, "/stvtol/observer/disturbance",
                                 self.disturbances.append, qos)
        self.create_subscription(JointState, "/stvtol/actuators/command", self.commands.append,
                                 qos)
        self.create_subscription(Odometry, "/stvtol/controller/reference",
                                 self.references.append, qos)
        self.create_subscription(DiagnosticArray, "/stvtol/controller/status",
                                 self.status.append, qos)


def params(**values):
    return [Parameter(k, value=v) for k, v in values.items()]


def spin(executor, nodes, condition=None, seconds=15.0):
    for node in nodes:
        executor.add_node(node)
    deadline = time.monotonic() + seconds
    finished = None
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
        # StvtolNode stores a callback's RunFinished instead of raising it into the executor.
        finished = first_run_finished(nodes)
        if finished is not None:
            for _ in range(30):
                executor.spin_once(timeout_sec=0.01)
            break
        if condition is not None and condition():
            break
    return finished


def destroy(executor, nodes):
    for node in nodes:
        executor.remove_node(node)
        node.destroy_node()


def ticks(messages):
    return [CLOCK.tick_of(m.header.stamp) for m in messages]


@pytest.mark.parametrize("kind,law", [("scfo", "esmc"), ("lesof", "pid")])
def test_lockstep_loop_one_estimate_and_one_command_per_tick(ros_context, kind, law):
    # The real plant; the observer and controller read the ground-truth odometry (same
    # map_ned/base_link_frd format as the bridge), so no mocap is needed here.
    plant = PlantNode(context=ros_context, parameter_overrides=params(
        duration_s=0.25, input_timeout_s=3.0, start_timeout_s=10.0,
        wait_for_subscribers=[GROUND_TRUTH + ":2", "/stvtol/imu:2"]))
    observer = ObserverNode(context=ros_context, parameter_overrides=params(
        kind=kind, odom_topic=GROUND_TRUTH))
    controller = ControllerNode(context=ros_context, parameter_overrides=params(
        law=law, odom_topic=GROUND_TRUTH))
    recorder = Recorder(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    nodes = [plant, observer, controller, recorder]
    try:
        finished = spin(executor, nodes)
        assert finished is not None and finished.status == 0, finished and finished.reason
        assert ticks(recorder.states) == list(range(50))
        assert ticks(recorder.disturbances) == list(range(50))
        assert ticks(recorder.commands) == list(range(50))
        assert ticks(recorder.references) == list(range(50))
        assert observer.counters["estimates"] == 50
        assert observer.counters["odom_corrections"] == 50  # divisor 1: every tick corrected
        assert controller.counters["safe_output_ticks"] == 0
        # Hovering from the trim: the estimate follows the (ground-truth) pitch to < 1 mrad.
        truth_pitch = plant.simulator.ground_truth().longitudinal[4]
        o = recorder.states[-1].pose.pose.orientation
        estimated_pitch = 2.0 * np.arctan2(o.y, o.w)
        assert abs(estimated_pitch - truth_pitch) < 1e-3
        for message in recorder.commands:
            assert list(message.name) == ["left_servo", "right_servo", "left_motor",
                                          "right_motor"]
            assert all(np.isfinite(message.position))
    finally:
        destroy(executor, nodes)


def test_kind_and_law_switching_and_refused_changes(ros_context):
    observer = ObserverNode(context=ros_context)
    controller = ControllerNode(context=ros_context)
    try:
        assert observer.observer.kind == "scfo"
        # A bandwidth that makes the discrete observer unstable is refused with the reason.
        result = observer.set_parameters([Parameter("omega_o", value=500.0)])[0]
        assert not result.successful and "unstable" in result.reason and "ρ" in result.reason
        assert observer.config["omega_o"] == 30.0  # unchanged
        result = observer.set_parameters([Parameter("kind", value="kalman")])[0]
        assert not result.successful and "not one of" in result.reason
        result = observer.set_parameters([Parameter("control_rate_hz", value=100.0)])[0]
        assert not result.successful and "read-only" in result.reason
        before = observer.observer.z.copy()
        assert observer.set_parameters([Parameter("kind", value="leso")])[0].successful
        assert observer.observer.kind == "leso"
        np.testing.assert_array_equal(observer.observer.z, before[:3])  # estimate taken over
        assert observer.set_parameters([Parameter("omega_o", value=40.0)])[0].successful
        np.testing.assert_allclose(observer.observer.gains[0], [120.0, 4800.0, 64000.0])
        # Controller: to pid works; back to esmc works because an observer publishes.
        assert controller.set_parameters([Parameter("law", value="pid")])[0].successful
        assert controller.core.law == "pid"
        assert controller.set_parameters([Parameter("law", value="esmc")])[0].successful
        assert controller.core.law == "esmc"
    finally:
        observer.destroy_node()
        controller.destroy_node()


def test_esmc_is_refused_without_an_observer(ros_context):
    controller = ControllerNode(context=ros_context, parameter_overrides=params(law="pid"))
    try:
        result = controller.set_parameters([Parameter("law", value="esmc")])[0]
        assert not result.successful and "needs an observer" in result.reason
        assert controller.core.law == "pid"
        result = controller.set_parameters([Parameter("lambda_pitch", value=5.0)])[0]
        assert not result.successful and "read-only" in result.reason
    finally:
        controller.destroy_node()


def test_pid_on_the_observers_w_is_refused_without_an_observer(ros_context):
    controller = ControllerNode(context=ros_context)  # esmc; pid_vertical_rate: observer
    plain = ControllerNode(context=ros_context, parameter_overrides=params(
        pid_vertical_rate="odometry"))
    try:
        result = controller.set_parameters([Parameter("law", value="pid")])[0]
        assert not result.successful and "law 'pid' needs an observer" in result.reason
        assert controller.core.law == "esmc"
        assert plain.set_parameters([Parameter("law", value="pid")])[0].successful
        assert plain.core.law == "pid"
    finally:
        controller.destroy_node()
        plain.destroy_node()


def test_invalid_startup_parameters_raise(ros_context):
    with pytest.raises(ValueError, match="omega_o"):
        ObserverNode(context=ros_context, parameter_overrides=params(omega_o=-3.0))
    with pytest.raises(ValueError, match="unstable"):
        ObserverNode(context=ros_context, parameter_overrides=params(omega_o=900.0))
    with pytest.raises(ValueError, match="law"):
        ControllerNode(context=ros_context, parameter_overrides=params(law="lqr"))


class ImuDriver(Node):
    """Publishes imu ticks 0..n−1 and odometry only for ticks < ``odom_until``."""

    def __init__(self, context, odom_until):
        super().__init__("driver", context=context)
        self.imu_pub = self.create_publisher(Imu, "/stvtol/imu", lockstep_qos())
        self.odom_pub = self.create_publisher(Odometry, "/stvtol/odom", lockstep_qos())
        self.odom_until = odom_until
        self.tick = 0

    def publish_tick(self):
        stamp = CLOCK.stamp(self.tick)
        if self.tick < self.odom_until:
            odom = Odometry()
            odom.header.stamp = stamp
            odom.header.frame_id, odom.child_frame_id = "map_ned", "base_link_frd"
            odom.pose.pose.orientation.y = np.sin(np.radians(87.04) / 2)
            odom.pose.pose.orientation.w = np.cos(np.radians(87.04) / 2)
            self.odom_pub.publish(odom)
        imu = Imu()
        imu.header.stamp = stamp
        self.imu_pub.publish(imu)
        self.tick += 1


def test_stale_odometry_holds_the_last_valid_command(ros_context):
    controller = ControllerNode(context=ros_context, parameter_overrides=params(
        law="pid", pid_vertical_rate="odometry", odom_timeout_s=0.05, odom_wait_timeout_s=0.02))
    driver = ImuDriver(ros_context, odom_until=20)
    recorder = Recorder(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    nodes = [controller, driver, recorder]
    for node in nodes:
        executor.add_node(node)
    try:
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and controller.count_subscribers("/stvtol/imu") == 0:
            executor.spin_once(timeout_sec=0.05)
        while time.monotonic() < deadline and len(recorder.commands) < 60:
            if driver.tick <= len(recorder.commands) + 1 and driver.tick < 60:
                driver.publish_tick()
            executor.spin_once(timeout_sec=0.02)
        assert ticks(recorder.commands) == list(range(60))  # every tick answered once
        # Odometry stops after tick 19; with a 50 ms timeout ticks ≥ 30 are stale.
        assert controller.counters["safe_output_ticks"] == 60 - 30
        last_valid = list(recorder.commands[29].position)
        for message in recorder.commands[30:]:
            assert list(message.position) == last_valid
        assert len(recorder.references) == 30
        assert controller.counters["odom_missing"] == 40  # each waited 20 ms, then went on
        levels = [s.status[0].level for s in recorder.status]
        assert DiagnosticStatus.STALE in levels
        assert "odometry stale" in recorder.status[-1].status[0].message
    finally:
        destroy(executor, nodes)


def test_setpoint_node_publishes_per_clock_tick(ros_context):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock as ClockMessage

    node = SetpointNode(context=ros_context, parameter_overrides=params(
        kind="sine", sine_amplitude_m=0.5, sine_period_s=1.0))
    probe = Node("probe", context=ros_context)
    received = []
    probe.create_subscription(PoseStamped, "/stvtol/setpoint", received.append, lockstep_qos())
    clock_pub = probe.create_publisher(ClockMessage, "/clock", QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE))
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    executor.add_node(probe)
    try:
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and node.count_subscribers("/clock") == 0:
            executor.spin_once(timeout_sec=0.05)
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and probe.count_subscribers("/stvtol/setpoint") < 1:
            executor.spin_once(timeout_sec=0.05)
        clock_pub.publish(ClockMessage(clock=CLOCK.stamp(50)))  # t = 0.25 s: peak of the sine
        while time.monotonic() < deadline and not received:
            executor.spin_once(timeout_sec=0.05)
        assert len(received) == 1
        assert stamp_to_nanoseconds(received[0].header.stamp) == 50 * CLOCK.period_ns
        assert received[0].pose.position.z == pytest.approx(0.5)
        assert received[0].header.frame_id == "map_ned"
    finally:
        destroy(executor, [node, probe])


def test_config_files_start_the_nodes(ros_context):
    import pathlib

    import yaml

    config = pathlib.Path(__file__).resolve().parents[1] / "config"
    for name, cls in (("observer", ObserverNode), ("controller", ControllerNode),
                      ("controller_pid", ControllerNode), ("setpoint", SetpointNode)):
        document = yaml.safe_load((config / f"{name}.yaml").read_text())
        values = next(iter(document.values()))["ros__parameters"]
        values.pop("use_sim_time")
        node = cls(context=ros_context, parameter_overrides=params(**values))
        for key, value in values.items():
            assert node.get_parameter(key).value == value or \
                list(node.get_parameter(key).value) == value
        node.destroy_node()
    from stvtol_control.setpoints import load_waypoints

    times, points, _ = load_waypoints(config / "waypoints_example.yaml")
    assert times == (0.0, 5.0, 10.0, 15.0) and points[1] == (0.0, 0.0, -1.0)


def test_entry_point_reports_a_bad_parameter(capsys):
    from stvtol_control.observer_node import main

    with pytest.raises(SystemExit) as exit_info:
        main(["observer", "--ros-args", "-p", "omega_o:=900.0"])
    assert exit_info.value.code == 1
    assert "unstable" in capsys.readouterr().err


class ObserverDriver(Node):
    """Feeds the observer: imu every tick, odometry on even ticks (divisor 2), the command of
    each tick after its estimate; tick 5's odometry is NaN and tick 7's command is NaN."""

    def __init__(self, context):
        super().__init__("observer_driver", context=context)
        qos = lockstep_qos()
        self.imu_pub = self.create_publisher(Imu, "/stvtol/imu", qos)
        self.odom_pub = self.create_publisher(Odometry, "/stvtol/odom", qos)
        self.command_pub = self.create_publisher(JointState, "/stvtol/actuators/command", qos)
        self.tick = 0

    def publish_tick(self):
        stamp = CLOCK.stamp(self.tick)
        if self.tick % 2 == 0 or self.tick == 5:
            odom = Odometry()
            odom.header.stamp = stamp
            odom.header.frame_id, odom.child_frame_id = "map_ned", "base_link_frd"
            pitch = np.radians(87.04) if self.tick != 5 else float("nan")
            odom.pose.pose.orientation.y = np.sin(pitch / 2)
            odom.pose.pose.orientation.w = np.cos(pitch / 2)
            self.odom_pub.publish(odom)
        imu = Imu()
        imu.header.stamp = stamp
        self.imu_pub.publish(imu)

    def publish_command(self, tick):
        value = float("nan") if tick == 7 else 0.0
        command = JointState(name=["left_servo", "right_servo", "left_motor", "right_motor"],
                             position=[value, 0.0, 0.6, 0.6])
        command.header.stamp = CLOCK.stamp(tick)
        self.command_pub.publish(command)


def test_observer_divisor_bad_odometry_and_bad_command(ros_context):
    observer = ObserverNode(context=ros_context, parameter_overrides=params(
        odom_divisor=2, command_wait_timeout_s=0.05))
    driver = ObserverDriver(ros_context)
    recorder = Recorder(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    nodes = [observer, driver, recorder]
    for node in nodes:
        executor.add_node(node)
    try:
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and (observer.count_subscribers("/stvtol/imu") == 0
                                               or driver.count_subscribers("/stvtol/odom") == 0):
            executor.spin_once(timeout_sec=0.05)
        n = 20
        while time.monotonic() < deadline and len(recorder.states) < n:
            if driver.tick == len(recorder.states) and driver.tick < n:
                if driver.tick > 0:
                    driver.publish_command(driver.tick - 1)
                driver.publish_tick()
                driver.tick += 1
            executor.spin_once(timeout_sec=0.02)
        assert ticks(recorder.states) == list(range(n))  # one estimate per imu tick
        c = observer.counters
        assert c["odom_rejected"] == 1 and c["command_rejected"] == 1
        assert c["odom_corrections"] == n // 2 and c["predict_only"] == n // 2
        assert c["command_missing"] == 1  # tick 8 waited 50 ms for the rejected command 7
        for message in recorder.states:
            assert np.isfinite(message.pose.pose.position.z)
            assert np.isfinite(message.twist.twist.angular.y)
    finally:
        destroy(executor, nodes)


def pitched_odometry(stamp, pitch_deg: float, child_frame_id: str = "base_link_frd") -> Odometry:
    """An Odometry at the origin, stamped ``stamp``, pitched ``pitch_deg`` about body y."""
    odom = Odometry()
    odom.header.stamp = stamp
    odom.child_frame_id = child_frame_id
    odom.pose.pose.orientation.y = np.sin(np.radians(pitch_deg) / 2)
    odom.pose.pose.orientation.w = np.cos(np.radians(pitch_deg) / 2)
    return odom


def test_non_finite_observer_estimate_gives_the_safe_output(ros_context):
    controller = ControllerNode(context=ros_context, parameter_overrides=params(
        law="esmc", esmc_pitch_rate="estimate"))  # the driver publishes no IMU
    probe = Node("estimate_driver", context=ros_context)
    qos = lockstep_qos()
    odom_pub = probe.create_publisher(Odometry, "/stvtol/odom", qos)
    state_pub = probe.create_publisher(Odometry, "/stvtol/observer/state", qos)
    dist_pub = probe.create_publisher(AccelStamped, "/stvtol/observer/disturbance", qos)
    recorder = Recorder(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    nodes = [controller, probe, recorder]
    for node in nodes:
        executor.add_node(node)
    try:
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and (controller.count_publishers("/stvtol/odom") == 0
                                               or probe.count_subscribers("/stvtol/odom") == 0):
            executor.spin_once(timeout_sec=0.05)
        for tick in range(5):
            stamp = CLOCK.stamp(tick)
            odom_pub.publish(pitched_odometry(stamp, 87.0))
            state = Odometry()
            state.header.stamp = stamp
            state.pose.pose.orientation.w = 1.0
            state.pose.pose.position.z = float("nan")
            disturbance = AccelStamped()
            disturbance.header.stamp = stamp
            state_pub.publish(state)
            dist_pub.publish(disturbance)
            target = tick + 1
            while time.monotonic() < deadline and len(recorder.commands) < target:
                executor.spin_once(timeout_sec=0.02)
        assert ticks(recorder.commands) == list(range(5))
        assert controller.counters["safe_output_ticks"] == 5
        assert recorder.references == []  # no reference for ticks without control
        # The held command is the still-air trim (no valid command was ever computed).
        trim = controller.model.trim.command()
        np.testing.assert_allclose(recorder.commands[-1].position, trim)
    finally:
        destroy(executor, nodes)


def test_late_inputs_are_counted_only_where_the_tick_needed_them(ros_context):
    # PID on the observer's ŵ: a tick needs odometry, the IMU and the observer's state, not its
    # d̂. A d̂ arriving after its tick was answered is not a fault; a state stamped for an
    # answered tick, or any stamp off the tick grid, is counted.
    controller = ControllerNode(context=ros_context, parameter_overrides=params(law="pid"))
    probe = Node("late_driver", context=ros_context)
    qos = lockstep_qos()
    odom_pub = probe.create_publisher(Odometry, "/stvtol/odom", qos)
    imu_pub = probe.create_publisher(Imu, "/stvtol/imu", qos)
    state_pub = probe.create_publisher(Odometry, "/stvtol/observer/state", qos)
    dist_pub = probe.create_publisher(AccelStamped, "/stvtol/observer/disturbance", qos)
    recorder = Recorder(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    nodes = [controller, probe, recorder]
    for node in nodes:
        executor.add_node(node)

    def spin_until(condition, seconds=5.0):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline and not condition():
            executor.spin_once(timeout_sec=0.02)

    def state_at(stamp):
        return pitched_odometry(stamp, 90.0, child_frame_id="")

    try:
        spin_until(lambda: controller.count_publishers("/stvtol/observer/state") > 0
                   and probe.count_subscribers("/stvtol/odom") > 0)
        for tick in range(3):
            stamp = CLOCK.stamp(tick)
            imu = Imu()
            imu.header.stamp = stamp
            odom_pub.publish(pitched_odometry(stamp, 90.0))
            imu_pub.publish(imu)
            state_pub.publish(state_at(stamp))
            spin_until(lambda n=tick: len(recorder.commands) > n)
            late = AccelStamped()
            late.header.stamp = stamp  # d̂ of the answered tick
            dist_pub.publish(late)
            spin_until(lambda: False, 0.1)
        assert ticks(recorder.commands) == [0, 1, 2]
        assert controller.counters["input_rejected"] == 0
        state_pub.publish(state_at(CLOCK.stamp(1)))  # a needed stream, late
        off_grid = AccelStamped()
        off_grid.header.stamp.nanosec = 1234  # not on the 5 ms grid
        dist_pub.publish(off_grid)
        spin_until(lambda: controller.counters["input_rejected"] >= 2)
        assert controller.counters["input_rejected"] == 2
    finally:
        destroy(executor, nodes)
