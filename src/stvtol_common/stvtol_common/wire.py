"""The tick-chain messages on the wire: decoded from and encoded to CDR with rosbags, not rclpy.

rclpy turns every received message into Python objects through the generated message classes:
each nested message is constructed twice (defaults, then the received values) and every field
goes through a checking property setter. For a ``nav_msgs/Odometry`` that is most of what a
delivery costs a node (measured on the 2-core machine, a subscriber process with the
EventsExecutor: 330–370 µs of CPU per Odometry taken as a message, 160 µs taken raw; rosbags
decodes it in ≈ 25 µs). In lockstep at 200 Hz the graph delivers five Odometry messages, two
Imu and a dozen smaller ones per tick to Python callbacks, most of them on the tick chain
plant → mocap → bridge → observer → controller → plant (docs/design.md §4).

So :class:`stvtol_common.node.StvtolNode` subscribes to the types in :data:`DECODED_TYPES` raw
(``raw=True``, the DDS sample's CDR bytes) and hands its callback the message decoded by
rosbags' ``ros2_jazzy`` typestore — the same decoder the analysis reads bags with. The decoded
message has the same field names and values (numpy arrays for arrays and float sequences,
``str`` for strings), so callbacks read it exactly like the rclpy message; a received stamp that
goes into an outgoing rclpy message must be rebuilt (:func:`stvtol_common.timing.
nanoseconds_to_stamp`), not passed through. A payload that does not decode raises
:class:`UndecodableMessageError`, which the node counts and logs instead of crashing.

Outgoing per-tick messages go the same way in reverse: the builders below (:func:`odometry`,
:func:`imu`, :func:`accel_stamped`, …) make rosbags message objects, and a
:class:`~stvtol_common.node.StvtolNode` publisher given one publishes its CDR (:func:`encode`)
as a serialized message. Building and serializing an Odometry costs ≈ 20 µs that way and
≈ 100 µs through rclpy's message class and conversion (one process, tight loop); the bytes are
the same CDR a subscriber of any kind reads (tested against rclpy's deserialization).
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from rosbags.typesys import Stores, get_typestore

#: The typestore of the ROS 2 Jazzy message definitions (shared: building it takes ≈ 0.1 s).
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)

#: The types decoded by rosbags: every per-tick input of a node's Python callback.
DECODED_TYPES = frozenset({
    "geometry_msgs/msg/AccelStamped",
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/Vector3Stamped",
    "nav_msgs/msg/Odometry",
    "sensor_msgs/msg/Imu",
    "sensor_msgs/msg/JointState",
})

#: CDR encapsulation headers: plain CDR, big and little endian (ROS 2's only encodings).
_ENCAPSULATIONS = {b"\x00\x00": False, b"\x00\x01": True}


class UndecodableMessageError(ValueError):
    """A received payload that is not a valid CDR encoding of its topic's type."""


def type_name(message_type: type) -> str:
    """``package/msg/Name`` of an rclpy message class (``nav_msgs.msg.Odometry`` →
    ``nav_msgs/msg/Odometry``)."""
    return f"{message_type.__module__.split('.')[0]}/msg/{message_type.__name__}"


def decoder(name: str) -> Callable[[bytes], Any]:
    """A function decoding one serialized ``name`` message (CDR, with its 4-byte
    encapsulation header) into a rosbags message object.

    Unlike ``Typestore.deserialize_cdr`` it accepts any number of trailing alignment bytes:
    Fast DDS pads a sample to its serialized-size bound, which can be 4 bytes or more past the
    last field. Raises :class:`UndecodableMessageError` naming the type and the problem.
    """
    msgdef = TYPESTORE.get_msgdef(name)

    def decode(data: bytes) -> Any:
        little_endian = _ENCAPSULATIONS.get(bytes(data[:2]))
        if little_endian is None or len(data) < 4:
            raise UndecodableMessageError(f"{name}: not a CDR payload (header {bytes(data[:4])!r})")
        function = msgdef.deserialize_cdr_le if little_endian else msgdef.deserialize_cdr_be
        try:
            message, end = function(data[4:], 0, msgdef.cls, TYPESTORE)
        except (struct.error, UnicodeDecodeError, ValueError, IndexError) as error:
            raise UndecodableMessageError(f"{name}: {len(data)} bytes do not decode: "
                                     f"{error}") from error
        if end + 4 > len(data):
            raise UndecodableMessageError(f"{name}: payload truncated ({len(data)} bytes, "
                                     f"{end + 4} needed)")
        return message

    return decode


# -- outgoing ------------------------------------------------------------------------------
_T = TYPESTORE.types
_TIME, _HEADER = _T["builtin_interfaces/msg/Time"], _T["std_msgs/msg/Header"]
_VECTOR3, _POINT = _T["geometry_msgs/msg/Vector3"], _T["geometry_msgs/msg/Point"]
_QUATERNION, _POSE = _T["geometry_msgs/msg/Quaternion"], _T["geometry_msgs/msg/Pose"]


def encode(message: Any) -> bytes:
    """The CDR of a rosbags message object (little endian, with its encapsulation header):
    what a publisher sends as a serialized message."""
    return bytes(TYPESTORE.serialize_cdr(message, message.__msgtype__))


