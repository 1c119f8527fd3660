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


def _components(values: ArrayLike) -> list[float]:
    """``values`` as a list of Python floats: an array through one ``tolist()`` (a ``float()``
    per numpy element costs more), a sequence element by element."""
    return values.tolist() if isinstance(values, np.ndarray) else list(map(float, values))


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


# -- the flight stack's fast paths ---------------------------------------------------------
# The bridge, observer and controller run on a vehicle's companion computer at 200 Hz in real
# time. Building rosbags objects for a whole message (11 nested objects for an Odometry, two
# 36-element covariance arrays) and serializing them back costs them more than their compiled
# kernels; so they read the fields they use straight from the CDR (``*_fields`` below, every
# field's bytes still checked to be there) and publish a message whose frame ids and joint
# names never change with one precompiled struct (``*Encoder``), its constant bytes (frame
# ids, names, alignment) given as they are and only the stamp and values packed. The bytes are
# those :func:`encode` makes of the same message (checked when an encoder is built, and
# tested).
#
# CDR layout the readers rely on (XCDR1, offsets counted from the body, i.e. after the 4-byte
# encapsulation header): a primitive of n bytes sits at the next multiple of n; a string is a
# uint32 length (its NUL included) then its bytes; a sequence is a uint32 count then its
# elements; consecutive float64 of a message (pose then its covariance, …) follow each other
# without padding. A payload offset o is 8-aligned in the body when o ≡ 4 (mod 8).


class _Structs:
    """The precompiled readers of one byte order (``order``: "<" or ">")."""

    def __init__(self, order: str) -> None:
        self.order = order
        #: Header stamp (sec, nanosec) and the frame_id's length, at payload offset 4.
        self.header = struct.Struct(order + "iII")
        self.u32 = struct.Struct(order + "I")
        self.stamp = struct.Struct(order + "iI")
        #: Odometry pose (7), its covariance (36, skipped), twist (6): 680 bytes with the
        #: twist covariance after it.
        self.odometry = struct.Struct(order + "7d288x6d")
        #: Imu orientation (4), covariance (9, skipped), gyro (3), covariance, accelerometer
        #: (3): 296 bytes with its covariance after it.
        self.imu = struct.Struct(order + "4d72x3d72x3d")
        self.doubles = {count: struct.Struct(f"{order}{count}d") for count in (6, 7)}
        #: The JointState names last decoded: (payload bytes [12, end), names, end).
        self.last_names: tuple[bytes, tuple[str, ...], int] = (b"", (), 0)

    def doubles_of(self, count: int) -> struct.Struct:
        """The unpacker of ``count`` float64 (kept for up to 64)."""
        unpacker = self.doubles.get(count)
        if unpacker is None:
            unpacker = struct.Struct(f"{self.order}{count}d")
            if count <= 64:
                self.doubles[count] = unpacker
        return unpacker


#: Indexed by the second encapsulation byte: 0 big endian, 1 little endian.
_STRUCTS = (_Structs(">"), _Structs("<"))
_ODOMETRY_BYTES, _IMU_BYTES = 8 * (7 + 36 + 6 + 36), 8 * (4 + 9 + 3 + 9 + 3 + 9)


def _aligned(offset: int, size: int) -> int:
    """``offset`` (in the payload, after its 4-byte encapsulation header) moved up to CDR's
    natural alignment of a ``size``-byte primitive (counted from the body's start)."""
    return 4 + (offset - 4 + size - 1) // size * size


def _text(data: bytes, start: int, length: int) -> tuple[str, int]:
    """The CDR string of ``length`` bytes (NUL included) at payload offset ``start``: (text,
    offset after it); ValueError when it is empty, runs past the payload or lacks its NUL."""
    end = start + length
    if length < 1 or end > len(data) or data[end - 1] != 0:
        raise ValueError(f"string of {length} bytes at offset {start - 4} is not "
                         "NUL-terminated within the payload")
    return str(data[start:end - 1], "utf-8"), end


def _header_fields(data: bytes, s: _Structs) -> tuple[int, str, int]:
    """(stamp [ns], frame_id, offset after the header) of a message starting with a Header."""
    sec, nanosec, length = s.header.unpack_from(data, 4)
    frame_id, offset = _text(data, 16, length)
    return sec * 1_000_000_000 + nanosec, frame_id, offset


