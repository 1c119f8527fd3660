"""The ``controller`` node with ``model: 6dof`` over real DDS (issue 8; docs/design.md §3, §8).

A driver publishes odometry and IMU per tick (PID law, so the IMU is the trigger): the vehicle
rolled 0.1 rad and 0.3 m east of the target. Checked: every tick answered once; the command is
asymmetric (the roll/yaw hold and the y loop act) while its common part stays a valid
longitudinal command; the reference carries y_d and a sideways-tilt ψ_r of the right sign; a
NaN gyro rate is refused (safe output: last command held, counted) and the next valid tick
recovers; with ``model: 3dof`` the same inputs give a symmetric command (no lateral output).
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import Imu, JointState

from stvtol_common.frames import pitch_to_quaternion, quaternion_to_pitch
from stvtol_common.qos import lockstep_qos
from stvtol_common.timing import TickClock
from stvtol_control.controller_node import ControllerNode
from stvtol_control.lateral import roll_yaw_errors
from stvtol_dynamics.parameters import load_vehicle_parameters
from stvtol_dynamics.trim import hover_trim

pytestmark = pytest.mark.ros
CLOCK = TickClock(200.0)
TICKS = 20
NAN_TICK = 10
#: The still-air hover trim pitch of the default vehicle, where the controller starts.
TRIM_PITCH = hover_trim(load_vehicle_parameters()).pitch


class Driver(Node):
    def __init__(self, context):
        super().__init__("driver", context=context)
        self.imu_pub = self.create_publisher(Imu, "/stvtol/imu", lockstep_qos())
        self.odom_pub = self.create_publisher(Odometry, "/stvtol/odom", lockstep_qos())
        self.commands: list[JointState] = []
        self.references: list[Odometry] = []
        self.create_subscription(JointState, "/stvtol/actuators/command", self.commands.append,
                                 lockstep_qos())
        self.create_subscription(Odometry, "/stvtol/controller/reference",
                                 self.references.append, lockstep_qos())
        attitude = (Rotation.from_quat(pitch_to_quaternion(TRIM_PITCH))
                    * Rotation.from_rotvec([0.1, 0.0, 0.0])).as_quat()
        self.attitude = attitude
        self.tick = 0

    def publish_tick(self) -> None:
        stamp = CLOCK.stamp(self.tick)
        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id, odom.child_frame_id = "map_ned", "base_link_frd"
        odom.pose.pose.position.y = 0.3
        o = odom.pose.pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in self.attitude)
        self.odom_pub.publish(odom)
        imu = Imu()
        imu.header.stamp = stamp
        if self.tick == NAN_TICK:
            imu.angular_velocity.x = float("nan")
        self.imu_pub.publish(imu)
        self.tick += 1


def _fly(ros_context, model: str) -> tuple[ControllerNode, Driver]:
    controller = ControllerNode(context=ros_context, parameter_overrides=[
        Parameter("law", value="pid"), Parameter("pid_vertical_rate", value="odometry"),
        Parameter("model", value=model),
        Parameter("odom_wait_timeout_s", value=2.0)])
    driver = Driver(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (controller, driver):
        executor.add_node(node)
    try:
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline and (
                controller.count_subscribers("/stvtol/imu") == 0
                or driver.count_subscribers("/stvtol/actuators/command") == 0):
            executor.spin_once(timeout_sec=0.05)
        while time.monotonic() < deadline and len(driver.commands) < TICKS:
            if driver.tick <= len(driver.commands) and driver.tick < TICKS:
                driver.publish_tick()
            executor.spin_once(timeout_sec=0.02)
        for _ in range(10):
            executor.spin_once(timeout_sec=0.01)
    finally:
        for node in (controller, driver):
            executor.remove_node(node)
    return controller, driver


def test_six_dof_controller_holds_roll_and_y_and_refuses_a_nan_gyro(ros_context):
    controller, driver = _fly(ros_context, "6dof")
    try:
        assert [CLOCK.tick_of(m.header.stamp) for m in driver.commands] == list(range(TICKS))
        commands = np.array([m.position for m in driver.commands])
        valid = [k for k in range(TICKS) if k != NAN_TICK]
        # Rolled +0.1 rad: the hold answers with opposite deflections; 0.3 m east of the
        # target: the y loop tilts west (ψ_r < 0) through differential thrust.
        assert np.all(commands[valid, 0] != commands[valid, 1])
        assert np.all(commands[valid, 2] != commands[valid, 3])
        assert np.all(np.abs(commands[:, :2]) <= np.radians(30.0) + 1e-12)
        assert np.all((commands[:, 2:] >= 0.05) & (commands[:, 2:] <= 1.0))
        # The NaN gyro tick: refused, last valid command held, counted; the next recovers.
        np.testing.assert_array_equal(commands[NAN_TICK], commands[NAN_TICK - 1])
        assert controller.counters["safe_output_ticks"] == 1
        assert len(driver.references) == TICKS - 1
        reference = driver.references[-1]
        assert reference.pose.pose.position.y == 0.0  # y_d: the target
        o = reference.pose.pose.orientation
        quaternion = np.array([o.x, o.y, o.z, o.w])
        _, yaw_r = roll_yaw_errors(quaternion)
        # ψ_d ≈ −k_y·0.3/g = −0.03 rad (growing with ∫e_y) through the ω = 15 rad/s prefilter:
        # after 0.1 s its step response is 1 − (1 + ωt)e^{−ωt} = 0.44 → ψ_r ≈ −0.013 rad.
        assert yaw_r < -0.008
        # θ_r is still the nose pitch of the reference attitude.
        assert abs(float(quaternion_to_pitch(quaternion)) - TRIM_PITCH) < 0.05
    finally:
        controller.destroy_node()
        driver.destroy_node()


def test_three_dof_controller_sends_no_lateral_command(ros_context):
    controller, driver = _fly(ros_context, "3dof")
    try:
        commands = np.array([m.position for m in driver.commands])
        assert len(commands) == TICKS
        np.testing.assert_array_equal(commands[:, 0], commands[:, 1])
        np.testing.assert_array_equal(commands[:, 2], commands[:, 3])
        assert controller.counters["safe_output_ticks"] == 0  # the 3-DOF path ignores p, r
    finally:
        controller.destroy_node()
        driver.destroy_node()
