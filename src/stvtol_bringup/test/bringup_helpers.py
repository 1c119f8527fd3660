"""Helpers for the stvtol_bringup tests: spinning with a deadline, synthetic bags.

Imported by the tests as ``bringup_helpers`` (this directory is put on sys.path by conftest.py).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from pathlib import Path

from rosbags.typesys import Stores, get_typestore

from stvtol_bringup.bag_writer import BagWriter, qos_dict

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def spin_until(executor: object, condition: Callable[[], bool], timeout_s: float = 5.0) -> bool:
    """Spin ``executor`` until ``condition()`` holds or ``timeout_s`` (wall) passes."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        executor.spin_once(timeout_sec=0.05)
    return condition()


def spin_for(executor: object, duration_s: float) -> None:
    """Spin ``executor`` for ``duration_s`` of wall time."""
    deadline = time.monotonic() + duration_s
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)


def serialize(msgtype: str, **fields: object) -> bytes:
    """CDR bytes of a message built with rosbags' Jazzy type store."""
    cls = TYPESTORE.types[msgtype]
    return bytes(TYPESTORE.serialize_cdr(cls(**fields), msgtype))


def stamp(ns: int) -> object:
    """builtin_interfaces/Time of integer nanoseconds (rosbags class)."""
    return TYPESTORE.types["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)


def header(ns: int, frame: str = "map_ned") -> object:
    """std_msgs/Header (rosbags class)."""
    return TYPESTORE.types["std_msgs/msg/Header"](stamp=stamp(ns), frame_id=frame)


def pose_stamped(ns: int, x: float) -> bytes:
    """CDR of a geometry_msgs/PoseStamped with position.x = x."""
    t = TYPESTORE.types
    pose = t["geometry_msgs/msg/Pose"](
        position=t["geometry_msgs/msg/Point"](x=x, y=0.0, z=-1.0),
        orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
    )
    return serialize("geometry_msgs/msg/PoseStamped", header=header(ns), pose=pose)


def write_bag(
    directory: Path,
    messages: Iterable[tuple[str, str, int, bytes]],
    latched: Iterable[str] = (),
) -> Path:
    """A bag from (topic, type, log_time_ns, cdr) tuples, written with the package's writer."""
    latched = set(latched)
    with BagWriter(directory) as writer:
        for topic, msgtype, log_ns, data in messages:
            qos = [qos_dict(durability="transient_local", depth=1)] if topic in latched else [
                qos_dict()
            ]
            channel = writer.add_topic(topic, msgtype, qos)
            writer.write(channel, log_ns, data)
    return directory
