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
