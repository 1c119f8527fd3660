"""stvtol_common.wire: rosbags decodes what rclpy serializes, field for field; bad payloads are
refused with the type and the problem."""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import AccelStamped, PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu, JointState

from stvtol_common.wire import DECODED_TYPES, TYPESTORE, UndecodableMessageError, decoder, type_name


def _fill(message: object, rng: np.random.Generator) -> None:
    """Distinct values in every numeric field of an rclpy message (nested, in place)."""
    for field, kind in message.get_fields_and_field_types().items():
        value = getattr(message, field)
        if hasattr(value, "get_fields_and_field_types"):
            _fill(value, rng)
        elif kind in ("double", "float"):
            setattr(message, field, float(rng.normal()))
        elif kind in ("int32", "uint32"):
            setattr(message, field, int(rng.integers(0, 2**31)))
        elif kind.startswith("double["):
            setattr(message, field, rng.normal(size=len(value)))
        elif kind == "string":
            setattr(message, field, "frame_" + "x" * int(rng.integers(0, 7)))


def _same(rclpy_value: object, rosbags_value: object, path: str) -> None:
    if hasattr(rclpy_value, "get_fields_and_field_types"):
        for field in rclpy_value.get_fields_and_field_types():
            _same(getattr(rclpy_value, field), getattr(rosbags_value, field), f"{path}.{field}")
    elif isinstance(rclpy_value, str):
        assert rclpy_value == rosbags_value, path
    elif isinstance(rclpy_value, list):  # sequence<string>
        assert list(rclpy_value) == list(rosbags_value), path
    else:
        np.testing.assert_array_equal(np.asarray(rclpy_value), np.asarray(rosbags_value),
                                      err_msg=path)


TYPES = [AccelStamped, Imu, JointState, Odometry, PoseStamped, Vector3Stamped]


def test_every_decoded_type_is_covered():
    assert {type_name(t) for t in TYPES} == DECODED_TYPES
    assert type_name(Odometry) == "nav_msgs/msg/Odometry"


@pytest.mark.parametrize("message_type", TYPES, ids=lambda t: t.__name__)
def test_rosbags_decodes_what_rclpy_serializes(message_type):
    rng = np.random.default_rng(7)
    decode = decoder(type_name(message_type))
    for _ in range(5):
        message = message_type()
        _fill(message, rng)
        if message_type is JointState:
            message.name = ["left_servo", "right_servo", "left_motor", "right_motor"]
            message.position = rng.normal(size=4).tolist()
            message.velocity = [math.inf, -0.0, 1e-300, 3.0]
        data = serialize_message(message)
        _same(deserialize_message(data, message_type), decode(data), type_name(message_type))


def test_trailing_alignment_bytes_are_accepted():
    # rclpy pads this JointState 4 bytes past its last field; rosbags' own deserialize_cdr
    # allows 3 and refuses it.
    message = JointState(name=["a", "b", "c", "d"], position=[0.1] * 4, velocity=[0.0] * 4)
    data = serialize_message(message)
    with pytest.raises(Exception, match="size mismatch"):
        TYPESTORE.deserialize_cdr(data, "sensor_msgs/msg/JointState")
    decoded = decoder("sensor_msgs/msg/JointState")(data)
    assert decoded.name == ["a", "b", "c", "d"]
    np.testing.assert_array_equal(decoded.position, [0.1] * 4)