def _check_end(data: bytes, end: int, what: str) -> None:
    """Refuse a payload shorter than ``end`` bytes, which ``what`` needs."""
    if end > len(data):
        raise ValueError(f"{what} run past {len(data)} bytes (to offset {end})")


def _fields_decoder(name: str, read: Callable[[bytes, _Structs], Any]) -> Callable[[bytes], Any]:
    """``read`` with the readers of a payload's byte order; a foreign header and every failure
    as :class:`UndecodableMessageError`."""

    def decode(data: bytes) -> Any:
        if len(data) < 4 or data[0] != 0 or data[1] > 1:
            raise UndecodableMessageError(f"{name}: not a CDR payload (header "
                                          f"{bytes(data[:4])!r})")
        try:
            return read(data, _STRUCTS[data[1]])
        except (struct.error, UnicodeDecodeError, ValueError, IndexError) as error:
            raise UndecodableMessageError(f"{name}: {len(data)} bytes do not decode: "
                                          f"{error}") from error

    return decode


# The readers align inline: (o + 3) & ~3 is o moved up to a multiple of 4 (the body starts at
# payload offset 4, itself one), ((o + 3) & ~7) + 4 the next o' ≡ 4 (mod 8), i.e. 8-aligned in
# the body (= _aligned(o, 8)).
def _read_odometry(data: bytes, s: _Structs) -> tuple[int, str, str, tuple[float, ...]]:
    stamp_ns, frame_id, offset = _header_fields(data, s)
    offset = (offset + 3) & ~3
    (length,) = s.u32.unpack_from(data, offset)
    child_frame_id, offset = _text(data, offset + 4, length)
    offset = ((offset + 3) & ~7) + 4
    _check_end(data, offset + _ODOMETRY_BYTES, f"pose and twist at offset {offset}")
    return stamp_ns, frame_id, child_frame_id, s.odometry.unpack_from(data, offset)


def _read_imu(data: bytes, s: _Structs) -> tuple[int, str, tuple[float, ...]]:
    stamp_ns, frame_id, offset = _header_fields(data, s)
    offset = ((offset + 3) & ~7) + 4
    _check_end(data, offset + _IMU_BYTES, f"imu values at offset {offset}")
    return stamp_ns, frame_id, s.imu.unpack_from(data, offset)


def _read_stamped_doubles(count: int) -> Callable[[bytes, _Structs], tuple]:
    def read(data: bytes, s: _Structs) -> tuple[int, str, tuple[float, ...]]:
        stamp_ns, frame_id, offset = _header_fields(data, s)
        offset = ((offset + 3) & ~7) + 4
        _check_end(data, offset + 8 * count, f"{count} doubles at offset {offset}")
        return stamp_ns, frame_id, s.doubles[count].unpack_from(data, offset)

    return read


def _read_joint_state(data: bytes, s: _Structs) -> tuple[int, list[str], tuple[float, ...]]:
    u32 = s.u32.unpack_from
    # The bytes from the frame_id's length to the end of the names determine what they decode
    # to (their offset is fixed): a sender's constant frame_id and names are decoded once and
    # recognised by those bytes afterwards.
    region, known_names, offset = s.last_names
    if type(data) is bytes and region and data.startswith(region, 12):
        sec, nanosec = s.stamp.unpack_from(data, 4)
        stamp_ns, names = sec * 1_000_000_000 + nanosec, list(known_names)
    else:
        stamp_ns, _, offset = _header_fields(data, s)
        offset = (offset + 3) & ~3
        (count,) = u32(data, offset)
        offset += 4
        names = []
        for _ in range(count):
            offset = (offset + 3) & ~3
            (length,) = u32(data, offset)
            text, offset = _text(data, offset + 4, length)
            names.append(text)
        s.last_names = (bytes(data[12:offset]), tuple(names), offset)
    positions: tuple[float, ...] = ()
    for sequence in range(3):  # position, velocity, effort
        offset = (offset + 3) & ~3
        (length,) = u32(data, offset)
        offset += 4
        if length:
            offset = ((offset + 3) & ~7) + 4
            end = offset + 8 * length
            _check_end(data, end, f"{length} doubles at offset {offset}")
            if sequence == 0:
                positions = s.doubles_of(length).unpack_from(data, offset)
            offset = end
    return stamp_ns, names, positions