def is_wire_message(message: Any) -> bool:
    """True for a rosbags message object (one :func:`encode` takes)."""
    return hasattr(message, "__msgtype__")


def _time(stamp: Any) -> Any:
    """``builtin_interfaces/Time`` of anything with ``sec`` and ``nanosec`` (an rclpy stamp, a
    decoded one)."""
    return _TIME(int(stamp.sec), int(stamp.nanosec))


def header(stamp: Any, frame_id: str) -> Any:
    """``std_msgs/Header`` of a stamp (anything with ``sec`` and ``nanosec``)."""
    return _HEADER(_time(stamp), frame_id)


def _floats(values: ArrayLike | None, size: int) -> np.ndarray:
    """``values`` as a flat float64 array of ``size`` (a fresh zero array for None)."""
    if values is None:
        return np.zeros(size)
    return np.asarray(values, dtype=np.float64).reshape(size)


def _components(values: ArrayLike) -> Any:
    """``values`` as Python floats: an array through one ``tolist()`` (a ``float()`` per
    numpy element costs more), a sequence element by element."""
    return values.tolist() if isinstance(values, np.ndarray) else (float(v) for v in values)


def _vector3(values: ArrayLike) -> Any:
    x, y, z = _components(values)
    return _VECTOR3(x, y, z)


def _pose(position: ArrayLike, quaternion: ArrayLike) -> Any:
    x, y, z = _components(position)
    qx, qy, qz, qw = _components(quaternion)
    return _POSE(_POINT(x, y, z), _QUATERNION(qx, qy, qz, qw))


def clock(stamp: Any) -> Any:
    """``rosgraph_msgs/Clock`` at ``stamp``."""
    return _T["rosgraph_msgs/msg/Clock"](_time(stamp))


def odometry(stamp: Any, frame_id: str, child_frame_id: str, position: ArrayLike,
             quaternion: ArrayLike, linear: ArrayLike, angular: ArrayLike,
             pose_covariance: ArrayLike | None = None,
             twist_covariance: ArrayLike | None = None) -> Any:
    """``nav_msgs/Odometry``: position [m] and orientation (x, y, z, w) in ``frame_id``,
    linear [m/s] and angular [rad/s] velocity in ``child_frame_id``; 6×6 row-major
    covariances (default zero)."""
    return _T["nav_msgs/msg/Odometry"](
        header(stamp, frame_id), child_frame_id,
        _T["geometry_msgs/msg/PoseWithCovariance"](_pose(position, quaternion),
                                                   _floats(pose_covariance, 36)),
        _T["geometry_msgs/msg/TwistWithCovariance"](
            _T["geometry_msgs/msg/Twist"](_vector3(linear), _vector3(angular)),
            _floats(twist_covariance, 36)))


def imu(stamp: Any, frame_id: str, angular_velocity: ArrayLike, linear_acceleration: ArrayLike,
        angular_velocity_covariance: ArrayLike, linear_acceleration_covariance: ArrayLike,
        orientation: ArrayLike = (0.0, 0.0, 0.0, 1.0),
        orientation_covariance: ArrayLike = (-1.0, 0, 0, 0, 0, 0, 0, 0, 0)) -> Any:
    """``sensor_msgs/Imu``: gyro [rad/s], accelerometer [m/s²], 3×3 row-major covariances;
    by default no orientation estimate (covariance[0] = −1, REP-145)."""
    return _T["sensor_msgs/msg/Imu"](
        header(stamp, frame_id), _QUATERNION(*(float(v) for v in orientation)),
        _floats(orientation_covariance, 9), _vector3(angular_velocity),
        _floats(angular_velocity_covariance, 9), _vector3(linear_acceleration),
        _floats(linear_acceleration_covariance, 9))


def accel_stamped(stamp: Any, frame_id: str, linear: ArrayLike, angular: ArrayLike) -> Any:
    """``geometry_msgs/AccelStamped``: linear [m/s²] and angular [rad/s²] acceleration."""
    return _T["geometry_msgs/msg/AccelStamped"](
        header(stamp, frame_id),
        _T["geometry_msgs/msg/Accel"](_vector3(linear), _vector3(angular)))


def vector3_stamped(stamp: Any, frame_id: str, vector: ArrayLike) -> Any:
    """``geometry_msgs/Vector3Stamped``."""
    return _T["geometry_msgs/msg/Vector3Stamped"](header(stamp, frame_id), _vector3(vector))


def pose_stamped(stamp: Any, frame_id: str, position: ArrayLike, quaternion: ArrayLike) -> Any:
    """``geometry_msgs/PoseStamped``: position [m], orientation (x, y, z, w)."""
    return _T["geometry_msgs/msg/PoseStamped"](header(stamp, frame_id),
                                               _pose(position, quaternion))


def joint_state(stamp: Any, names: list[str], positions: ArrayLike) -> Any:
    """``sensor_msgs/JointState`` with names and positions only (no velocity, no effort)."""
    return _T["sensor_msgs/msg/JointState"](
        header(stamp, ""), list(names), np.asarray(positions, dtype=np.float64), np.zeros(0),
        np.zeros(0))
