"""ROS-side glue shared by the wind nodes: parameter declaration, odometry decoding, fault
counters published as diagnostics. Nodes only; the cores never import this module."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from numpy.typing import NDArray
from rclpy.exceptions import ParameterException
from rclpy.node import Node

from stvtol_common.node import StvtolNode
from stvtol_common.params import ParameterError, ParamSpec, declare
from stvtol_wind.kernels.odometry import odometry_row

#: Period of throttled warnings [s].
WARN_THROTTLE_S = 2.0


def declare_checked(node: Node, specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """:func:`stvtol_common.params.declare`, with rclpy's own refusals (out-of-range or
    wrong-type start-up values) turned into :class:`ParameterError` so that ``run_node`` prints
    them as ``error: …`` and exits 1."""
    try:
        return declare(node, specs)
    except ParameterException as error:
        raise ParameterError(f"{node.get_name()}: invalid parameter: {error}") from error


def _decoded_odometry(
    message: Odometry,
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """(NED position [m], NED velocity [m/s]) of a ground-truth Odometry, or ``None`` when any
    field is NaN/Inf or ‖q‖ is more than 10⁻³ from 1: the compiled check and rotation
    :func:`stvtol_wind.kernels.odometry.odometry_row`."""
    p = message.pose.pose.position
    q = message.pose.pose.orientation
    v = message.twist.twist.linear
    fields = np.array([p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z], dtype=float)
    position, velocity = np.empty(3), np.empty(3)
    if not odometry_row(fields, position, velocity):
        return None
    return position, velocity


def odometry_position(message: Odometry) -> NDArray[np.float64] | None:
    """NED position [m] of a ground-truth Odometry, or ``None`` when the message is invalid
    (the same check as :func:`odometry_position_velocity`)."""
    decoded = _decoded_odometry(message)
    return None if decoded is None else decoded[0]


def odometry_position_velocity(
    message: Odometry,
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """NED position [m] and NED velocity [m/s] of a ground-truth Odometry, or ``None`` when
    any field is NaN/Inf or the quaternion is not a unit quaternion.

    twist.linear is the body (FRD) velocity (REP-105, docs/design.md §3); it is rotated into NED
    with the normalised orientation quaternion (body FRD → NED).
    """
    return _decoded_odometry(message)


class FaultCounters:
    """Named fault counters reported as a ``DiagnosticArray`` (level WARN once any is > 0)."""

    def __init__(self, node: StvtolNode, names: Iterable[str]) -> None:
        self._node = node
        self.counts: Counter[str] = Counter({name: 0 for name in names})

    def count(self, name: str, message: str) -> None:
        """Increment ``name`` and log ``message`` as a throttled warning."""
        self.counts[name] += 1
        self._node.get_logger().warning(
            f"{message} ({name}: {self.counts[name]} so far)",
            throttle_duration_sec=WARN_THROTTLE_S,
        )

    def status(self, extra: dict[str, str] | None = None) -> DiagnosticArray:
        """The counters, ``extra`` key/values and the node's undecodable samples (a
        :class:`~stvtol_common.node.StvtolNode`'s ``undecodable <topic>`` entries) as one
        DiagnosticStatus."""
        undecodable = self._node.undecodable_status()
        faulty = any(self.counts.values()) or bool(undecodable)
        status = DiagnosticStatus(
            level=DiagnosticStatus.WARN if faulty else DiagnosticStatus.OK,
            name=self._node.get_fully_qualified_name(),
            message="input faults seen" if faulty else "ok",
            hardware_id="simulation",
            values=[KeyValue(key=k, value=str(v)) for k, v in sorted(self.counts.items())]
            + [KeyValue(key=k, value=v) for k, v in sorted({**(extra or {}),
                                                            **undecodable}.items())],
        )
        array = DiagnosticArray(status=[status])
        array.header.stamp = self._node.get_clock().now().to_msg()
        return array
