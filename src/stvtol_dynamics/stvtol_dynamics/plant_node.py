"""``plant`` node: the simulated ST-VTOL on the ROS graph (docs/design.md §3, §4).

A thin adapter around :class:`stvtol_dynamics.simulator.PlantSimulator`.

Lockstep (``mode: lockstep``, default): the plant owns time. It starts once every input has a
matched publisher and every topic in ``wait_for_subscribers`` has its subscribers, then for each
tick k: publishes ``/clock``, ``/stvtol/ground_truth/odom`` and ``/stvtol/imu`` stamped
t_k = k·Δt; waits for the actuator command and one sample of every configured wind topic
stamped t_k; publishes ``/stvtol/ground_truth/disturbance`` for t_k (it needs the tick's
command and wind, so it goes out after them); integrates to t_{k+1}. After ``duration_s`` it
ends the run (exit 0). An input missing for ``input_timeout_s`` of wall time ends the run with
an error naming the topic and tick (exit 1).

Real time (``mode: realtime``): a wall timer steps the plant each control period with the
latest command and wind samples (zero-order hold). A command older than ``command_timeout_s``
triggers the failsafe of real ESCs on signal loss: throttles go to 0 (motors stop) and the
servos hold their last command; it is logged and counted, and clears on the next command.

Bad input: a command with a missing joint or a non-finite value is rejected — never
integrated — and the tick holds the last valid command; out-of-range deflections/throttles are
clamped; wind/disturbance samples that are non-finite or beyond ``max_wind_speed`` /
``max_lumped_disturbance`` are rejected and the last valid sample of that topic is held. Every
case is counted in ``/stvtol/plant/status`` and logged (throttled). More than
``max_consecutive_rejections`` rejected commands in a row end the run. A diverging state
(non-finite, ground impact, attitude runaway, leaving the flight volume) ends the run with the
outcome "diverged" and the reason; with ``wind_wall`` on, crossing the plane of the fan-array
wind generator's wall ends it with the outcome "hit the wind wall"
(:class:`stvtol_dynamics.simulator.Outcome`): exit status 1, the reason on the last log line
and in the final ``/stvtol/plant/status`` (level ERROR, key ``outcome``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMessage
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Header, String

from stvtol_common import wire
from stvtol_common.entry import EXIT_FAILURE, RunFinished, run_node
from stvtol_common.frames import BASE_LINK_FRD, HOVER_PITCH, MAP_NED
from stvtol_common.lockstep import TickMailbox
from stvtol_common.node import StvtolNode
from stvtol_common.params import ParamSpec, attach_validator, declare
from stvtol_common.qos import latched_qos, lockstep_qos, stream_qos
from stvtol_common.timing import TickClock
from stvtol_dynamics import layout as L
from stvtol_dynamics.imu import ImuModel, ImuNoise
from stvtol_dynamics.parameters import load_vehicle_parameters
from stvtol_dynamics.simulator import (
    GroundTruth,
    Outcome,
    PlantSimulator,
    SafetyLimits,
    WindWall,
)
from stvtol_dynamics.trim import hover_trim

COMMAND_TOPIC = "/stvtol/actuators/command"
ODOM_TOPIC = "/stvtol/ground_truth/odom"
DISTURBANCE_TOPIC = "/stvtol/ground_truth/disturbance"
IMU_TOPIC = "/stvtol/imu"
STATUS_TOPIC = "/stvtol/plant/status"
RUN_INFO_TOPIC = "/stvtol/run/info"

PARAMETERS = (
    ParamSpec("mode", "lockstep", "Timing: lockstep (plant owns time) or realtime (wall timer).",
              choices=("lockstep", "realtime"), read_only=True),
    ParamSpec("model", "3dof", "Plant model: 3-DOF longitudinal or 6-DOF rigid body.",
              choices=("3dof", "6dof"), read_only=True),
    ParamSpec("vehicle_file", "", "Vehicle parameter YAML; empty = share/stvtol_dynamics/config/"
              "vehicle.yaml.", read_only=True),
    ParamSpec("control_rate_hz", 200.0, "Control/tick rate [Hz].", 1.0, 2000.0, read_only=True),
    ParamSpec("physics_rate_hz", 1000.0, "RK4 rate [Hz]; an integer multiple of the tick rate.",
              1.0, 100000.0, read_only=True),
    ParamSpec("duration_s", 10.0, "Run length [s] of sim time; 0 = until stopped.", 0.0, 1e6,
              read_only=True),
    ParamSpec("seed", 0, "Seed of the IMU noise generator.", 0, 2**31 - 1, read_only=True),
    ParamSpec("initial_position", [0.0, 0.0, 0.0], "Initial NED position [m].", read_only=True),
    ParamSpec("initial_attitude", "trim", "Initial pitch: 'trim' (still-air hover trim) or "
              "'upright' (θ = 90°, the paper's start). Actuators start at the still-air trim.",
              choices=("trim", "upright"), read_only=True),
    ParamSpec("wind_velocity_topics", [], "Vector3Stamped wind velocity topics (NED, summed).",
              read_only=True, array_type=Parameter.Type.STRING_ARRAY),
    ParamSpec("wind_lumped_topics", [], "AccelStamped lumped-disturbance topics (added).",
              read_only=True, array_type=Parameter.Type.STRING_ARRAY),
    ParamSpec("wait_for_subscribers", [ODOM_TOPIC], "Outputs that need subscribers before tick "
              "0, as 'topic' or 'topic:count'.", read_only=True),
    ParamSpec("wait_for_run_info", False, "Hold tick 0 until /stvtol/run/info arrives (the graph "
              "runner publishes it once the whole graph is connected).", read_only=True),
    ParamSpec("start_timeout_s", 30.0, "Wall time [s] to wait for the graph to connect.",
              0.1, 3600.0),
    ParamSpec("input_timeout_s", 5.0, "Lockstep: wall time [s] to wait for a tick's inputs.",
              0.01, 3600.0),
    ParamSpec("command_timeout_s", 0.1, "Real time: command age [s] that triggers the failsafe.",
              0.001, 60.0),
    ParamSpec("max_consecutive_rejections", 20, "Rejected commands in a row that end the run.",
              1, 100000),
    ParamSpec("max_wind_speed", 50.0, "Wind samples above this speed [m/s] are rejected.",
              0.0, 1000.0),
    ParamSpec("max_lumped_disturbance", 200.0, "Lumped samples above this [m/s², rad/s²] are "
              "rejected.", 0.0, 1e6),
    ParamSpec("gyro_noise_std", 0.002, "Gyro white noise per sample [rad/s].", 0.0, 10.0,
              read_only=True),
    ParamSpec("gyro_bias_std", 0.0005, "Gyro constant bias std [rad/s].", 0.0, 10.0,
              read_only=True),
    ParamSpec("accel_noise_std", 0.02, "Accelerometer white noise [m/s²].", 0.0, 100.0,
              read_only=True),
    ParamSpec("accel_bias_std", 0.005, "Accelerometer constant bias std [m/s²].", 0.0, 100.0,
              read_only=True),
    ParamSpec("ground_z_m", 5.0, "NED z of the ground [m]; reaching it ends the run.", -1e3, 1e3,
              read_only=True),
    ParamSpec("max_tilt_deg", 85.0, "Nose tilt from vertical [deg] that ends the run.", 1.0,
              180.0, read_only=True),
    ParamSpec("max_body_rate", 30.0, "Body rate [rad/s] that ends the run.", 0.1, 1000.0,
              read_only=True),
    ParamSpec("wind_wall", False, "The fan-array wind generator's wall is in the room: "
              "crossing its plane ends the run with the outcome 'hit the wind wall'. The graph "
              "runner sets it and the two below from the fawg node's parameters.",
              read_only=True),
    ParamSpec("wind_wall_x_m", 1.5, "Distance [m] of the wall plane from the NED origin along "
              "its normal (= fawg wall_center_ned[0]).", -1000.0, 1000.0, read_only=True),
    ParamSpec("wind_wall_azimuth_deg", 0.0, "Azimuth [deg] of the wall's normal, clockwise "
              "from north (= fawg wall_azimuth_deg; 0: the plane x = wind_wall_x_m).",
              -360.0, 360.0, read_only=True),
    ParamSpec("status_period_s", 1.0, "Sim-time period [s] of /stvtol/plant/status.", 0.01,
              3600.0),
)

LOG_THROTTLE_S = 2.0
#: Wall time [s] to wait for readers to acknowledge the last messages of a run.
FLUSH_TIMEOUT_S = 2.0


def _parse_subscriber_requirements(entries: Sequence[str]) -> dict[str, int]:
    requirements: dict[str, int] = {}
    for entry in entries:
        if not entry:
            continue  # [""] is how a YAML file says "none" (rcl cannot type an empty list)
        topic, _, count = entry.partition(":")
        if not topic or (count and not count.isdigit()):
            raise ValueError(f"wait_for_subscribers entry '{entry}' is not 'topic' or "
                             "'topic:count'")
        requirements[topic] = int(count) if count else 1
    return requirements


class PlantNode(StvtolNode):
    """The simulated vehicle; see the module docstring for the protocol."""

    kernel_modules = ("stvtol_dynamics.kernels",)

    def __init__(self, **kwargs: object) -> None:
        super().__init__("plant", **kwargs)
        self.config = declare(self, PARAMETERS)
        attach_validator(self, PARAMETERS)
        cfg = self.config
        self.tick_clock = TickClock(cfg["control_rate_hz"])
        ratio = cfg["physics_rate_hz"] / cfg["control_rate_hz"]
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(f"physics_rate_hz {cfg['physics_rate_hz']} is not an integer "
                             f"multiple of control_rate_hz {cfg['control_rate_hz']}")
        if len(cfg["initial_position"]) != 3:
            raise ValueError(f"initial_position must have 3 values, got {cfg['initial_position']}")
        self.lockstep = cfg["mode"] == "lockstep"
        self.subscriber_requirements = _parse_subscriber_requirements(cfg["wait_for_subscribers"])

        params = load_vehicle_parameters(cfg["vehicle_file"] or None)
        self.params = params
        self.wall = (WindWall(cfg["wind_wall_x_m"], cfg["wind_wall_azimuth_deg"])
                     if cfg["wind_wall"] else None)
        self.simulator = PlantSimulator(
            params, cfg["model"], self.tick_clock.period_s, round(ratio),
            SafetyLimits(cfg["ground_z_m"], math.radians(cfg["max_tilt_deg"]),
                         cfg["max_body_rate"], wall=self.wall),
        )
        trim = hover_trim(params)
        x0, _, z0 = (float(v) for v in cfg["initial_position"])
        pitch = trim.pitch if cfg["initial_attitude"] == "trim" else HOVER_PITCH
        self.simulator.reset([x0, z0, 0.0, 0.0, pitch, 0.0], trim.actuator_state(params))
        self.imu = ImuModel(ImuNoise(cfg["gyro_noise_std"], cfg["gyro_bias_std"],
                                     cfg["accel_noise_std"], cfg["accel_bias_std"]), cfg["seed"])
        #: The Imu message's gyro and accelerometer covariances (3×3 diagonal of the white-noise
        #: variances; the noise parameters are read-only).
        self.imu_covariances = (np.eye(3) * cfg["gyro_noise_std"] ** 2,
                                np.eye(3) * cfg["accel_noise_std"] ** 2)
        self.last_command = trim.command()
        self.total_ticks = round(cfg["duration_s"] * cfg["control_rate_hz"])

        # Inputs: the command plus every wind topic, each a lockstep stream.
        # [""] is how a params file writes an empty list (rcl cannot type an empty sequence).
        self.velocity_topics = [topic for topic in cfg["wind_velocity_topics"] if topic]
        self.lumped_topics = [topic for topic in cfg["wind_lumped_topics"] if topic]
        duplicated = {t for t in self.velocity_topics + self.lumped_topics
                      if (self.velocity_topics + self.lumped_topics).count(t) > 1}
        if duplicated:
            raise ValueError(f"wind topics listed twice: {sorted(duplicated)}")
        self.mailbox = TickMailbox((COMMAND_TOPIC, *self.velocity_topics, *self.lumped_topics))
        self.latest_wind = {topic: np.zeros(3) for topic in self.velocity_topics}
        self.latest_lumped = {topic: np.zeros(3) for topic in self.lumped_topics}
        self.last_inputs = (self.last_command, np.zeros(3), np.zeros(3))
        self.counters = {
            "commands_rejected": 0, "commands_clamped": 0, "wind_rejected": 0,
            "inputs_late_or_duplicate": 0, "failsafe_activations": 0, "overruns": 0,
        }
        self.consecutive_rejections = 0
        self.failsafe_active = False
        self.last_command_wall = time.monotonic()

        reliable = lockstep_qos()
        self.clock_pub = self.create_publisher(ClockMessage, "/clock", reliable)
        self.odom_pub = self.create_publisher(Odometry, ODOM_TOPIC, reliable)
        self.imu_pub = self.create_publisher(Imu, IMU_TOPIC,
                                             stream_qos(self.lockstep, sensor_like=True))
        self.disturbance_pub = self.create_publisher(AccelStamped, DISTURBANCE_TOPIC, reliable)
        self.status_pub = self.create_publisher(DiagnosticArray, STATUS_TOPIC, reliable)
        self.command_sub = self.create_subscription(JointState, COMMAND_TOPIC,
                                                    self._on_command, reliable)
        self.input_subs = {COMMAND_TOPIC: self.command_sub}
        for topic in self.velocity_topics:
            self.input_subs[topic] = self.create_subscription(
                Vector3Stamped, topic, lambda m, t=topic: self._on_wind(t, m), reliable)
        for topic in self.lumped_topics:
            self.input_subs[topic] = self.create_subscription(
                AccelStamped, topic, lambda m, t=topic: self._on_lumped(t, m), reliable)

        self.run_info: str | None = None
        if cfg["wait_for_run_info"]:
            self.create_subscription(String, RUN_INFO_TOPIC, self._on_run_info, latched_qos())

        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.started = False
        self.finished = False
        self.start_wall = time.monotonic()
        self.wait_since = time.monotonic()
        self.status_every = max(1, round(cfg["status_period_s"] * cfg["control_rate_hz"]))
        self.start_timer = self.create_timer(0.02, self._try_start, clock=steady)
        self.watchdog = None
        self.realtime_timer = None
        self.get_logger().info(
            f"plant ready: {cfg['model']} {cfg['mode']} at {cfg['control_rate_hz']:g} Hz "
            f"(physics {cfg['physics_rate_hz']:g} Hz), {self.total_ticks or '∞'} ticks, "
            f"trim θ={math.degrees(trim.pitch):.2f}° σ={trim.throttle:.3f}; wind wall: "
            f"{self.wall.describe() if self.wall else 'none'}"
        )

    # -- start-up --------------------------------------------------------------------------
    def unmatched(self) -> list[str]:
        """Connections still missing before tick 0 (inputs without publishers, outputs short of
        their required subscribers)."""
        missing = []
        if self.lockstep:
            missing += [f"{topic} (no publisher)" for topic, sub in self.input_subs.items()
                        if sub.get_publisher_count() == 0]
        own = {publisher.topic_name: publisher for publisher in (
            self.clock_pub, self.odom_pub, self.imu_pub, self.disturbance_pub, self.status_pub)}
        for topic, count in self.subscriber_requirements.items():
            # Own outputs: matched readers (delivery is then guaranteed); others: the graph.
            have = (own[topic].get_subscription_count() if topic in own
                    else self.count_subscribers(topic))
            if have < count:
                missing.append(f"{topic} ({have}/{count} subscribers)")
        if self.config["wait_for_run_info"] and self.run_info is None:
            missing.append(f"{RUN_INFO_TOPIC} (not yet published)")
        return missing

    def _on_run_info(self, message: String) -> None:
        self.run_info = message.data

    def _try_start(self) -> None:
        if self.finished:
            return
        if self.started:
            return
        missing = self.unmatched()
        if missing:
            if time.monotonic() - self.start_wall > self.config["start_timeout_s"]:
                self._finish(f"plant: graph not connected after "
                             f"{self.config['start_timeout_s']:g} s: {', '.join(missing)}",
                             EXIT_FAILURE)
            return
        self.started = True
        self.start_timer.cancel()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self.lockstep:
            # Tick 0's inputs are waited for from its publication, not from the node's start:
            # the start gate itself can take longer than input_timeout_s on a loaded machine.
            self.wait_since = time.monotonic()
            self.watchdog = self.create_timer(0.05, self._check_inputs_timeout, clock=steady)
            self._publish_tick()
        else:
            self.last_command_wall = time.monotonic()
            self.realtime_timer = self.create_timer(self.tick_clock.period_s,
                                                    self._realtime_step, clock=steady)

    # -- inputs ----------------------------------------------------------------------------
    def _tick_of(self, topic: str, stamp: object) -> int | None:
        tick = self.tick_clock.tick_of(stamp)
        if tick is None:
            self._count_bad("inputs_late_or_duplicate",
                            f"{topic}: stamp {stamp.sec}.{stamp.nanosec:09d} is not on a tick")
        return tick

    def _count_bad(self, counter: str, message: str) -> None:
        self.counters[counter] += 1
        self.get_logger().warning(f"{message} [{counter}={self.counters[counter]}]",
                                  throttle_duration_sec=LOG_THROTTLE_S)

    def _parse_command(self, message: JointState) -> np.ndarray | None:
        positions = dict(zip(message.name, message.position, strict=False))
        missing = [name for name in L.JOINT_NAMES if name not in positions]
        if missing or len(message.position) != len(message.name):
            self.consecutive_rejections += 1
            self._count_bad("commands_rejected",
                            f"rejected command: missing joint(s) {missing} or names/positions "
                            f"of different length ({len(message.name)}/{len(message.position)})")
            return None
        check = self.simulator.sanitize_command([positions[name] for name in L.JOINT_NAMES])
        if check.command is None:
            self.consecutive_rejections += 1
            self._count_bad("commands_rejected", f"rejected command: {check.reason}")
            return None
        self.consecutive_rejections = 0
        if check.clamped:
            self._count_bad("commands_clamped", f"command {check.reason}")
        return check.command

    def _on_command(self, message: JointState) -> None:
        if self.finished:
            return
        command = self._parse_command(message)
        if self.consecutive_rejections > self.config["max_consecutive_rejections"]:
            self._finish(f"plant: {self.consecutive_rejections} consecutive commands "
                         "rejected", EXIT_FAILURE)
        if command is not None:
            self.last_command = command
            self.last_command_wall = time.monotonic()
        if self.lockstep:
            tick = self._tick_of(COMMAND_TOPIC, message.header.stamp)
            if tick is not None:
                # A rejected command still answers its tick: the tick holds the last valid one.
                self._deliver(COMMAND_TOPIC, tick, self.last_command)

    def _valid_sample(self, topic: str, values: np.ndarray, limit: float, what: str) -> bool:
        """Every component finite and |component| ≤ ``limit`` (on floats: a 3-vector)."""
        floats = values.tolist()
        if not all(map(math.isfinite, floats)) or max(map(abs, floats)) > limit:
            self._count_bad("wind_rejected", f"rejected {what} sample on {topic}: "
                            f"{values.tolist()} (non-finite or beyond {limit:g})")
            return False
        return True

    def _on_wind(self, topic: str, message: Vector3Stamped) -> None:
        v = message.vector
        values = np.array([v.x, v.y, v.z])
        if self._valid_sample(topic, values, self.config["max_wind_speed"], "wind"):
            self.latest_wind[topic] = values
        if self.lockstep:
            tick = self._tick_of(topic, message.header.stamp)
            if tick is not None:
                self._deliver(topic, tick, self.latest_wind[topic])

    def _on_lumped(self, topic: str, message: AccelStamped) -> None:
        a = message.accel
        values = np.array([a.linear.x, a.linear.z, a.angular.y])  # (d_u, d_w, d_q)
        if self._valid_sample(topic, values, self.config["max_lumped_disturbance"], "lumped"):
            self.latest_lumped[topic] = values
        if self.lockstep:
            tick = self._tick_of(topic, message.header.stamp)
            if tick is not None:
                self._deliver(topic, tick, self.latest_lumped[topic])

    def _deliver(self, topic: str, tick: int, value: np.ndarray) -> None:
        if self.finished:
            return
        refused = self.mailbox.put(topic, tick, value)
        if refused is not None:
            self._count_bad("inputs_late_or_duplicate", refused)
            return
        if self.started and self.mailbox.ready():
            self._lockstep_step()

    def _check_inputs_timeout(self) -> None:
        if self.finished:
            return
        waited = time.monotonic() - self.wait_since
        if waited > self.config["input_timeout_s"]:
            tick = self.mailbox.current_tick
            self._finish(
                f"plant: lockstep input timeout: no {', '.join(self.mailbox.missing())} stamped "
                f"t={self.tick_clock.seconds(tick):.3f} s (tick {tick}) within "
                f"{self.config['input_timeout_s']:g} s", EXIT_FAILURE)

    # -- stepping --------------------------------------------------------------------------
    def _lockstep_step(self) -> None:
        tick = self.mailbox.current_tick
        samples = self.mailbox.take()
        wind = sum((samples[t] for t in self.velocity_topics), np.zeros(3))
        lumped = sum((samples[t] for t in self.lumped_topics), np.zeros(3))
        self._advance(tick, samples[COMMAND_TOPIC], wind, lumped)

    def _realtime_step(self) -> None:
        if self.finished:
            return
        started = time.monotonic()
        tick = self.mailbox.current_tick
        stale = started - self.last_command_wall > self.config["command_timeout_s"]
        if stale and not self.failsafe_active:
            self._count_bad("failsafe_activations", "command timeout: failsafe (motors off, "
                            "servos hold)")
        self.failsafe_active = stale
        command = self.last_command.copy()
        if stale:
            command[[L.LEFT_MOTOR, L.RIGHT_MOTOR]] = 0.0
        wind = sum(self.latest_wind.values(), np.zeros(3))
        lumped = sum(self.latest_lumped.values(), np.zeros(3))
        self._publish_tick()
        self._advance(tick, command, wind, lumped)
        self.mailbox.current_tick += 1
        if time.monotonic() - started > self.tick_clock.period_s:
            self.counters["overruns"] += 1

    def _advance(self, tick: int, command: np.ndarray, wind: np.ndarray,
                 lumped: np.ndarray) -> None:
        stamp = self.tick_clock.stamp(tick)
        rate = self.simulator.derivative(command, wind, lumped)  # also RK4's first stage
        disturbance = self.simulator.true_disturbance(command, wind, lumped, rate)
        self.disturbance_pub.publish(self._disturbance_message(stamp, disturbance))
        self.simulator.step(command, wind, lumped, rate)
        self.last_inputs = (command, wind, lumped)
        if tick % self.status_every == 0:
            self.status_pub.publish(self._status_message(stamp))
        truth = self.simulator.ground_truth()  # of the new state: checked, then published
        stop = self.simulator.check(truth)
        if stop is not None:  # diverged or hit the wind wall
            self.status_pub.publish(self._status_message(stamp, error=stop.reason,
                                                         outcome=stop.outcome))
            self._finish(f"plant: run stopped, {stop.reason}", EXIT_FAILURE)
        done = tick + 1
        if self.total_ticks and done >= self.total_ticks:
            self.status_pub.publish(self._status_message(self.tick_clock.stamp(done),
                                                         outcome=Outcome.COMPLETED))
            self._finish(f"plant: run complete, {done} ticks "
                         f"({self.tick_clock.seconds(done):.3f} s)")
        if self.lockstep:
            self.wait_since = time.monotonic()
            self._publish_tick(truth)

    def _finish(self, reason: str, status: int = 0) -> None:
        """End the run once every reliable output has been acknowledged by its readers, so the
        last tick's messages reach the recorder before the process exits. Timers stop, and any
        later callback is ignored (the node may share an executor with others)."""
        self.finished = True
        for timer in (self.start_timer, self.watchdog, self.realtime_timer):
            if timer is not None:
                timer.cancel()
        for publisher in (self.odom_pub, self.imu_pub, self.disturbance_pub, self.status_pub,
                          self.clock_pub):
            publisher.wait_for_all_acked(Duration(seconds=FLUSH_TIMEOUT_S))
        raise RunFinished(reason, status)

    # -- outputs ---------------------------------------------------------------------------
    def _publish_tick(self, truth: GroundTruth | None = None) -> None:
        """Publish /clock, ground truth and IMU of the current state, stamped t_k.

        All three are computed first and then published back to back: /clock first, so a node
        on sim time has moved to t_k before data stamped t_k reach it (the wind nodes stamp
        their status with their clock); then the ground truth, which starts the longest branch
        of the tick (mocap emulator → bridge → observer); then the IMU sample of t_k, which the
        flight stack takes while the emulator works on the ground truth (computed after the
        ground truth's publication, it reached the flight stack with the mocap pose, whose way
        to the command it then lengthened, docs/performance.md)."""
        tick = self.mailbox.current_tick
        stamp = self.tick_clock.stamp(tick)
        truth = truth or self.simulator.ground_truth()
        specific_force = self.simulator.specific_force(*self.last_inputs, truth=truth)
        gyro, accel = self.imu.measure(truth.body_rates, specific_force)
        clock, odometry = wire.clock(stamp), self._odom_message(stamp, truth)
        imu = self._imu_message(stamp, gyro, accel)
        self.clock_pub.publish(clock)
        self.odom_pub.publish(odometry)
        self.imu_pub.publish(imu)

    # Per-tick messages are rosbags objects (stvtol_common.wire): the publishers send their CDR.
    def _odom_message(self, stamp: object, truth: GroundTruth) -> object:
        """Ground truth as nav_msgs/Odometry: NED position, FRD→NED quaternion, FRD body
        velocity [m/s] and rates [rad/s] (docs/design.md §3)."""
        return wire.odometry(stamp, MAP_NED, BASE_LINK_FRD, truth.position, truth.quaternion,
                             truth.velocity_body, truth.body_rates)

    def _imu_message(self, stamp: object, gyro: np.ndarray, accel: np.ndarray) -> object:
        """sensor_msgs/Imu: gyro [rad/s], specific force [m/s²], diagonal noise covariances,
        no orientation estimate (REP-145)."""
        return wire.imu(stamp, BASE_LINK_FRD, gyro, accel, *self.imu_covariances)

    def _disturbance_message(self, stamp: object, disturbance: np.ndarray) -> object:
        """The true lumped disturbance as AccelStamped: linear.x = d_u, linear.z = d_w
        [m/s²], angular.y = d_q [rad/s²]."""
        return wire.accel_stamped(stamp, MAP_NED,
                                  (disturbance[L.D_U], 0.0, disturbance[L.D_W]),
                                  (0.0, disturbance[L.D_Q], 0.0))

    def _status_message(self, stamp: object, error: str | None = None,
                        outcome: Outcome | None = None) -> DiagnosticArray:
        """The counters; the final one also carries the run's ``outcome`` (in words)."""
        status = DiagnosticStatus(name="stvtol/plant", hardware_id="simulated st-vtol")
        bad = any(self.counters[k] for k in ("commands_rejected", "wind_rejected",
                                             "inputs_late_or_duplicate")
                  ) or bool(self.undecodable_messages)
        if error is not None:
            status.level, status.message = DiagnosticStatus.ERROR, error
        elif self.failsafe_active:
            status.level, status.message = DiagnosticStatus.WARN, "command timeout: failsafe"
        elif bad:
            status.level, status.message = DiagnosticStatus.WARN, "bad inputs seen"
        else:
            status.level, status.message = DiagnosticStatus.OK, "ok"
        values = {"tick": self.mailbox.current_tick, **self.counters,
                  **self.undecodable_status()}
        if outcome is not None:
            values["outcome"] = outcome.value
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        return DiagnosticArray(header=Header(stamp=stamp, frame_id=MAP_NED), status=[status])


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point: ``plant --ros-args …``."""
    raise SystemExit(run_node(lambda: PlantNode(), argv))
