"""``controller`` node: ESMC or PID answering each lockstep tick once (docs/design.md §3, §4, §8).

Trigger: ``law: esmc`` → the observer's ``/stvtol/observer/state`` and
``/stvtol/observer/disturbance`` for tick k (both needed); ``law: pid`` → ``/stvtol/imu`` for
tick k (its gyro y rate is the PID's q). In both, the tick also waits for the odometry the
:class:`~stvtol_control.tick_gate.OdomSchedule` expects (bounded by ``odom_wait_timeout_s``,
in lockstep and in real time alike).
The horizontal loop, and the PID's θ, z, w, use the newest ``/stvtol/odom``; the target is the
newest ``/stvtol/setpoint`` (``initial_setpoint`` until one arrives). Outputs stamped t_k:
``/stvtol/actuators/command`` (JointState) and ``/stvtol/controller/reference`` (Odometry,
``map_ned``/``map_ned``: x_r, z_r, θ_r, u_r, w_r, q_r).

6-DOF (``model: 6dof``, set by the graph runner from the plant's ``model``): the tick also
waits for ``/stvtol/imu`` (its gyro p, r are the roll/yaw hold's rates), the odometry's full
attitude gives (φ, ψ) and its y, v_y feed the lateral position loop (target y from the
setpoint); the roll/yaw hold's output is superposed through the allocation, which protects the
longitudinal channel first (docs/design.md §8). The reference then carries y_d in position.y and
the attitude reference R_y(θ_r)·Exp(φ_r e_x + ψ_r e_z) (its nose pitch is still θ_r). With
``model: 3dof`` no lateral command is sent (the 3-DOF plant has no lateral states; holding
the noise of the measured roll/yaw would only add differential commands).

Safe output (stale or missing inputs): when the newest odometry is older than
``odom_timeout_s`` of sim time (or none has arrived), or B is singular at the estimate, the
controller still answers the tick, with the **last valid command held** (the still-air hover
trim if there is none), integrators frozen; it counts the tick, logs (throttled) and reports
level WARN/STALE on ``/stvtol/controller/status``. Recovery is automatic on fresh odometry.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, PoseStamped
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
from stvtol_control.allocation import ActuatorLimits
from stvtol_control.controller import (
    CONTROL_LAWS,
    ControllerConfig,
    ControllerInputs,
    FlightController,
)
from stvtol_control.esmc import EsmcGains, SingularInputMatrixError
from stvtol_control.lateral import LateralGains, LateralPositionGains, attitude_with_roll_yaw
from stvtol_control.messages import ControlEncoders, estimate_from_fields, measurement_from_fields
from stvtol_control.model import ChannelModel
from stvtol_control.position_loop import DEFAULT_BANDWIDTH, PositionLoopGains
from stvtol_control.tick_gate import TIMEOUT_POLL_S, OdomSchedule
from stvtol_dynamics.parameters import VehicleParameters, load_vehicle_parameters

LOG_THROTTLE_S = 2.0


def _finite(values: np.ndarray) -> bool:
    """Every element of a small 1-D array finite (cheaper than ``np.isfinite`` on a few)."""
    return all(map(math.isfinite, values.tolist()))


PARAMETERS = (
    ParamSpec("law", "esmc", "Inner law: esmc (needs the observer) or pid; switchable at "
              "runtime (to pid bumplessly).", choices=CONTROL_LAWS),
    ParamSpec("lambda_pitch", 8.0, "ESMC λ_θ [1/s] (also sets the PID by the matching rule).",
              0.1, 100.0, read_only=True),
    ParamSpec("lambda_altitude", 3.0, "ESMC λ_z [1/s].", 0.1, 100.0, read_only=True),
    ParamSpec("switching_pitch", 4.0, "ESMC K_θ [rad/s²] (> worst-case |d_q − d̂_q|).", 0.0,
              1000.0, read_only=True),
    ParamSpec("switching_altitude", 1.0, "ESMC K_z [m/s²].", 0.0, 1000.0, read_only=True),
    ParamSpec("boundary_pitch", 0.4, "ESMC boundary layer ε_θ [rad/s].", 1e-4, 100.0,
              read_only=True),
    ParamSpec("boundary_altitude", 0.2, "ESMC boundary layer ε_z [m/s].", 1e-4, 100.0,
              read_only=True),
    ParamSpec("position_bandwidth", DEFAULT_BANDWIDTH, "Horizontal position loop bandwidth "
              "ω_x [rad/s]: gains (k_x, k_u, k_i) = (3ω², 3ω, ω³), shared by both laws.", 0.05,
              10.0, read_only=True),
    ParamSpec("tilt_limit_deg", 60.0, "Largest commanded tilt from θ₀ [deg].", 1.0, 89.0,
              read_only=True),
    ParamSpec("position_prefilter_omega", 4.0, "Setpoint prefilter bandwidth [rad/s].", 0.01,
              100.0, read_only=True),
    ParamSpec("pitch_prefilter_omega", 15.0, "Pitch-command prefilter bandwidth [rad/s].",
              0.1, 500.0, read_only=True),
    ParamSpec("model", "3dof", "Plant model flown: 6dof adds the roll/yaw hold, the lateral "
              "position loop and waits for the IMU; 3dof sends no lateral command.",
              choices=("3dof", "6dof"), read_only=True),
    ParamSpec("lateral_omega", 8.0, "Roll/yaw hold bandwidth ω [rad/s] (6-DOF).", 0.1, 100.0,
              read_only=True),
    ParamSpec("lateral_damping", 0.9, "Roll/yaw hold damping ζ (6-DOF).", 0.05, 10.0,
              read_only=True),
    ParamSpec("lateral_ki", 10.0, "Roll/yaw hold integral gain k_i [1/s³] (6-DOF).", 0.0,
              1000.0, read_only=True),
    ParamSpec("lateral_position_loop", True, "6-DOF: y loop → sideways tilt ψ_r (off: hold "
              "ψ = 0, docs/design.md §8 literally; the vehicle then drifts in a crosswind).",
              read_only=True),
    ParamSpec("k_y", 1.0, "Lateral position loop k_y [1/s²].", 0.0, 100.0, read_only=True),
    ParamSpec("k_v", 1.6, "Lateral position loop k_v [1/s].", 0.0, 100.0, read_only=True),
    ParamSpec("k_iy", 0.25, "Lateral position loop k_i [1/s³].", 0.0, 100.0, read_only=True),
    ParamSpec("lateral_tilt_limit_deg", 30.0, "Largest commanded sideways tilt ψ_r [deg].",
              1.0, 80.0, read_only=True),
    ParamSpec("decoupling", "diagonal", "ESMC inverts diag(B) (default) or the full B.",
              choices=("diagonal", "full"), read_only=True),
    ParamSpec("actuator_model", True, "ESMC: linearise about the modelled actuator state (pair "
              "with the observer's actuator_model).", read_only=True),
    ParamSpec("actuator_lead_time", 0.01, "Both laws: lead each command so that the modelled "
              "actuator responds as a first-order lag of this time constant [s]; 0 = off "
              "(docs/design.md §8).", 0.0, 0.2, read_only=True),
    ParamSpec("thrust_feedforward", True, "Shared horizontal loop: tilt against the horizontal "
              "acceleration a throttle change makes (docs/design.md §8).", read_only=True),
    ParamSpec("integral_ratio", 0.15, "PID: integral pole at r_i·λ per channel.", 0.01, 1.0,
              read_only=True),
    ParamSpec("disturbance_ratio", 0.25, "ESMC: d̂'s external part through a low-pass at r_d·λ "
              "per channel; 0 = raw, as the study states the law.", 0.0, 1.0, read_only=True),
    ParamSpec("esmc_pitch_rate", "measured", "ESMC's q: measured (the gyro) or estimate (the "
              "observer's q̂, as the study states the law).", choices=("measured", "estimate"),
              read_only=True),
    ParamSpec("pid_vertical_rate", "observer", "PID's altitude derivative: observer (ŵ, needs "
              "the observer) or odometry (the bridge's filtered w).",
              choices=("observer", "odometry"), read_only=True),
    ParamSpec("min_throttle", 0.05, "Idle throttle: the allocation never commands less.", 0.0,
              0.5, read_only=True),
    ParamSpec("initial_setpoint", [0.0, 0.0, 0.0], "Target (NED m) until a setpoint arrives.",
              read_only=True),
    ParamSpec("control_rate_hz", 200.0, "Tick rate [Hz].", 1.0, 2000.0, read_only=True),
    ParamSpec("vehicle_file", "", "Vehicle YAML of the nominal model; empty = default.",
              read_only=True),
    ParamSpec("lockstep", True, "Lockstep: reliable QoS, wait for the tick's inputs.",
              read_only=True),
    ParamSpec("odom_topic", "/stvtol/odom", "Odometry input.", read_only=True),
    ParamSpec("odom_divisor", 1, "Ticks per mocap sample (0 = never wait).", 0, 1000,
              read_only=True),
    ParamSpec("odom_latency_ticks", 0, "Mocap latency [ticks].", 0, 1000, read_only=True),
    ParamSpec("odom_wait_timeout_s", 0.2, "Wall time [s] a tick waits for expected odometry.",
              0.0, 60.0),
    ParamSpec("wait_for_setpoint", False, "Lockstep: tick k also waits for the setpoint stamped "
              "t_k (the setpoint node publishes one per tick); off = use the newest received.",
              read_only=True),
    ParamSpec("odom_timeout_s", 0.1, "Sim-time age [s] beyond which odometry is stale.",
              0.001, 60.0),
)


def core_config(cfg: Mapping[str, Any], dt: float, params: VehicleParameters) -> ControllerConfig:
    """The core's configuration from the node's parameter values ``cfg`` (every name of
    :data:`PARAMETERS`), period ``dt`` [s] and the nominal vehicle ``params``: what the node
    flies, and what the batch engine builds for it (``stvtol_campaign.nodeconfig``)."""
    return ControllerConfig(
        law=cfg["law"], dt=dt,
        esmc=EsmcGains((cfg["lambda_pitch"], cfg["lambda_altitude"]),
                       (cfg["switching_pitch"], cfg["switching_altitude"]),
                       (cfg["boundary_pitch"], cfg["boundary_altitude"]),
                       decoupling=cfg["decoupling"], integral_ratio=cfg["integral_ratio"],
                       disturbance_ratio=cfg["disturbance_ratio"],
                       pitch_rate=cfg["esmc_pitch_rate"]),
        position=PositionLoopGains.from_bandwidth(cfg["position_bandwidth"],
                                                  np.radians(cfg["tilt_limit_deg"]),
                                                  params.gravity),
        lateral=LateralGains(omega=cfg["lateral_omega"], damping=cfg["lateral_damping"],
                             ki=cfg["lateral_ki"]),
        lateral_position=LateralPositionGains(
            cfg["lateral_position_loop"], cfg["k_y"], cfg["k_v"], cfg["k_iy"],
            np.radians(cfg["lateral_tilt_limit_deg"]), params.gravity),
        limits=ActuatorLimits(params.servo_max_deflection, cfg["min_throttle"]),
        position_prefilter_omega=cfg["position_prefilter_omega"],
        pitch_prefilter_omega=cfg["pitch_prefilter_omega"],
        actuator_model=cfg["actuator_model"], actuator_lead_time=cfg["actuator_lead_time"],
        thrust_feedforward=cfg["thrust_feedforward"],
        pid_vertical_rate=cfg["pid_vertical_rate"])


class ControllerNode(StvtolNode):
    """See the module docstring."""

    kernel_modules = ("stvtol_control.kernels",)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("controller", **kwargs)
        self.config = declare(self, PARAMETERS)
        cfg = self.config
        if len(cfg["initial_setpoint"]) != 3:
            raise ValueError(f"initial_setpoint must have 3 values, got {cfg['initial_setpoint']}")
        self.tick_clock = TickClock(cfg["control_rate_hz"])
        params = load_vehicle_parameters(cfg["vehicle_file"] or None)
        self.model = ChannelModel(params)
        trim = self.model.trim
        self.core_config = core_config(cfg, self.tick_clock.period_s, params)
        self.core = FlightController(self.model, self.core_config)
        self.six_dof = cfg["model"] == "6dof"
        self.setpoint = np.array(cfg["initial_setpoint"], dtype=float)
        self.core.reset(self.setpoint[[0, 2]], trim.pitch)
        self.schedule = OdomSchedule(cfg["odom_divisor"], cfg["odom_latency_ticks"])
        attach_validator(self, PARAMETERS, self._check_change)
        self.add_post_set_parameters_callback(self._apply_change)
        self.pending: dict[int, dict[str, Any]] = {}
        self.pending_since: dict[int, float] = {}
        self.latest = None
        self.odom_stamps: set[int] = set()
        self.next_tick = 0
        self.has_valid_command = False
        self.safe_active = False
        self.counters = {"commands": 0, "safe_output_ticks": 0, "odom_missing": 0,
                         "odom_rejected": 0, "input_rejected": 0, "singular_b": 0,
                         "setpoint_rejected": 0, "lateral_limited_ticks": 0}
        if not cfg["lockstep"]:
            # Real time: a tick whose best-effort IMU sample was lost can never complete; it is
            # given up once a later tick is complete (no command for it: the plant holds the
            # last one), counted here.
            self.counters["ticks_skipped"] = 0
        self.required = self._required()  # recomputed when the law changes
        self.encoders = ControlEncoders()
        lockstep = cfg["lockstep"]
        reliable = lockstep_qos()
        sensor = stream_qos(lockstep, sensor_like=True)
        # Every input is read straight from its CDR (stvtol_common.wire's fast paths): the
        # callbacks get (stamp [ns], frame_id, …, values) tuples.
        self.create_subscription(Odometry, "/stvtol/observer/state",
                                 lambda m: self._on_trigger("state", m), reliable,
                                 decode=wire.odometry_fields)
        self.create_subscription(AccelStamped, "/stvtol/observer/disturbance",
                                 lambda m: self._on_trigger("disturbance", m), reliable,
                                 decode=wire.accel_stamped_fields)
        self.create_subscription(Imu, "/stvtol/imu", lambda m: self._on_trigger("imu", m),
                                 sensor, decode=wire.imu_fields)
        self.create_subscription(Odometry, cfg["odom_topic"], self._on_odom,
                                 reliable if lockstep else sensor, decode=wire.odometry_fields)
        self.create_subscription(PoseStamped, "/stvtol/setpoint", self._on_setpoint, reliable,
                                 decode=wire.pose_stamped_fields)
        self.command_pub = self.create_publisher(JointState, "/stvtol/actuators/command",
                                                 reliable)
        self.reference_pub = self.create_publisher(Odometry, "/stvtol/controller/reference",
                                                   reliable)
        self.status_pub = self.create_publisher(DiagnosticArray, "/stvtol/controller/status",
                                                reliable)
        self.create_timer(TIMEOUT_POLL_S, self._process,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"controller ready: law {self.core.law}, PID gains "
                               f"{self.core_config.pid_gains}")

    # -- parameters ------------------------------------------------------------------------
    def _check_change(self, proposed: Mapping[str, Any]) -> str | None:
        law = proposed.get("law")
        if law is not None and law != self.core.law and law in self._observer_laws():
            if self.count_publishers("/stvtol/observer/state") == 0:
                return f"law '{law}' needs an observer: /stvtol/observer/state has no publisher"
        return None

    def _observer_laws(self) -> tuple[str, ...]:
        """The laws that read the observer's estimate in this configuration."""
        return ("esmc", "pid") if self.core_config.pid_vertical_rate == "observer" \
            else ("esmc",)

    def _apply_change(self, parameters: Sequence[Any]) -> None:
        for p in parameters:
            self.config[p.name] = p.value
            if p.name == "law" and p.value != self.core.law:
                inputs = self._inputs(None, None, None) if self.latest is not None else None
                self.core.set_law(p.value, inputs)
                self.required = self._required()
                self.get_logger().info(f"control law now {p.value}")

    # -- inputs ----------------------------------------------------------------------------
    def _count(self, key: str, message: str) -> None:
        self.counters[key] += 1
        self.get_logger().warning(f"{message} [{key}={self.counters[key]}]",
                                  throttle_duration_sec=LOG_THROTTLE_S)

    def _required(self) -> tuple[str, ...]:
        esmc = self.core.law == "esmc"
        streams: tuple[str, ...] = ()
        if self.core.law in self._observer_laws():
            streams += ("state",)
        if esmc:
            streams += ("disturbance",)
        if not esmc or self.core_config.esmc.pitch_rate == "measured":
            streams += ("imu",)  # the gyro's q
        if self.six_dof and "imu" not in streams:
            streams += ("imu",)  # the roll/yaw hold's gyro p, r for this tick
        if self.config["lockstep"] and self.config["wait_for_setpoint"]:
            streams += ("setpoint",)  # the tick's own target: deterministic in any process layout
        return streams

    @property
    def required(self) -> tuple[str, ...]:
        """The streams a tick needs before it is processed (:meth:`_required`)."""
        return self._required_streams

    @required.setter
    def required(self, streams: tuple[str, ...]) -> None:
        self._required_streams = tuple(streams)
        self._required_set = frozenset(streams)

    def _on_trigger(self, stream: str, fields: tuple) -> None:
        # Every trigger stream is kept per tick (not only the current law's), so a runtime law
        # switch between the arrival of a tick's inputs and its processing cannot stall it;
        # _process drops the slots of processed ticks. fields[0] is the stamp [ns], fields[-1]
        # the values (stvtol_common.wire's *_fields).
        tick = self.tick_clock.tick_of_nanoseconds(fields[0])
        if tick is None:
            self._count("input_rejected", f"{stream} stamp off the tick grid")
            return
        if tick < self.next_tick:
            # Late for a tick already answered: an error only if the tick needed it (the
            # observer's d̂ of a PID tick, say, is not).
            if stream in self.required:
                self._count("input_rejected", f"{stream} stamp late (tick {tick} answered)")
            return
        slot = self.pending.get(tick)
        if slot is None:  # (pending and pending_since gain and lose a tick together)
            slot = self.pending[tick] = {}
            self.pending_since[tick] = time.monotonic()
        slot[stream] = fields[-1]
        self._process()

    def _on_odom(self, fields: tuple) -> None:
        """``fields``: :func:`stvtol_common.wire.odometry_fields` of the sample."""
        stamp_ns, _, child_frame_id, values = fields
        try:
            measurement = measurement_from_fields(stamp_ns, child_frame_id, values)
        except ValueError as error:
            self._count("odom_rejected", f"odometry rejected: {error}")
            return
        if self.latest is None or stamp_ns > self.latest.stamp_ns:
            self.latest = measurement
        self.odom_stamps.add(stamp_ns)
        self._process()

    def _on_setpoint(self, fields: tuple) -> None:
        """``fields``: :func:`stvtol_common.wire.pose_stamped_fields` of the sample."""
        target = fields[2][:3]  # position (x, y, z) [m], Python floats
        if not all(map(math.isfinite, target)):
            self._count("setpoint_rejected", f"setpoint not finite: {[float(v) for v in target]}")
            return
        if "setpoint" in self._required_set:
            self._on_trigger("setpoint", fields)  # applied when its tick is processed
        else:
            self.setpoint = np.array(target, dtype=float)

    # -- processing ------------------------------------------------------------------------
    def _ready(self, tick: int) -> bool:
        slot = self.pending.get(tick)
        if slot is None or not slot.keys() >= self._required_set:
            return False
        capture = self.schedule.expected_capture_tick(tick)
        if capture is not None:  # lockstep and real time alike
            stamp_ns = capture * self.tick_clock.period_ns
            newest = -1 if self.latest is None else self.latest.stamp_ns
            if stamp_ns not in self.odom_stamps and newest < stamp_ns:
                if time.monotonic() - self.pending_since[tick] < \
                        self.config["odom_wait_timeout_s"]:
                    return False
                self._count("odom_missing", f"tick {tick}: odometry of tick {capture} missing")
        return True

    def _process(self) -> None:
        if not self.config["lockstep"]:
            self._skip_incomplete()
        while self.next_tick in self.pending and self._ready(self.next_tick):
            tick = self.next_tick
            slot = self.pending.pop(tick)
            self.pending_since.pop(tick, None)
            self._control(tick, slot)
            self.next_tick = tick + 1
            if tick % 200 == 0:  # a stamp older than a second is never waited for again
                oldest_kept_ns = tick * self.tick_clock.period_ns - 10**9
                self.odom_stamps = {s for s in self.odom_stamps if s > oldest_kept_ns}
        if self.pending and min(self.pending) < self.next_tick:
            for old in [k for k in self.pending if k < self.next_tick]:
                del self.pending[old]
                self.pending_since.pop(old, None)

    def _skip_incomplete(self) -> None:
        """Real time: move past ticks that lack a required sample once a later tick has all of
        its own (the earlier ones' samples were lost, or will come too late to matter)."""
        required = self._required_set
        slot = self.pending.get(self.next_tick)
        if slot is not None and slot.keys() >= required:
            return
        complete = [k for k, later in self.pending.items() if k > self.next_tick
                    and later.keys() >= required]
        if complete:
            first = min(complete)
            self.counters["ticks_skipped"] += first - self.next_tick
            self.next_tick = first

    def _inputs(self, estimate: Any, disturbance: Any, gyro_q: float | None,
                gyro: np.ndarray | None = None) -> ControllerInputs:
        """The core's inputs; ``gyro`` (p, q, r) [rad/s] are the 6-DOF hold's body rates
        (the odometry's, when no gyro sample is at hand, e.g. at a law switch). The (x, z)
        pairs are views of the (x, y, z) vectors (the core copies what it is given)."""
        m = self.latest
        if m is None:
            raise ValueError("no odometry yet")
        setpoint = self.setpoint
        pitch_rate = m.body_rates[1] if gyro_q is None else gyro_q
        if not self.six_dof:
            return ControllerInputs(setpoint[::2], m.position[::2], m.velocity_ned[::2],
                                    m.pitch, pitch_rate, estimate, disturbance)
        return ControllerInputs(
            setpoint[::2], m.position[::2], m.velocity_ned[::2], m.pitch, pitch_rate, estimate,
            disturbance, quaternion=m.quaternion,
            body_rates=m.body_rates if gyro is None else gyro,
            lateral_position=(m.position[1], m.velocity_ned[1]),
            lateral_setpoint=setpoint[1])

    def _control(self, tick: int, slot: Mapping[str, Any]) -> None:
        if "setpoint" in slot:
            self.setpoint = np.array(slot["setpoint"][:3], dtype=float)
        now_ns = tick * self.tick_clock.period_ns
        reason = None
        if self.latest is None:
            reason = "no odometry received yet"
        elif (now_ns - self.latest.stamp_ns) * 1e-9 > self.config["odom_timeout_s"]:
            reason = (f"odometry stale: newest is {(now_ns - self.latest.stamp_ns) * 1e-9:.3f} s"
                      f" old (timeout {self.config['odom_timeout_s']:g} s)")
        output = None
        if reason is None:
            try:
                estimate = disturbance = None
                gyro_q = gyro = None
                # Imu values: orientation (4), angular velocity (3), linear acceleration (3);
                # AccelStamped: linear (3), angular (3).
                if self.six_dof:
                    gyro = np.array(slot["imu"][4:7], dtype=float)
                    if not _finite(gyro):
                        raise ValueError(f"gyro rates are not finite: {gyro.tolist()}")
                required = self.required
                if "state" in required:
                    estimate, _ = estimate_from_fields(slot["state"])
                    if not _finite(estimate):
                        raise ValueError("observer estimate is not finite")
                if "disturbance" in required:
                    accel = slot["disturbance"]
                    disturbance = (accel[4], accel[2])  # (d̂_q, d̂_w), Python floats
                    if not (math.isfinite(disturbance[0]) and math.isfinite(disturbance[1])):
                        raise ValueError("observer estimate is not finite")
                if "imu" in required:
                    gyro_q = float(slot["imu"][5])
                    if not math.isfinite(gyro_q):
                        raise ValueError("gyro rate is not finite")
                output = self.core.step(self._inputs(estimate, disturbance, gyro_q, gyro))
            except SingularInputMatrixError as error:
                self.counters["singular_b"] += 1
                reason = str(error)
            except ValueError as error:
                reason = f"bad input: {error}"
        valid = output is not None and _finite(output.command)
        if valid:
            command = output.command
            self.has_valid_command = True
        else:
            reason = reason or "non-finite command"
            command = self.core.last_command  # held: last valid command (or the trim)
        # The command first: the plant's next tick waits for it, nothing waits for the reference
        # (encoded after it) or the log.
        self.command_pub.publish(self.encoders.command(now_ns, command))
        if valid:
            ref = output.reference.tolist()
            y_d, attitude = 0.0, None
            if output.lateral_reference is not None:
                y_d, roll_r, yaw_r = (float(v) for v in output.lateral_reference)
                attitude = [float(v) for v in attitude_with_roll_yaw(ref[4], roll_r, yaw_r)]
                if np.any(output.lateral_limited):
                    self.counters["lateral_limited_ticks"] += 1
            self.reference_pub.publish(self.encoders.state(
                now_ns, ref[0], ref[1], ref[2], ref[3], ref[4], ref[5], y=y_d,
                quaternion=attitude))
        else:
            self.counters["safe_output_ticks"] += 1
            self.get_logger().warning(f"tick {tick}: safe output (last valid command held): "
                                      f"{reason}", throttle_duration_sec=LOG_THROTTLE_S)
        self.counters["commands"] += 1
        safe = reason is not None
        if safe != self.safe_active or tick % 200 == 0:
            self.safe_active = safe
            self._publish_status(self.tick_clock.stamp(tick), reason)

    def _publish_status(self, stamp: object, reason: str | None) -> None:
        status = DiagnosticStatus(name="stvtol/controller", hardware_id=self.core.law)
        if reason is None:
            status.level, status.message = DiagnosticStatus.OK, "ok"
        else:
            status.level = DiagnosticStatus.STALE if "odometry" in reason else \
                DiagnosticStatus.WARN
            status.message = f"safe output: {reason}"
        values = {"law": self.core.law, **self.counters, **self.undecodable_status()}
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        self.status_pub.publish(DiagnosticArray(header=Header(stamp=stamp, frame_id=MAP_NED),
                                                status=[status]))


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point: ``controller --ros-args …``."""
    raise SystemExit(run_node(lambda: ControllerNode(), argv))
