"""QoS profiles of the topic contract (docs/design.md §3 "QoS")."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Queue depth for lockstep streams: deep enough that a burst of ticks is never dropped.
LOCKSTEP_DEPTH = 1000


def lockstep_qos(depth: int = LOCKSTEP_DEPTH) -> QoSProfile:
    """Reliable, volatile, keep-last ``depth``: every stream in the lockstep tick chain."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


def sensor_qos(depth: int = 10) -> QoSProfile:
    """Best effort, keep-last ``depth`` (≥ 10): mocap and IMU streams in real-time mode."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max(depth, 10),
        reliability=ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )


def latched_qos() -> QoSProfile:
    """Reliable, transient local, depth 1: ``/stvtol/run/info`` and other run-wide facts."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


def stream_qos(lockstep: bool, sensor_like: bool) -> QoSProfile:
    """The profile a stream gets in the given timing mode (docs/design.md §3).

    In lockstep everything is reliable; in real time sensor-like streams are best effort.
    """
    if lockstep or not sensor_like:
        return lockstep_qos()
    return sensor_qos()