def test_truncated_and_foreign_payloads_are_refused_with_the_type():
    decode = decoder("nav_msgs/msg/Odometry")
    data = serialize_message(Odometry())
    with pytest.raises(UndecodableMessageError, match="nav_msgs/msg/Odometry.*(truncated|decode)"):
        decode(data[: len(data) // 2])
    with pytest.raises(UndecodableMessageError, match="not a CDR payload"):
        decode(b"\x07\x07" + data[2:])
    with pytest.raises(UndecodableMessageError, match="not a CDR payload"):
        decode(b"")


# -- outgoing: the builders' CDR is what rclpy reads -----------------------------------------
def _stamp(sec: int, nanosec: int) -> object:
    from builtin_interfaces.msg import Time

    return Time(sec=sec, nanosec=nanosec)


def test_built_messages_deserialize_in_rclpy_with_every_field():
    from rosgraph_msgs.msg import Clock

    from stvtol_common import wire

    rng = np.random.default_rng(7)
    position, linear, angular = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    quaternion = rng.normal(size=4)
    pose_cov, twist_cov = rng.normal(size=(6, 6)), rng.normal(size=36)
    odom = deserialize_message(wire.encode(wire.odometry(
        _stamp(4, 5_000_000), "map_ned", "base_link_frd", position, quaternion, linear, angular,
        pose_cov, twist_cov)), Odometry)
    assert (odom.header.stamp.sec, odom.header.stamp.nanosec) == (4, 5_000_000)
    assert (odom.header.frame_id, odom.child_frame_id) == ("map_ned", "base_link_frd")
    p, q = odom.pose.pose.position, odom.pose.pose.orientation
    np.testing.assert_array_equal([p.x, p.y, p.z], position)
    np.testing.assert_array_equal([q.x, q.y, q.z, q.w], quaternion)
    t = odom.twist.twist
    np.testing.assert_array_equal([t.linear.x, t.linear.y, t.linear.z], linear)
    np.testing.assert_array_equal([t.angular.x, t.angular.y, t.angular.z], angular)
    np.testing.assert_array_equal(odom.pose.covariance, pose_cov.ravel())
    np.testing.assert_array_equal(odom.twist.covariance, twist_cov)
    # Default covariances are zero, as an rclpy Odometry's.
    bare = deserialize_message(wire.encode(wire.odometry(
        _stamp(0, 0), "a", "b", position, quaternion, linear, angular)), Odometry)
    assert not np.any(bare.pose.covariance) and not np.any(bare.twist.covariance)

    gyro_cov, accel_cov = rng.normal(size=9), rng.normal(size=(3, 3))
    imu = deserialize_message(wire.encode(wire.imu(_stamp(1, 2), "base_link_frd", linear, angular,
                                                   gyro_cov, accel_cov)), Imu)
    v, a = imu.angular_velocity, imu.linear_acceleration
    np.testing.assert_array_equal([v.x, v.y, v.z], linear)
    np.testing.assert_array_equal([a.x, a.y, a.z], angular)
    np.testing.assert_array_equal(imu.angular_velocity_covariance, gyro_cov)
    np.testing.assert_array_equal(imu.linear_acceleration_covariance, accel_cov.ravel())
    assert imu.orientation_covariance[0] == -1.0 and imu.orientation.w == 1.0  # REP-145

    accel = deserialize_message(wire.encode(wire.accel_stamped(_stamp(2, 0), "map_ned", linear,
                                                               angular)), AccelStamped)
    np.testing.assert_array_equal([accel.accel.linear.x, accel.accel.linear.z,
                                   accel.accel.angular.y], [linear[0], linear[2], angular[1]])
    wind = deserialize_message(wire.encode(wire.vector3_stamped(_stamp(2, 0), "map_ned",
                                                                linear)), Vector3Stamped)
    np.testing.assert_array_equal([wind.vector.x, wind.vector.y, wind.vector.z], linear)
    pose = deserialize_message(wire.encode(wire.pose_stamped(_stamp(3, 0), "mocap", position,
                                                             quaternion)), PoseStamped)
    assert pose.header.frame_id == "mocap"
    np.testing.assert_array_equal([pose.pose.position.x, pose.pose.orientation.w],
                                  [position[0], quaternion[3]])
    names = ["left_servo", "right_servo", "left_motor", "right_motor"]
    command = deserialize_message(wire.encode(wire.joint_state(_stamp(5, 0), names,
                                                               [0.1, -0.2, 0.5, 0.6])), JointState)
    assert list(command.name) == names and list(command.position) == [0.1, -0.2, 0.5, 0.6]
    assert list(command.velocity) == [] and list(command.effort) == []
    clock = deserialize_message(wire.encode(wire.clock(_stamp(9, 5_000_000))), Clock)
    assert (clock.clock.sec, clock.clock.nanosec) == (9, 5_000_000)


def test_built_messages_encode_like_the_rclpy_message():
    # The same values built both ways serialize to the same CDR, byte for byte (what a bag
    # records from either kind of publisher is the same).
    from stvtol_common import wire

    rclpy_odom = Odometry(child_frame_id="base_link_frd")
    rclpy_odom.header.stamp.sec, rclpy_odom.header.frame_id = 7, "map_ned"
    rclpy_odom.pose.pose.position.z, rclpy_odom.pose.pose.orientation.w = -1.0, 1.0
    rclpy_odom.twist.twist.angular.y = 0.25
    built = wire.odometry(_stamp(7, 0), "map_ned", "base_link_frd", (0, 0, -1.0), (0, 0, 0, 1),
                          (0, 0, 0), (0, 0.25, 0))
    assert wire.encode(built) == bytes(serialize_message(rclpy_odom))
