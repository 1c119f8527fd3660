"""``fawg`` node: the fan-array wind generator (docs/design.md §3, §4, §6; paper §4.3).

Subscribes ``/stvtol/ground_truth/odom``; on every tick it advances the FAWG model
(:class:`stvtol_wind.fawg_generator.FanArrayWindGenerator`) to the tick's stamp, publishes the
fan commands that fell due (``/fawg/fan_command``, std_msgs/Float32MultiArray, duty 0..1,
row-major (R, C) with the layout labelled ``fan_row_bottom_to_top`` × ``fan_col_west_to_east``,
one message per 100 ms of sim time at 10 Hz) and the wind at the vehicle's true position
(``/wind/fawg/velocity``, geometry_msgs/Vector3Stamped, NED [m/s], frame ``map_ned``, stamped
exactly like the odometry).

Start/stop: ``~/start`` and ``~/stop`` (std_srvs/Trigger) take effect at the next tick:
start (re)runs the profile from its beginning, stop commands all fans to 0 (they spin down
with their lag). With ``autostart`` the profile starts at the first tick.

Lockstep (``lockstep: true``): event-driven on the odometry. Real time: a timer at
``rate_hz`` on the node clock (sim time when ``use_sim_time``) uses the latest state; fan
commands follow the same 10 Hz grid of that clock. Faults (NaN/Inf state → last valid state;
repeated stamp → same answer re-sent; older stamp → ignored; no state yet in real time →
no wind sample) are counted on ``/fawg/status`` and logged (throttled).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from std_msgs.msg import Float32MultiArray, MultiArrayDimension, MultiArrayLayout
from std_srvs.srv import Trigger

from stvtol_common import wire
from stvtol_common.entry import run_node
from stvtol_common.frames import MAP_NED
from stvtol_common.node import StvtolNode
from stvtol_common.params import ParameterError, ParamSpec, attach_validator
from stvtol_common.qos import lockstep_qos, stream_qos
from stvtol_common.timing import stamp_to_nanoseconds
from stvtol_wind.fawg_generator import FanArraySettings, FanArrayWindGenerator, FanCommand
from stvtol_wind.fawg_geometry import FanArrayGeometry
from stvtol_wind.fawg_profile import BUILTIN_PROFILES, load_profile
from stvtol_wind.node_support import FaultCounters, declare_checked, odometry_position

ODOM_TOPIC = "/stvtol/ground_truth/odom"
WIND_TOPIC = "/wind/fawg/velocity"
COMMAND_TOPIC = "/fawg/fan_command"
STATUS_TOPIC = "/fawg/status"
ROW_LABEL = "fan_row_bottom_to_top"
COL_LABEL = "fan_col_west_to_east"

SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("lockstep", True, "Answer each ground-truth tick (true) or run on a timer "
              "(false, real time).", read_only=True),
    ParamSpec("rate_hz", 200.0, "Real-time wind rate [Hz] (lockstep: unused).",
              minimum=1.0, maximum=2000.0, read_only=True),
    ParamSpec("seed", 0, "Seed of the profile turbulence.", minimum=0, maximum=2**31 - 1,
              read_only=True),
    ParamSpec("status_period_ticks", 200, "Publish the status every this many ticks.",
              minimum=1, maximum=1_000_000, read_only=True),
    ParamSpec("profile", "paper", "Profile program: a built-in name "
              f"({', '.join(BUILTIN_PROFILES)}) or the path of a YAML profile file.",
              read_only=True),
    ParamSpec("autostart", True, "Start the profile at the first tick (else wait for "
              "~/start).", read_only=True),
    ParamSpec("command_rate_hz", 10.0, "Fan command rate [Hz] of sim time.", minimum=0.1,
              maximum=1000.0, read_only=True),
    ParamSpec("module_rows", 4, "Modules stacked vertically.", minimum=1, maximum=100,
              read_only=True),
    ParamSpec("module_cols", 4, "Modules side by side.", minimum=1, maximum=100,
              read_only=True),
    ParamSpec("fans_per_module_rows", 3, "Fan rows per module.", minimum=1, maximum=100,
              read_only=True),
    ParamSpec("fans_per_module_cols", 3, "Fan columns per module.", minimum=1, maximum=100,
              read_only=True),
    ParamSpec("fan_pitch", 0.10, "Fan centre-to-centre spacing [m].", minimum=1e-3,
              maximum=10.0, read_only=True),
    ParamSpec("wall_center_ned", [1.5, 0.0, -1.0], "Centre of the fan wall (NED) [m]; the wall "
              "is the plane x = wall_center_ned[0], blowing along -x (before wall_azimuth_deg).",
              read_only=True),
    ParamSpec("wall_azimuth_deg", 0.0, "Azimuth [deg] the wind comes from: the wall is turned "
              "by this angle about the vertical through the NED origin (0 = north, blowing -x; "
              "crosswind studies).", minimum=-360.0, maximum=360.0, read_only=True),
    ParamSpec("max_outlet_speed", 10.0, "Fan outlet speed at duty 1 [m/s].", minimum=0.1,
              maximum=100.0, read_only=True),
    ParamSpec("spin_up_time_constant", 0.3, "Fan first-order spin-up/down lag [s].",
              minimum=0.0, maximum=100.0, read_only=True),
    ParamSpec("spread_rate", 0.11, "Jet width growth db/dd (b = b0 + k d).", minimum=1e-3,
              maximum=10.0, read_only=True),
)
FAULTS = ("invalid_state", "duplicate_tick", "out_of_order_tick", "missing_state")


class FawgNode(StvtolNode):
    """The ``fawg`` node (see the module docstring); ``**kwargs`` go to ``Node``."""

    kernel_modules = ("stvtol_wind.kernels",)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("fawg", **kwargs)
        values = declare_checked(self, SPECS)
        self._values = values
        self._lockstep = bool(values["lockstep"])
        try:
            geometry = FanArrayGeometry(
                module_rows=values["module_rows"],
                module_cols=values["module_cols"],
                fans_per_module_rows=values["fans_per_module_rows"],
                fans_per_module_cols=values["fans_per_module_cols"],
                fan_pitch=values["fan_pitch"],
                wall_center_ned=tuple(float(v) for v in values["wall_center_ned"]),
                azimuth_deg=float(values["wall_azimuth_deg"]),
            )
            settings = FanArraySettings(
                max_outlet_speed=values["max_outlet_speed"],
                spin_up_time_constant=values["spin_up_time_constant"],
                spread_rate=values["spread_rate"],
                command_rate_hz=values["command_rate_hz"],
            )
            profile = load_profile(str(values["profile"]))
            self._generator = FanArrayWindGenerator(
                geometry, profile, settings, seeds=int(values["seed"]), start_ns=None
            )
        except (ValueError, TypeError) as error:
            raise ParameterError(f"{self.get_name()}: invalid parameter: {error}") from error
        attach_validator(self, SPECS)

        self._faults = FaultCounters(self, FAULTS)
        self._faults_reported = 0
        self._ticks = 0
        self._commands_published = 0
        self._pending: str | None = "start" if values["autostart"] else None
        self._last_stamp_ns: int | None = None
        self._last_wind: object | None = None  # a stvtol_common.wire Vector3Stamped
        self._position = np.zeros(3)
        self._have_state = False
        self._layout = MultiArrayLayout(
            dim=[
                MultiArrayDimension(label=ROW_LABEL, size=geometry.rows,
                                    stride=geometry.fan_count),
                MultiArrayDimension(label=COL_LABEL, size=geometry.cols, stride=geometry.cols),
            ],
            data_offset=0,
        )

        self._wind_publisher = self.create_publisher(
            Vector3Stamped, WIND_TOPIC, stream_qos(self._lockstep, sensor_like=False)
        )
        self._command_publisher = self.create_publisher(
            Float32MultiArray, COMMAND_TOPIC, lockstep_qos()
        )
        self._status_publisher = self.create_publisher(DiagnosticArray, STATUS_TOPIC, 10)
        self.create_subscription(Odometry, ODOM_TOPIC, self._on_odometry, lockstep_qos())
        self.create_service(Trigger, "~/start", self._on_start)
        self.create_service(Trigger, "~/stop", self._on_stop)
        if not self._lockstep:
            self.create_timer(1.0 / float(values["rate_hz"]), self._on_timer)

    # ----------------------------------------------------------------- services
    def _on_start(self, _request: Trigger.Request, response: Trigger.Response) -> Any:
        self._pending = "start"
        response.success = True
        response.message = (
            f"profile '{self._generator.profile.name}' (re)starts from t = 0 at the next tick"
        )
        return response

    def _on_stop(self, _request: Trigger.Request, response: Trigger.Response) -> Any:
        self._pending = "stop"
        response.success = True
        response.message = "all fans commanded to 0 from the next tick"
        return response

    # ----------------------------------------------------------------- inputs
    def _on_odometry(self, message: Odometry) -> None:
        position = odometry_position(message)  # the wind depends on the position only
        if position is None:
            self._faults.count(
                "invalid_state",
                f"{ODOM_TOPIC} at stamp {stamp_to_nanoseconds(message.header.stamp)} ns has "
                "NaN/Inf or a non-unit quaternion; using the last valid position",
            )
        else:
            self._position = position
            self._have_state = True
        if self._lockstep:
            self._tick(stamp_to_nanoseconds(message.header.stamp), message.header.stamp)

    def _on_timer(self) -> None:
        now = self.get_clock().now()
        self._tick(now.nanoseconds, now.to_msg())

    # ----------------------------------------------------------------- tick
    def _tick(self, stamp_ns: int, stamp: object) -> None:  # stamp: sec, nanosec
        if self._last_stamp_ns is not None:
            if stamp_ns == self._last_stamp_ns:
                self._faults.count("duplicate_tick", f"tick {stamp_ns} ns repeated; re-sent")
                if self._last_wind is not None:
                    self._wind_publisher.publish(self._last_wind)
                self._publish_status_if_due()
                return
            if stamp_ns < self._last_stamp_ns:
                self._faults.count(
                    "out_of_order_tick",
                    f"tick {stamp_ns} ns is older than {self._last_stamp_ns} ns; ignored",
                )
                self._publish_status_if_due()
                return
        if self._pending == "start":
            self._generator.start(stamp_ns)
        elif self._pending == "stop":
            self._generator.stop()
        self._pending = None
        for command in self._generator.advance(stamp_ns):
            self._publish_command(command)
        self._last_stamp_ns = stamp_ns
        self._ticks += 1
        if self._lockstep or self._have_state:
            wind = self._generator.wind_at(self._position)
            message = wire.vector3_stamped(stamp, MAP_NED, wind)
            self._wind_publisher.publish(message)
            self._last_wind = message
        else:
            self._faults.count("missing_state", f"no valid {ODOM_TOPIC} yet; no wind sample")
        self._publish_status_if_due()

    def _publish_command(self, command: FanCommand) -> None:
        message = Float32MultiArray(layout=self._layout)
        message.data = np.asarray(command.duty, dtype=np.float32).reshape(-1).tolist()
        self._command_publisher.publish(message)
        self._commands_published += 1

    def _publish_status_if_due(self) -> None:
        total_faults = sum(self._faults.counts.values())
        period = int(self._values["status_period_ticks"])
        if total_faults != self._faults_reported or self._ticks % period == 0:
            self._faults_reported = total_faults
            profile_time = (
                self._generator.profile_time(self._last_stamp_ns)
                if self._last_stamp_ns is not None
                else None
            )
            extra = {
                "profile": self._generator.profile.name,
                "running": str(self._generator.running),
                "profile_time_s": "none" if profile_time is None else f"{profile_time:.3f}",
                "commands_published": str(self._commands_published),
                "saturated_commands": str(self._generator.saturated_commands),
                "ticks": str(self._ticks),
            }
            self._status_publisher.publish(self._faults.status(extra))

    @property
    def fault_counts(self) -> dict[str, int]:
        """Input-fault counters (also on the status topic)."""
        return dict(self._faults.counts)

    @property
    def commands_published(self) -> int:
        """Number of fan commands published so far."""
        return self._commands_published


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point: ``fawg --ros-args …``."""
    return run_node(lambda: FawgNode(), argv)


if __name__ == "__main__":
    sys.exit(main())