#: (stamp [ns], frame_id, child_frame_id, (position xyz, orientation xyzw, linear xyz,
#: angular xyz)) of a ``nav_msgs/Odometry`` payload; covariances are checked to be there, not
#: read. Raises :class:`UndecodableMessageError` like :func:`decoder`.
odometry_fields = _fields_decoder("nav_msgs/msg/Odometry", _read_odometry)
#: (stamp [ns], frame_id, (orientation xyzw, angular velocity xyz, linear acceleration xyz))
#: of a ``sensor_msgs/Imu`` payload.
imu_fields = _fields_decoder("sensor_msgs/msg/Imu", _read_imu)
#: (stamp [ns], frame_id, (linear xyz, angular xyz)) of a ``geometry_msgs/AccelStamped``.
accel_stamped_fields = _fields_decoder("geometry_msgs/msg/AccelStamped",
                                       _read_stamped_doubles(6))
#: (stamp [ns], frame_id, (position xyz, orientation xyzw)) of a ``geometry_msgs/PoseStamped``.
pose_stamped_fields = _fields_decoder("geometry_msgs/msg/PoseStamped", _read_stamped_doubles(7))
#: The time [ns] of a ``rosgraph_msgs/Clock`` payload.
clock_fields = _fields_decoder(
    "rosgraph_msgs/msg/Clock",
    lambda data, s: (lambda sec, nanosec: sec * 1_000_000_000 + nanosec)(
        *s.stamp.unpack_from(data, 4)))
#: (stamp [ns], names, positions) of a ``sensor_msgs/JointState`` (velocity and effort are
#: checked to be there, not returned).
joint_state_fields = _fields_decoder("sensor_msgs/msg/JointState", _read_joint_state)


class _Packer:
    """The little-endian CDR of one message in one ``struct`` call: its encapsulation header,
    the stamp, the constant bytes up to a run of ``count`` float64 at payload offset ``start``
    (frame ids, names, alignment), the run, the constant bytes after it — taken from the
    :func:`encode` of ``example`` (``rest`` False: the CDR stops after the run, the caller
    appends what follows it)."""

    def __init__(self, example: Any, start: int, count: int, rest: bool = True) -> None:
        data = encode(example)
        end = start + 8 * count
        if end > len(data):
            raise RuntimeError(f"{example.__msgtype__}: {count} doubles at offset {start} run "
                               f"past its {len(data)} bytes")
        self.head, self.middle = data[:4], data[12:start]
        self.tail = data[end:] if rest else b""
        self.count = count
        self.struct = struct.Struct(f"<4siI{len(self.middle)}s{count}d{len(self.tail)}s")

    def pack(self, stamp_ns: int, values: list[float]) -> bytes:
        """The CDR at ``stamp_ns`` with ``values`` (``count`` floats) in the run."""
        sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
        return self.struct.pack(self.head, sec, nanosec, self.middle, *values, self.tail)

    @staticmethod
    def check(made: bytes, reference: Any, what: str) -> None:
        """Refuse a packer whose bytes are not :func:`encode`'s of ``reference``."""
        if made != encode(reference):
            raise RuntimeError(f"{what}: the preallocated CDR differs from rosbags' encoding")


def _after_header(frame_id: str) -> int:
    """Payload offset right after a Header with ``frame_id``."""
    return 12 + 4 + len(frame_id.encode()) + 1


class OdometryEncoder:
    """``nav_msgs/Odometry`` CDR with fixed frame ids: :meth:`encode` packs the stamp, pose,
    twist and (optionally) covariances — the bytes :func:`encode` makes of :func:`odometry`
    with the same arguments. The pose (with the stamp and the frame ids before it) and the
    twist are packed with one struct each; a covariance is its array's float64 bytes (zero
    bytes when not given)."""

    def __init__(self, frame_id: str, child_frame_id: str) -> None:
        offset = _aligned(_aligned(_after_header(frame_id), 4) + 4
                          + len(child_frame_id.encode()) + 1, 8)
        self.frame_id, self.child_frame_id = frame_id, child_frame_id
        example = odometry(_TIME(0, 0), frame_id, child_frame_id, np.zeros(3), np.zeros(4),
                           np.zeros(3), np.zeros(3))
        self.pose = _Packer(example, offset, 7, rest=False)
        self.twist = struct.Struct("<6d")
        values = np.arange(1.0, 87.0) / 7.0
        _Packer.check(self.encode(123_456_789_012, values[:3], values[3:7], values[7:10],
                                  values[10:13], values[13:49], values[49:85]),
                      odometry(_TIME(123, 456_789_012), frame_id, child_frame_id, values[:3],
                               values[3:7], values[7:10], values[10:13], values[13:49],
                               values[49:85]), "Odometry")

    def encode(self, stamp_ns: int, position: ArrayLike, quaternion: ArrayLike,
               linear: ArrayLike, angular: ArrayLike, pose_covariance: ArrayLike | None = None,
               twist_covariance: ArrayLike | None = None) -> bytes:
        """The CDR: position [m], orientation (x, y, z, w), linear [m/s], angular [rad/s];
        6×6 row-major covariances (default zero)."""
        return b"".join((
            self.pose.pack(stamp_ns, _components(position) + _components(quaternion)),
            _COVARIANCE_ZEROS if pose_covariance is None else _covariance(pose_covariance),
            self.twist.pack(*_components(linear), *_components(angular)),
            _COVARIANCE_ZEROS if twist_covariance is None else _covariance(twist_covariance)))


