"""Decode the tick-chain messages from their CDR bytes with rosbags instead of rclpy.

rclpy turns every received message into Python objects through the generated message classes:
each nested message is constructed twice (defaults, then the received values) and every field
goes through a checking property setter. For a ``nav_msgs/Odometry`` that is most of what a
delivery costs a node (measured on the 2-core machine, a subscriber process with the
EventsExecutor: 330–370 µs of CPU per Odometry taken as a message, 160 µs taken raw; rosbags
decodes it in ≈ 25 µs). In lockstep at 200 Hz the graph delivers five Odometry messages, two
Imu and a dozen smaller ones per tick to Python callbacks, most of them on the tick chain
plant → mocap → bridge → observer → controller → plant (DESIGN.md §4).

So :class:`stvtol_common.node.StvtolNode` subscribes to the types in :data:`DECODED_TYPES` raw
(``raw=True``, the DDS sample's CDR bytes) and hands its callback the message decoded by
rosbags' ``ros2_jazzy`` typestore — the same decoder the analysis reads bags with. The decoded
message has the same field names and values (numpy arrays for arrays and float sequences,
``str`` for strings), so callbacks read it exactly like the rclpy message; a received stamp that
goes into an outgoing rclpy message must be rebuilt (:func:`stvtol_common.timing.
nanoseconds_to_stamp`), not passed through. A payload that does not decode raises
:class:`UndecodableMessageError`, which the node counts and logs instead of crashing.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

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
