"""``observer`` node: SCFO / LESO / LESOF on the ROS graph (docs/design.md §3, §4, §7).

Triggered per tick by ``/stvtol/imu`` (stamped t_k). Tick k is processed once it holds the
previous tick's command (stamped t_{k−1}; tick 0 uses the still-air trim) and, when the
:class:`~stvtol_control.tick_gate.OdomSchedule` expects one, the odometry captured at tick
k − ℓ (waited for at most ``odom_wait_timeout_s`` of wall time, in lockstep and in real time,
where it keeps a capture that arrives just after the IMU from missing its tick; then the tick
only predicts and ``odom_missing`` is counted). The newest odometry not yet used corrects the
estimate; without a new one the observer predicts. Outputs, stamped t_k:
``/stvtol/observer/state`` (Odometry, child_frame_id ``map_ned``: inertial velocities; x̂, û
are the newest measured x and NED u) and ``/stvtol/observer/disturbance`` (AccelStamped; d_u
is not estimated and is 0).
The estimate starts from the first odometry sample and the trim (x̂₁ = its (θ, z), x̂₂ = its
(q, w), x̂₃ holding the tick-0 trim command, actuator model at rest there); ticks before it
only predict (see :mod:`stvtol_control.observers`).
Odometry older than ``odom_timeout_s`` marks the status STALE (the estimate keeps predicting).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Header

from stvtol_common import wire
from stvtol_common.entry import run_node
from stvtol_common.frames import MAP_NED
from stvtol_common.node import StvtolNode
from stvtol_common.params import ParamSpec, attach_validator, declare
from stvtol_common.qos import lockstep_qos, stream_qos
from stvtol_common.timing import TickClock
from stvtol_control.allocation import longitudinal_of
from stvtol_control.gains import ObserverStabilityError
from stvtol_control.messages import (
    ControlEncoders,
    command_from_positions,
    measurement_from_fields,
)
from stvtol_control.model import ChannelModel
from stvtol_control.observers import OBSERVER_KINDS, Observer, ObserverConfig, make_observer
from stvtol_control.tick_gate import TIMEOUT_POLL_S, OdomSchedule
from stvtol_dynamics.parameters import load_vehicle_parameters

LOG_THROTTLE_S = 2.0
#: y of a tick without a new measurement: the observer only predicts.
_NO_MEASUREMENT = (math.nan, math.nan)

PARAMETERS = (
    ParamSpec("kind", "scfo", "Observer: scfo, leso or lesof (switchable at runtime; the new "
              "observer takes over the estimate).", choices=OBSERVER_KINDS),
    ParamSpec("omega_o", 30.0, "Observer bandwidth ω_o [rad/s]; refused when the discrete "
              "observer would be unstable.", 0.1, 2000.0),
    ParamSpec("fal_delta_pitch", 0.02, "LESOF δ_f of the θ channel [rad].", 1e-5, 10.0),
    ParamSpec("fal_delta_altitude", 0.01, "LESOF δ_f of the z channel [m].", 1e-5, 10.0),
    ParamSpec("use_jacobians", True, "SCFO: embed J₁, J₂ (ablation switch)."),
    ParamSpec("use_rate_state", True, "SCFO: use the rate state x̂₄ (ablation switch)."),
    ParamSpec("actuator_model", True, "Feed the model the nominal servo/motor lag state instead "
              "of the raw command (needed by the ESMC in wind; false = plain docs/design.md §7)."),
    ParamSpec("control_rate_hz", 200.0, "Tick rate [Hz] (Δt of the observer).", 1.0, 2000.0,
              read_only=True),
    ParamSpec("vehicle_file", "", "Vehicle YAML of the nominal model; empty = default.",
              read_only=True),
    ParamSpec("lockstep", True, "Lockstep: reliable QoS, wait for the tick's inputs.",
              read_only=True),
    ParamSpec("odom_topic", "/stvtol/odom", "Odometry input.", read_only=True),
    ParamSpec("odom_divisor", 1, "Ticks per mocap sample (0 = never wait for odometry).", 0,
              1000, read_only=True),
    ParamSpec("odom_latency_ticks", 0, "Mocap latency [ticks].", 0, 1000, read_only=True),
    ParamSpec("odom_wait_timeout_s", 0.2, "Wall time [s] a tick waits for expected odometry.",
              0.0, 60.0),
    ParamSpec("command_wait_timeout_s", 0.5, "Wall time [s] a tick waits for the previous "
              "command before using the last one.", 0.0, 60.0),
    ParamSpec("odom_timeout_s", 0.1, "Sim-time age [s] of the newest odometry that is stale.",
              0.001, 60.0),
)


class ObserverNode(StvtolNode):
    """See the module docstring."""

    kernel_modules = ("stvtol_control.kernels",)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("observer", **kwargs)
        self.config = declare(self, PARAMETERS)
        cfg = self.config
        self.tick_clock = TickClock(cfg["control_rate_hz"])
        self.dt = self.tick_clock.period_s
        self.model = ChannelModel(load_vehicle_parameters(cfg["vehicle_file"] or None))
        self.schedule = OdomSchedule(cfg["odom_divisor"], cfg["odom_latency_ticks"])
        self.observer: Observer = self._build(cfg)  # raises ObserverStabilityError (ValueError)
        attach_validator(self, PARAMETERS, self._check_change)
        self.add_post_set_parameters_callback(self._apply_change)
        self.trim_command = self.model.trim.command()
        self.pending: dict[int, float] = {}  # tick → wall time its trigger arrived
        self.commands: dict[int, np.ndarray] = {}
        self.odometry: dict[int, Any] = {}  # capture stamp ns → Measurement
        self.latest = None  # newest measurement received
        self.used_stamp_ns = -1
        self.next_tick = 0
        self.last_command = self.trim_command
        self.counters = {"estimates": 0, "odom_corrections": 0, "predict_only": 0,
                         "odom_missing": 0, "odom_rejected": 0, "command_rejected": 0,
                         "command_missing": 0, "imu_rejected": 0, "stale_ticks": 0}
        self.stale = True
        if not cfg["lockstep"]:
            # Real time: the IMU is best effort; a lost sample's tick is processed when the
            # next one arrives (it only triggers the tick), counted here.
            self.counters["imu_missing"] = 0
        self.encoders = ControlEncoders()
        qos = stream_qos(cfg["lockstep"], sensor_like=True)
        reliable = lockstep_qos()
        # Per-tick inputs read straight from their CDR (stvtol_common.wire's fast paths).
        self.create_subscription(Imu, "/stvtol/imu", self._on_imu, qos, decode=wire.imu_fields)
        self.create_subscription(Odometry, cfg["odom_topic"], self._on_odom,
                                 reliable if cfg["lockstep"] else qos,
                                 decode=wire.odometry_fields)
        self.create_subscription(JointState, "/stvtol/actuators/command", self._on_command,
                                 reliable, decode=wire.joint_state_fields)
        self.state_pub = self.create_publisher(Odometry, "/stvtol/observer/state", reliable)
        self.disturbance_pub = self.create_publisher(AccelStamped,
                                                     "/stvtol/observer/disturbance", reliable)
        self.status_pub = self.create_publisher(DiagnosticArray, "/stvtol/observer/status",
                                                reliable)
        self.create_timer(TIMEOUT_POLL_S, self._process,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"observer ready: {self.observer.kind} ω_o={cfg['omega_o']:g} "
                               f"rad/s, ρ={self.observer.spectral_radius:.4f} at "
                               f"{cfg['control_rate_hz']:g} Hz")

    # -- parameters ------------------------------------------------------------------------
    def _observer_config(self, cfg: Mapping[str, Any]) -> ObserverConfig:
        return ObserverConfig(omega=float(cfg["omega_o"]), dt=self.dt,
                              fal_delta=(float(cfg["fal_delta_pitch"]),
                                         float(cfg["fal_delta_altitude"])),
                              use_jacobians=bool(cfg["use_jacobians"]),
                              use_rate_state=bool(cfg["use_rate_state"]),
                              actuator_model=bool(cfg["actuator_model"]))

    def _build(self, cfg: Mapping[str, Any]) -> Observer:
        return make_observer(cfg["kind"], self.model, self._observer_config(cfg))

    def _check_change(self, proposed: Mapping[str, Any]) -> str | None:
        merged = {**self.config, **proposed}
        try:
            self._build(merged)
        except (ObserverStabilityError, ValueError) as error:
            return str(error)
        return None

    def _apply_change(self, parameters: Sequence[Any]) -> None:
        self.config.update({p.name: p.value for p in parameters})
        old = self.observer
        self.observer = self._build(self.config)
        self.observer.load_state(old.z, old.horizontal, old.started)
        self.observer.actuators.reset(old.actuators.state)
        self.get_logger().info(f"observer now {self.observer.kind} ω_o="
                               f"{self.config['omega_o']:g} rad/s (estimate taken over)")

    # -- inputs ----------------------------------------------------------------------------
    def _count(self, key: str, message: str) -> None:
        self.counters[key] += 1
        self.get_logger().warning(f"{message} [{key}={self.counters[key]}]",
                                  throttle_duration_sec=LOG_THROTTLE_S)

    def _on_imu(self, fields: tuple) -> None:
        """``fields``: :func:`stvtol_common.wire.imu_fields` of the sample (only its stamp is
        used: the tick's trigger)."""
        stamp_ns = fields[0]
        tick = self.tick_clock.tick_of_nanoseconds(stamp_ns)
        if tick is None or tick < self.next_tick or tick in self.pending:
            self._count("imu_rejected", f"imu stamp {stamp_ns} ns is off the tick grid, late or "
                        "repeated")
            return
        now = time.monotonic()
        if not self.config["lockstep"] and tick > self.next_tick:
            # Real time: the IMU samples of the ticks in between were lost on the way (best
            # effort); this one triggers them too, in order, so the estimate loses no tick.
            for lost in range(max(self.next_tick, max(self.pending, default=-1) + 1), tick):
                self.pending[lost] = now
                self.counters["imu_missing"] += 1
        self.pending[tick] = now
        self._process()

    def _on_odom(self, fields: tuple) -> None:
        """``fields``: :func:`stvtol_common.wire.odometry_fields` of the sample."""
        stamp_ns, _, child_frame_id, values = fields
        try:
            measurement = measurement_from_fields(stamp_ns, child_frame_id, values)
        except ValueError as error:
            self._count("odom_rejected", f"odometry rejected: {error}")
            return
        if self.latest is not None and stamp_ns <= self.latest.stamp_ns:
            self._count("odom_rejected", f"odometry stamp {stamp_ns} ns is not newer")
            return
        self.latest = measurement
        self.odometry[stamp_ns] = measurement
        self._process()

    def _on_command(self, fields: tuple) -> None:
        """``fields``: :func:`stvtol_common.wire.joint_state_fields` of the sample."""
        stamp_ns, names, positions = fields
        tick = self.tick_clock.tick_of_nanoseconds(stamp_ns)
        try:
            command = command_from_positions(names, positions)
        except ValueError as error:
            self._count("command_rejected", f"command rejected: {error}")
            return
        if tick is not None:
            self.commands[tick] = command
        self.last_command = command
        self._process()

    # -- processing ------------------------------------------------------------------------
    def _ready(self, tick: int, waited: float) -> bool:
        cfg = self.config
        if cfg["lockstep"] and tick > 0 and (tick - 1) not in self.commands:
            if waited < cfg["command_wait_timeout_s"]:
                return False
            self._count("command_missing", f"tick {tick}: no command for tick {tick - 1}; "
                        "using the last one")
        capture = self.schedule.expected_capture_tick(tick)
        if capture is not None:  # lockstep and real time alike
            stamp_ns = capture * self.tick_clock.period_ns
            if stamp_ns not in self.odometry and stamp_ns > self.used_stamp_ns:
                if waited < cfg["odom_wait_timeout_s"]:
                    return False
                self._count("odom_missing", f"tick {tick}: odometry of tick {capture} did not "
                            "arrive; predicting")
        return True

    def _process(self) -> None:
        while self.next_tick in self.pending:
            tick = self.next_tick
            if not self._ready(tick, time.monotonic() - self.pending[tick]):
                return
            del self.pending[tick]
            self._estimate(tick)
            self.next_tick = tick + 1

    def _estimate(self, tick: int) -> None:
        if tick == 0:
            command = self.trim_command
        else:
            command = self.commands.pop(tick - 1, self.last_command)
        if len(self.commands) > 1:  # none older than the previous tick's is ever used
            for old in [k for k in self.commands if k < tick - 1]:
                del self.commands[old]
        now_ns = tick * self.tick_clock.period_ns
        y = _NO_MEASUREMENT
        horizontal = rates = None
        m = self.latest
        if m is not None:
            horizontal = (m.position[0], m.velocity_ned[0])
            if m.stamp_ns > self.used_stamp_ns and m.stamp_ns <= now_ns:
                y = (m.pitch, m.position[2])
                rates = (m.body_rates[1], m.velocity_ned[2])
                self.used_stamp_ns = m.stamp_ns
                self.counters["odom_corrections"] += 1
            else:
                self.counters["predict_only"] += 1
        else:
            self.counters["predict_only"] += 1
        odometry = self.odometry
        if odometry and next(iter(odometry)) <= self.used_stamp_ns:
            # Stamps are stored in increasing order (_on_odom keeps only newer ones).
            for old in [k for k in odometry if k <= self.used_stamp_ns]:
                del odometry[old]
        age = None if m is None else (now_ns - m.stamp_ns) * 1e-9
        stale = age is None or age > self.config["odom_timeout_s"]
        if stale:
            self.counters["stale_ticks"] += 1
        # The first measurement starts the estimate (x̂₁ = y, x̂₂ = measured rates, x̂₃ holding
        # the trim command of tick 0): stvtol_control.observers.
        observer = self.observer
        observer.step(y, longitudinal_of(command), self.dt, horizontal, rates)
        (theta, z, q, w), (d_q, d_w), h = observer.run_values()
        self.disturbance_pub.publish(self.encoders.disturbance(now_ns, d_q, d_w))
        self.state_pub.publish(self.encoders.state(now_ns, h[0], z, h[1], w, theta, q))
        self.counters["estimates"] += 1
        if stale != self.stale or tick % 200 == 0:
            self.stale = stale
            self._publish_status(self.tick_clock.stamp(tick), age)

    def _publish_status(self, stamp: object, age: float | None) -> None:
        status = DiagnosticStatus(name="stvtol/observer", hardware_id=self.observer.kind)
        if self.stale:
            status.level = DiagnosticStatus.STALE
            status.message = "odometry stale: predicting only"
        else:
            status.level, status.message = DiagnosticStatus.OK, "ok"
        values = {"kind": self.observer.kind, "odom_age_s": "none" if age is None else
                  f"{age:.4f}", **self.counters, **self.undecodable_status()}
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        self.status_pub.publish(DiagnosticArray(header=Header(stamp=stamp, frame_id=MAP_NED),
                                                status=[status]))


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point: ``observer --ros-args …``."""
    raise SystemExit(run_node(lambda: ObserverNode(), argv))