_COVARIANCE_ZEROS = bytes(8 * 36)


def _covariance(values: ArrayLike) -> bytes:
    """A 6×6 covariance (any shape of 36 elements) as its little-endian float64 bytes."""
    data = np.asarray(values, dtype="<f8").tobytes()
    if len(data) != len(_COVARIANCE_ZEROS):
        raise ValueError(f"a covariance has 36 elements, not {len(data) // 8}")
    return data


class AccelStampedEncoder:
    """``geometry_msgs/AccelStamped`` CDR with a fixed frame id (see :class:`OdometryEncoder`)."""

    def __init__(self, frame_id: str) -> None:
        self.packer = _Packer(accel_stamped(_TIME(0, 0), frame_id, (0, 0, 0), (0, 0, 0)),
                              _aligned(_after_header(frame_id), 8), 6)
        self.packer.check(self.encode(7_000_000_001, (1.5, -2.25, 3e-9), (4.0, 5.5, -6.0)),
                          accel_stamped(_TIME(7, 1), frame_id, (1.5, -2.25, 3e-9),
                                        (4.0, 5.5, -6.0)), "AccelStamped")

    def encode(self, stamp_ns: int, linear: ArrayLike, angular: ArrayLike) -> bytes:
        """The CDR: linear [m/s²] and angular [rad/s²] acceleration."""
        return self.packer.pack(stamp_ns, _components(linear) + _components(angular))


class PoseStampedEncoder:
    """``geometry_msgs/PoseStamped`` CDR with a fixed frame id (see :class:`OdometryEncoder`)."""

    def __init__(self, frame_id: str) -> None:
        self.packer = _Packer(pose_stamped(_TIME(0, 0), frame_id, (0, 0, 0), (0, 0, 0, 1)),
                              _aligned(_after_header(frame_id), 8), 7)
        self.packer.check(self.encode(9_000_000_011, (1.5, -2.25, 3e-9), (0.1, -0.2, 0.3, 0.9)),
                          pose_stamped(_TIME(9, 11), frame_id, (1.5, -2.25, 3e-9),
                                       (0.1, -0.2, 0.3, 0.9)), "PoseStamped")

    def encode(self, stamp_ns: int, position: ArrayLike, quaternion: ArrayLike) -> bytes:
        """The CDR: position [m], orientation (x, y, z, w)."""
        return self.packer.pack(stamp_ns, _components(position) + _components(quaternion))


class JointStateEncoder:
    """``sensor_msgs/JointState`` CDR with fixed joint names, positions only (no velocity, no
    effort; see :class:`OdometryEncoder`)."""

    def __init__(self, names: list[str]) -> None:
        offset = _aligned(_after_header(""), 4) + 4
        for name in names:
            offset = _aligned(offset, 4) + 4 + len(name.encode()) + 1
        offset = _aligned(_aligned(offset, 4) + 4, 8)
        self.names = list(names)
        zeros = np.zeros(len(names))
        self.packer = _Packer(joint_state(_TIME(0, 0), self.names, zeros), offset, len(names))
        probe = np.arange(1.0, len(names) + 1.0) / 3.0
        self.packer.check(self.encode(2_000_000_003, probe),
                          joint_state(_TIME(2, 3), self.names, probe), "JointState")

    def encode(self, stamp_ns: int, positions: ArrayLike) -> bytes:
        """The CDR: one position per joint, in the names' order."""
        return self.packer.pack(stamp_ns, _components(positions))
