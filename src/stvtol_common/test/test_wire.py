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


# -- the flight stack's fast paths: the same fields and the same bytes ----------------------
def _fields_of(message_type: type, decoded: object) -> tuple:
    """What the ``*_fields`` decoder of ``message_type`` must return, read off the rosbags
    object ``decoded``."""
    from stvtol_common.timing import stamp_to_nanoseconds

    stamp = stamp_to_nanoseconds(decoded.header.stamp)
    frame = decoded.header.frame_id
    if message_type is Odometry:
        p, o = decoded.pose.pose.position, decoded.pose.pose.orientation
        v, w = decoded.twist.twist.linear, decoded.twist.twist.angular
        return stamp, frame, decoded.child_frame_id, (p.x, p.y, p.z, o.x, o.y, o.z, o.w, v.x,
                                                      v.y, v.z, w.x, w.y, w.z)
    if message_type is Imu:
        o, g, a = decoded.orientation, decoded.angular_velocity, decoded.linear_acceleration
        return stamp, frame, (o.x, o.y, o.z, o.w, g.x, g.y, g.z, a.x, a.y, a.z)
    if message_type is AccelStamped:
        lin, ang = decoded.accel.linear, decoded.accel.angular
        return stamp, frame, (lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
    if message_type is PoseStamped:
        p, o = decoded.pose.position, decoded.pose.orientation
        return stamp, frame, (p.x, p.y, p.z, o.x, o.y, o.z, o.w)
    return stamp, list(decoded.name), tuple(decoded.position.tolist())


FAST = {Odometry: "odometry_fields", Imu: "imu_fields", AccelStamped: "accel_stamped_fields",
        PoseStamped: "pose_stamped_fields", JointState: "joint_state_fields"}


@pytest.mark.parametrize("message_type", list(FAST), ids=lambda t: t.__name__)
def test_field_decoders_read_what_rosbags_decodes_in_both_byte_orders(message_type):
    from stvtol_common import wire

    rng = np.random.default_rng(11)
    fast, slow = getattr(wire, FAST[message_type]), decoder(type_name(message_type))
    for count in range(8):
        message = message_type()
        _fill(message, rng)
        if message_type is JointState:  # names of every length, empty and full sequences
            message.name = ["j" * (i + count) for i in range(count % 5)]
            message.position = rng.normal(size=count % 5).tolist()
            message.velocity = rng.normal(size=count % 3).tolist()
        data = bytes(serialize_message(message))
        decoded = slow(data)
        assert fast(data) == _fields_of(message_type, decoded)
        big = bytes(TYPESTORE.serialize_cdr(decoded, type_name(message_type),
                                            little_endian=False))
        assert big[:2] == b"\x00\x00"
        assert fast(big) == _fields_of(message_type, decoded)
        assert fast(data + bytes(8)) == fast(data)  # trailing alignment bytes are accepted


@pytest.mark.parametrize("message_type", list(FAST), ids=lambda t: t.__name__)
def test_field_decoders_refuse_truncated_and_foreign_payloads_with_the_type(message_type):
    from stvtol_common import wire

    fast = getattr(wire, FAST[message_type])
    message = message_type()
    if message_type is JointState:
        message.name, message.position = ["a", "b"], [1.0, 2.0]
    data = bytes(serialize_message(message))
    name = type_name(message_type)
    for cut in (5, 12, len(data) // 2, len(data) - 9):
        with pytest.raises(UndecodableMessageError, match=f"{name}: .* do not decode"):
            fast(data[:cut])
    with pytest.raises(UndecodableMessageError, match=f"{name}: not a CDR payload"):
        fast(b"\x07\x07" + data[2:])
    with pytest.raises(UndecodableMessageError, match="not a CDR payload"):
        fast(b"")
    bad_string = bytearray(data)
    bad_string[12:16] = (10**6).to_bytes(4, "little")  # frame_id length past the end
    with pytest.raises(UndecodableMessageError, match="do not decode"):
        fast(bytes(bad_string))


def test_clock_fields_is_the_clock_time():
    from rosgraph_msgs.msg import Clock

    from stvtol_common import wire

    data = bytes(serialize_message(Clock(clock=_stamp(12, 345))))
    assert wire.clock_fields(data) == 12_000_000_345
    with pytest.raises(UndecodableMessageError, match="rosgraph_msgs/msg/Clock"):
        wire.clock_fields(data[:7])


@pytest.mark.parametrize("frames", [("map_ned", "base_link_frd"), ("map_ned", "map_ned"),
                                    ("", "x"), ("world_frame", "")])
def test_encoders_make_the_bytes_of_the_builders(frames):
    # Every value written into the preallocated image, then covariances left out again: the
    # bytes stay encode(builder)'s (no value of an earlier message survives in the image).
    from stvtol_common import wire

    rng = np.random.default_rng(5)
    odometry = wire.OdometryEncoder(*frames)
    accel = wire.AccelStampedEncoder(frames[0])
    names = ["left_servo", "right_servo", "left_motor", "right_motor"]
    joints = wire.JointStateEncoder(names)
    pose = wire.PoseStampedEncoder(frames[0])
    for count in range(6):
        v = rng.normal(size=86) * 10.0 ** rng.integers(-300, 300)
        stamp_ns = int(rng.integers(0, 2**31)) * 1_000_000_000 + int(rng.integers(0, 10**9))
        stamp = _stamp(*divmod(stamp_ns, 1_000_000_000))
        covariances = (v[13:49].reshape(6, 6), v[49:85]) if count % 2 else (None, None)
        assert odometry.encode(stamp_ns, v[:3], v[3:7], v[7:10], v[10:13], *covariances) == \
            wire.encode(wire.odometry(stamp, *frames, v[:3], v[3:7], v[7:10], v[10:13],
                                      *covariances))
        assert accel.encode(stamp_ns, v[:3], tuple(v[3:6])) == \
            wire.encode(wire.accel_stamped(stamp, frames[0], v[:3], v[3:6]))
        assert joints.encode(stamp_ns, v[:4]) == wire.encode(wire.joint_state(stamp, names,
                                                                              v[:4]))
        assert pose.encode(stamp_ns, v[:3], tuple(v[3:7])) == \
            wire.encode(wire.pose_stamped(stamp, frames[0], v[:3], v[3:7]))


def test_joint_state_names_are_recognised_only_by_all_their_bytes():
    # The decoder remembers the last frame_id and names by their bytes: the same bytes give
    # the same names; any other bytes (other names, a corrupted one) are decoded afresh.
    from stvtol_common import wire

    def payload(names, positions):
        return wire.encode(wire.joint_state(_stamp(1, 2), names, positions))

    first, other = ["left_servo", "right_servo"], ["left_servo", "right_servX"]
    for names in (first, first, other, first, ["a"] * 3, first):
        stamp_ns, decoded, positions = wire.joint_state_fields(payload(names, np.ones(len(names))))
        assert (stamp_ns, decoded, positions) == (1_000_000_002, names, (1.0,) * len(names))
        decoded.append("changed")  # a fresh list each time: the remembered names stay as sent
    bad = bytearray(payload(first, np.ones(2)))
    bad[bad.index(b"right_servo") + 11] = 0x41  # a name's NUL overwritten
    with pytest.raises(UndecodableMessageError, match="do not decode"):
        wire.joint_state_fields(bytes(bad))
