"""``dryden`` node: Dryden turbulence at the vehicle, one sample per lockstep tick
(docs/design.md §3, §4, §6).

mode ``velocity``: subscribes ``/stvtol/ground_truth/odom`` and answers every tick with
``/wind/dryden/velocity`` (geometry_msgs/Vector3Stamped, NED [m/s], frame ``map_ned``) stamped
exactly like the odometry, evaluated at the tick's true altitude and airspeed
(:class:`stvtol_wind.dryden_wind.DrydenWind`).
mode ``lumped``: answers every tick with ``/wind/dryden/lumped`` (geometry_msgs/AccelStamped:
accel.angular.y = d_q [rad/s²], accel.linear.z = d_w [m/s²], frame ``map_ned``) from
:class:`stvtol_wind.lumped.LumpedDryden`.

Lockstep (``lockstep: true``): event-driven on the odometry; Δt is the stamp difference of
consecutive ticks (tick 0 gives the stationary initial sample). A repeated stamp is answered
again with the same sample (the random stream does not advance); an older stamp is ignored;
NaN/Inf or non-unit-quaternion states are replaced by the last valid state. Each is counted
on ``/wind/dryden/status`` (diagnostic_msgs/DiagnosticArray) and logged (throttled).
Real time (``lockstep: false``): a timer at ``rate_hz`` on the node clock (sim time when
``use_sim_time``) samples at the latest state.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter

from stvtol_common import wire
from stvtol_common.entry import run_node
from stvtol_common.frames import MAP_NED
from stvtol_common.node import StvtolNode
from stvtol_common.params import ParameterError, ParamSpec, attach_validator
from stvtol_common.qos import lockstep_qos, stream_qos
from stvtol_common.timing import (
    NANOSECONDS_PER_SECOND,
    stamp_to_nanoseconds,
)
from stvtol_wind.dryden_wind import SHAPING_CHOICES, DrydenWind, DrydenWindParameters
from stvtol_wind.lumped import D_Q, D_W, LumpedDryden, LumpedDrydenParameters
from stvtol_wind.node_support import (
    FaultCounters,
    declare_checked,
    odometry_position,
    odometry_position_velocity,
)

MODE_VELOCITY, MODE_LUMPED = "velocity", "lumped"
ODOM_TOPIC = "/stvtol/ground_truth/odom"
VELOCITY_TOPIC = "/wind/dryden/velocity"
LUMPED_TOPIC = "/wind/dryden/lumped"
STATUS_TOPIC = "/wind/dryden/status"

SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("mode", MODE_VELOCITY, "Output: physical wind velocity or the paper's lumped "
              "(d_q, d_w) disturbance.", choices=(MODE_VELOCITY, MODE_LUMPED), read_only=True),
    ParamSpec("lockstep", True, "Answer each ground-truth tick (true) or publish on a timer "
              "(false, real time).", read_only=True),
    ParamSpec("rate_hz", 200.0, "Real-time publish rate [Hz] (lockstep: unused).",
              minimum=1.0, maximum=2000.0, read_only=True),
    ParamSpec("seed", 0, "Seed of the run's random generator.", minimum=0, maximum=2**31 - 1,
              read_only=True),
    ParamSpec("status_period_ticks", 200, "Publish the status every this many samples.",
              minimum=1, maximum=1_000_000, read_only=True),
    ParamSpec("wind_speed_20ft", 5.0, "MIL-F-8785C W20: wind speed at 20 ft (6.096 m) [m/s]; "
              "sigma_w = 0.1*W20.", minimum=0.0, maximum=50.0),
    ParamSpec("shaping", "dryden", "Shaping filters: 'dryden' (u 1st order, v/w 2nd order) or "
              "'first_order' (all 1st order).", choices=SHAPING_CHOICES, read_only=True),
    ParamSpec("min_airspeed", 1.0, "Floor V_min of the turbulence convection speed [m/s].",
              minimum=1e-3, maximum=100.0),
    ParamSpec("mean_wind_speed", 0.0, "Mean wind speed [m/s].", minimum=0.0, maximum=50.0),
    ParamSpec("mean_wind_from_direction", 0.0, "Azimuth the mean wind blows FROM [rad], "
              "clockwise from north; 0 = from north (blows along -x).",
              minimum=-2.0 * np.pi, maximum=2.0 * np.pi),
    ParamSpec("altitude_offset", 0.0, "Height of the NED origin above ground [m]; altitude = "
              "altitude_offset - z.", minimum=-1.0e4, maximum=1.0e4),
    ParamSpec("sigma_q", 1.0, "Lumped d_q intensity [rad/s^2].", minimum=0.0, maximum=1.0e3),
    ParamSpec("length_q", 10.0, "Lumped d_q scale length L_q [m].", minimum=1e-3,
              maximum=1.0e5),
    ParamSpec("sigma_w", 0.5, "Lumped d_w intensity [m/s^2].", minimum=0.0, maximum=1.0e3),
    ParamSpec("length_w", 20.0, "Lumped d_w scale length L_w [m].", minimum=1e-3,
              maximum=1.0e5),
    ParamSpec("airspeed", 5.0, "Lumped mode airspeed V [m/s] (correlation time L/V).",
              minimum=1e-3, maximum=1.0e3),
)

DRYDEN_KEYS = ("wind_speed_20ft", "shaping", "min_airspeed", "mean_wind_speed",
               "mean_wind_from_direction", "altitude_offset")
LUMPED_KEYS = ("sigma_q", "length_q", "sigma_w", "length_w", "airspeed")
FAULTS = ("invalid_state", "duplicate_tick", "out_of_order_tick", "missing_state")


def _dryden_parameters(values: Mapping[str, Any]) -> DrydenWindParameters:
    return DrydenWindParameters(**{key: values[key] for key in DRYDEN_KEYS})


def _lumped_parameters(values: Mapping[str, Any]) -> LumpedDrydenParameters:
    return LumpedDrydenParameters(**{key: values[key] for key in LUMPED_KEYS})


class DrydenNode(StvtolNode):
    """The ``dryden`` node (see the module docstring); ``**kwargs`` go to ``Node``."""

    kernel_modules = ("stvtol_wind.kernels",)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("dryden", **kwargs)
        self._values = declare_checked(self, SPECS)
        self._mode = self._values["mode"]
        self._lockstep = bool(self._values["lockstep"])
        seed = int(self._values["seed"])
        try:
            if self._mode == MODE_VELOCITY:
                self._dryden: DrydenWind | None = DrydenWind(
                    _dryden_parameters(self._values), seed,
                    altitude_m=self._values["altitude_offset"],
                )
                self._lumped: LumpedDryden | None = None
            else:
                self._dryden = None
                self._lumped = LumpedDryden(_lumped_parameters(self._values), seed)
        except ValueError as error:
            raise ParameterError(f"{self.get_name()}: invalid parameter {error}") from error
        attach_validator(self, SPECS, check=self._check_change)
        self.add_post_set_parameters_callback(self._apply_change)

        self._faults = FaultCounters(self, FAULTS)
        self._faults_reported = 0
        self._samples = 0
        self._last_stamp_ns: int | None = None
        self._last_message: object | None = None  # a stvtol_common.wire sample
        self._position = np.zeros(3)
        self._velocity = np.zeros(3)
        self._have_state = False

        out_qos = stream_qos(self._lockstep, sensor_like=False)
        if self._mode == MODE_VELOCITY:
            self._publisher = self.create_publisher(Vector3Stamped, VELOCITY_TOPIC, out_qos)
        else:
            self._publisher = self.create_publisher(AccelStamped, LUMPED_TOPIC, out_qos)
        self._status_publisher = self.create_publisher(DiagnosticArray, STATUS_TOPIC, 10)
        self.create_subscription(Odometry, ODOM_TOPIC, self._on_odometry, lockstep_qos())
        if not self._lockstep:
            self.create_timer(1.0 / float(self._values["rate_hz"]), self._on_timer)

    # ----------------------------------------------------------------- parameters
    def _check_change(self, proposed: Mapping[str, Any]) -> str | None:
        merged = {**self._values, **proposed}
        try:
            _dryden_parameters(merged)
            _lumped_parameters(merged)
        except ValueError as error:
            return str(error)
        return None

    def _apply_change(self, parameters: Sequence[Parameter]) -> None:
        self._values.update({p.name: p.value for p in parameters})
        if self._dryden is not None:
            self._dryden.set_parameters(_dryden_parameters(self._values))
        if self._lumped is not None:
            self._lumped.set_parameters(_lumped_parameters(self._values))

    # ----------------------------------------------------------------- inputs
    def _on_odometry(self, message: Odometry) -> None:
        if self._dryden is not None:
            decoded = odometry_position_velocity(message)
        else:  # lumped: the state is only checked (no velocity rotation needed)
            position = odometry_position(message)
            decoded = None if position is None else (position, self._velocity)
        if decoded is None:
            self._faults.count(
                "invalid_state",
                f"{ODOM_TOPIC} at stamp {stamp_to_nanoseconds(message.header.stamp)} ns has "
                "NaN/Inf or a non-unit quaternion; using the last valid state",
            )
        else:
            self._position, self._velocity = decoded
            self._have_state = True
        if self._lockstep:
            self._answer(stamp_to_nanoseconds(message.header.stamp), message.header.stamp)

    def _on_timer(self) -> None:
        now = self.get_clock().now()
        if self._mode == MODE_VELOCITY and not self._have_state:
            self._faults.count("missing_state", f"no valid {ODOM_TOPIC} yet; not publishing")
            self._publish_status_if_due()
            return
        self._answer(now.nanoseconds, now.to_msg())

    # ----------------------------------------------------------------- output
    def _answer(self, stamp_ns: int, stamp: Time) -> None:
        if self._last_stamp_ns is not None:
            if stamp_ns == self._last_stamp_ns and self._last_message is not None:
                self._faults.count("duplicate_tick", f"tick {stamp_ns} ns repeated; re-sent")
                self._publisher.publish(self._last_message)
                self._publish_status_if_due()
                return
            if stamp_ns < self._last_stamp_ns:
                self._faults.count(
                    "out_of_order_tick",
                    f"tick {stamp_ns} ns is older than {self._last_stamp_ns} ns; ignored",
                )
                self._publish_status_if_due()
                return
            dt = (stamp_ns - self._last_stamp_ns) / NANOSECONDS_PER_SECOND
        else:
            dt = 0.0
        message = self._sample(dt, stamp)
        self._publisher.publish(message)
        self._last_stamp_ns = stamp_ns
        self._last_message = message
        self._samples += 1
        self._publish_status_if_due()

    def _sample(self, dt: float, stamp: object) -> object:
        """The next sample stamped ``stamp`` (a :mod:`stvtol_common.wire` object): wind
        velocity [m/s, NED] as Vector3Stamped, or the lumped disturbance as AccelStamped
        (angular.y = d_q [rad/s²], linear.z = d_w [m/s²])."""
        if self._dryden is not None:
            wind = self._dryden.step_at(dt, self._position, self._velocity)
            return wire.vector3_stamped(stamp, MAP_NED, wind)
        assert self._lumped is not None
        disturbance = self._lumped.step(dt) if self._samples > 0 else self._lumped.value
        return wire.accel_stamped(stamp, MAP_NED, (0.0, 0.0, disturbance[D_W]),
                                  (0.0, disturbance[D_Q], 0.0))

    def _publish_status_if_due(self) -> None:
        total_faults = sum(self._faults.counts.values())
        period = int(self._values["status_period_ticks"])
        if total_faults != self._faults_reported or self._samples % period == 0:
            self._faults_reported = total_faults
            self._status_publisher.publish(
                self._faults.status({"mode": self._mode, "samples": str(self._samples)})
            )

    @property
    def fault_counts(self) -> dict[str, int]:
        """Input-fault counters (also on the status topic)."""
        return dict(self._faults.counts)

    @property
    def samples_published(self) -> int:
        """Number of distinct samples published so far."""
        return self._samples


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point: ``dryden --ros-args …``."""
    return run_node(lambda: DrydenNode(), argv)


if __name__ == "__main__":
    sys.exit(main())
