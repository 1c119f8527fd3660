"""``setpoint`` node: publishes ``/stvtol/setpoint`` (PoseStamped, ``map_ned``) (docs/design.md §3).

Event-driven in lockstep: one setpoint per ``/clock`` tick, stamped with the clock time and
evaluated there (hover, step, sine or a YAML waypoint list; :mod:`stvtol_control.setpoints`).
With ``lockstep: false`` a wall timer publishes at ``rate_hz`` with node time. Orientation is
left as identity (a position target; the controller derives the attitude).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from geometry_msgs.msg import PoseStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMessage

from stvtol_common import wire
from stvtol_common.entry import run_node
from stvtol_common.frames import MAP_NED
from stvtol_common.node import StvtolNode
from stvtol_common.params import ParamSpec, attach_validator, declare
from stvtol_common.qos import lockstep_qos
from stvtol_common.timing import stamp_to_seconds
from stvtol_control.setpoints import SETPOINT_KINDS, Setpoint, load_waypoints

PARAMETERS = (
    ParamSpec("kind", "hover", "Setpoint program.", choices=SETPOINT_KINDS, read_only=True),
    ParamSpec("position", [0.0, 0.0, 0.0], "Hover point / step start / sine centre (NED m).",
              read_only=True),
    ParamSpec("step_to", [0.0, 0.0, -1.0], "Step target (NED m).", read_only=True),
    ParamSpec("step_time_s", 1.0, "Step time [s].", 0.0, 1e6, read_only=True),
    ParamSpec("sine_axis", "z", "Sine axis.", choices=("x", "y", "z"), read_only=True),
    ParamSpec("sine_amplitude_m", 0.5, "Sine amplitude [m].", -100.0, 100.0, read_only=True),
    ParamSpec("sine_period_s", 10.0, "Sine period [s].", 0.01, 1e6, read_only=True),
    ParamSpec("waypoint_file", "", "YAML waypoint list (kind waypoints).", read_only=True),
    ParamSpec("lockstep", True, "Publish per /clock tick (else on a wall timer).",
              read_only=True),
    ParamSpec("rate_hz", 50.0, "Real-time publishing rate [Hz].", 0.1, 1000.0, read_only=True),
)


class SetpointNode(StvtolNode):
    """See the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("setpoint", **kwargs)
        cfg = declare(self, PARAMETERS)
        attach_validator(self, PARAMETERS)
        times, points, interpolation = (), (), "linear"
        if cfg["kind"] == "waypoints":
            if not cfg["waypoint_file"]:
                raise ValueError("setpoint: kind 'waypoints' needs 'waypoint_file'")
            times, points, interpolation = load_waypoints(cfg["waypoint_file"])
        self.setpoint = Setpoint(
            kind=cfg["kind"], position=tuple(cfg["position"]), step_to=tuple(cfg["step_to"]),
            step_time=cfg["step_time_s"], sine_axis=cfg["sine_axis"],
            sine_amplitude=cfg["sine_amplitude_m"], sine_period=cfg["sine_period_s"],
            waypoint_times=times, waypoint_positions=points, interpolation=interpolation)
        self.publisher = self.create_publisher(PoseStamped, "/stvtol/setpoint", lockstep_qos())
        self.published = 0
        if cfg["lockstep"]:
            clock_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
            self.create_subscription(ClockMessage, "/clock", self._on_clock, clock_qos)
        else:
            self.create_timer(1.0 / cfg["rate_hz"], self._on_timer)

    def _on_clock(self, message: ClockMessage) -> None:
        self._publish(message.clock)

    def _on_timer(self) -> None:
        self._publish(self.get_clock().now().to_msg())

    def _publish(self, stamp: Any) -> None:
        target = self.setpoint.at(stamp_to_seconds(stamp))
        self.publisher.publish(wire.pose_stamped(stamp, MAP_NED, target, (0.0, 0.0, 0.0, 1.0)))
        self.published += 1


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point: ``setpoint --ros-args …``."""
    raise SystemExit(run_node(lambda: SetpointNode(), argv))
