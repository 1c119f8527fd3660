"""Topic contract facts the recorder and player need (docs/design.md §3), as plain data.

The recorder subscribes to contract topics as soon as it starts (their types are known here), so
the first tick of a lockstep run is never missed; any other topic is discovered from the graph.
"""

from __future__ import annotations

from collections.abc import Iterable

RUN_INFO_TOPIC = "/stvtol/run/info"

#: topic → ROS 2 type name of every fixed-name topic of docs/design.md §3 (plus the controller
#: reference extension agreed for the analysis).
CONTRACT_TYPES: dict[str, str] = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/stvtol/ground_truth/odom": "nav_msgs/msg/Odometry",
    "/stvtol/ground_truth/disturbance": "geometry_msgs/msg/AccelStamped",
    "/stvtol/imu": "sensor_msgs/msg/Imu",
    "/stvtol/odom": "nav_msgs/msg/Odometry",
    "/stvtol/mocap/status": "diagnostic_msgs/msg/DiagnosticArray",
    "/wind/dryden/velocity": "geometry_msgs/msg/Vector3Stamped",
    "/wind/fawg/velocity": "geometry_msgs/msg/Vector3Stamped",
    "/wind/dryden/lumped": "geometry_msgs/msg/AccelStamped",
    "/fawg/fan_command": "std_msgs/msg/Float32MultiArray",
    "/stvtol/setpoint": "geometry_msgs/msg/PoseStamped",
    "/stvtol/observer/state": "nav_msgs/msg/Odometry",
    "/stvtol/observer/disturbance": "geometry_msgs/msg/AccelStamped",
    "/stvtol/controller/reference": "nav_msgs/msg/Odometry",
    "/stvtol/actuators/command": "sensor_msgs/msg/JointState",
    RUN_INFO_TOPIC: "std_msgs/msg/String",
}

#: Topics whose publishers are transient local (latched): subscribe with a matching durability.
LATCHED_TOPICS = frozenset({RUN_INFO_TOPIC})

#: What the recorder takes by default: every stvtol stream and sim time.
DEFAULT_PREFIXES = ("/stvtol", "/wind", "/fawg", "/mocap", "/clock")


def normalise_topic(topic: str) -> str:
    """``topic`` with exactly one leading slash and no trailing slash (``"a/b/"`` → ``"/a/b"``)."""
    stripped = topic.strip().strip("/")
    return "/" + stripped


def under_prefix(topic: str, prefix: str) -> bool:
    """True when ``topic`` is ``prefix`` itself or lies below it by whole name segments.

    ``/stvtol`` matches ``/stvtol/imu`` but not ``/stvtolx``; the prefix ``/`` matches all.
    """
    prefix = normalise_topic(prefix)
    if prefix == "/":
        return True
    return topic == prefix or topic.startswith(prefix + "/")


def wanted(topic: str, topics: Iterable[str], prefixes: Iterable[str]) -> bool:
    """True when ``topic`` is listed explicitly or lies under one of ``prefixes``."""
    return topic in set(topics) or any(under_prefix(topic, p) for p in prefixes)


def selection(topics: Iterable[str], prefixes: Iterable[str]) -> tuple[list[str], list[str]]:
    """A node's ``topics`` and ``prefixes`` parameters without empty entries, topics normalised
    (what :func:`wanted` is given)."""
    return ([normalise_topic(t) for t in topics if t.strip()],
            [p for p in prefixes if p.strip()])


def parse_remappings(entries: Iterable[str]) -> dict[str, str]:
    """``["/a:=/b", …]`` → ``{"/a": "/b"}``; raises ``ValueError`` naming a malformed entry."""
    mapping: dict[str, str] = {}
    for entry in entries:
        source, sep, target = entry.partition(":=")
        if not sep or not source.strip() or not target.strip():
            raise ValueError(f"remapping {entry!r} is not of the form '/from:=/to'")
        mapping[normalise_topic(source)] = normalise_topic(target)
    return mapping
