"""``bridge`` node: mocap ``PoseStamped`` → ``/stvtol/odom`` + ``/stvtol/mocap/status``.

A thin adapter over :class:`~stvtol_mocap_bridge.pose_estimator.MocapPoseEstimator` and
:class:`~stvtol_mocap_bridge.stream_health.StreamHealth` (docs/design.md §3, §4):

* event-driven: one ``nav_msgs/Odometry`` per accepted pose, stamped with the pose's sample
  time, frame ``map_ned``, child ``base_link_frd``; the twist is in the child frame (REP-105);
  rejected samples publish nothing and are counted;
* staleness is judged against the node's clock: with ``use_sim_time`` on every ``/clock``
  message (no timers in lockstep), otherwise on a wall timer every ``stale_timeout_s``/4;
* ``/stvtol/mocap/status`` (``diagnostic_msgs/DiagnosticArray``) goes out on every OK↔STALE
  transition and every ``status_period_s`` of node time.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from stvtol_common import wire
from stvtol_common.entry import run_node
from stvtol_common.frames import BASE_LINK_FRD, MAP_NED
from stvtol_common.node import StvtolNode
from stvtol_common.params import ParameterError, ParamSpec, attach_validator, declare
from stvtol_common.qos import lockstep_qos, stream_qos
from stvtol_common.timing import nanoseconds_to_stamp
from stvtol_mocap_bridge.pose_estimator import (
    EstimatorConfig,
    MocapPoseEstimator,
    Verdict,
)
from stvtol_mocap_bridge.stream_health import StreamHealth, StreamState

NODE_NAME = "bridge"

#: Estimator settings that may change at runtime (validated; applied to the next sample).
RUNTIME_ESTIMATOR_KEYS = (
    "max_speed_mps", "max_angular_rate_radps", "jump_margin_m", "jump_margin_rad",
    "quaternion_norm_tolerance", "reset_gap_s",
)

BRIDGE_PARAMS: tuple[ParamSpec, ...] = (
    ParamSpec("body_name", "stvtol", "Mocap rigid-body name; input topic /mocap/<body_name>/pose.",
              read_only=True),
    ParamSpec("pose_topic", "", "Input topic override (empty: /mocap/<body_name>/pose).",
              read_only=True),
    ParamSpec("mocap_frame", "enu", "Frame convention of the input pose (README 'Frames').",
              choices=("enu", "yup"), read_only=True),
    ParamSpec("lockstep", True, "Lockstep QoS (reliable input); false: best-effort sensor QoS.",
              read_only=True),
    ParamSpec("expected_rate_hz", 200.0, "Nominal mocap rate [Hz] (dropout counting).",
              minimum=1.0, maximum=10000.0, read_only=True),
    ParamSpec("position_noise_m", 0.001, "Position noise std of the mocap [m] (filter R).",
              minimum=1e-6, maximum=1.0, read_only=True),
    ParamSpec("attitude_noise_rad", 0.002, "Attitude noise std of the mocap [rad] (filter R).",
              minimum=1e-6, maximum=1.0, read_only=True),
    ParamSpec("acceleration_psd", 0.3, "White-acceleration PSD q of the CV filter [m^2/s^3].",
              minimum=1e-6, maximum=1e4, read_only=True),
    ParamSpec("angular_acceleration_psd", 3.0,
              "White angular-acceleration PSD of the attitude filter [rad^2/s^3].",
              minimum=1e-6, maximum=1e5, read_only=True),
    ParamSpec("initial_velocity_std_mps", 1.0, "Velocity std after a filter (re)start [m/s].",
              minimum=1e-3, maximum=100.0, read_only=True),
    ParamSpec("initial_angular_rate_std_radps", 1.0,
              "Angular-rate std after a filter (re)start [rad/s].",
              minimum=1e-3, maximum=100.0, read_only=True),
    ParamSpec("max_speed_mps", 15.0, "Fastest physically possible speed; jump gate [m/s].",
              minimum=0.1, maximum=340.0),
    ParamSpec("max_angular_rate_radps", 20.0, "Fastest possible rotation; jump gate [rad/s].",
              minimum=0.1, maximum=1000.0),
    ParamSpec("jump_margin_m", 0.02, "Position jump gate margin for noise [m].",
              minimum=0.0, maximum=10.0),
    ParamSpec("jump_margin_rad", 0.05, "Attitude jump gate margin for noise [rad].",
              minimum=0.0, maximum=math.pi),
    ParamSpec("quaternion_norm_tolerance", 0.01,
              "Largest accepted | |q| - 1 | (smaller deviations are renormalised).",
              minimum=0.0, maximum=0.5),
    ParamSpec("reset_gap_s", 0.25, "A gap longer than this re-initialises the filter [s].",
              minimum=0.001, maximum=60.0),
    ParamSpec("stale_timeout_s", 0.1,
              "Stream is STALE when the newest accepted sample is older than this [s].",
              minimum=0.001, maximum=60.0),
    ParamSpec("status_period_s", 0.5, "Period of the diagnostics message [s] (node time).",
              minimum=0.01, maximum=60.0, read_only=True),
    ParamSpec("pose_output", "measured",
              "Pose in the odometry: the measured (converted) pose or the filtered one.",
              choices=("measured", "filtered"), read_only=True),
    ParamSpec("odom_topic", "/stvtol/odom", "Output odometry topic.", read_only=True),
    ParamSpec("status_topic", "/stvtol/mocap/status", "Output diagnostics topic.",
              read_only=True),
)

_REJECTION_TEXT = {
    Verdict.DUPLICATE_STAMP: "duplicate stamp (same as the last accepted sample)",
    Verdict.OUT_OF_ORDER: "stamp older than the last accepted sample",
    Verdict.NON_FINITE: "NaN/Inf in position or orientation",
    Verdict.BAD_QUATERNION: "orientation quaternion is not unit",
    Verdict.JUMP: "jump larger than physically possible (marker swap?)",
}


def estimator_config_from(values: Mapping[str, Any]) -> EstimatorConfig:
    """Build the estimator settings from parameter values (raises ``ValueError`` on a bad mix)."""
    names = {f.name for f in dataclasses.fields(EstimatorConfig)} - {"frame"}
    return EstimatorConfig(frame=values["mocap_frame"],
                           **{name: values[name] for name in names if name in values})


def _check_cross_rules(values: Mapping[str, Any]) -> str | None:
    """Rules across parameters; the reason they fail, or ``None``."""
    try:
        estimator_config_from(values)
    except ValueError as error:
        return str(error)
    if values["stale_timeout_s"] * values["expected_rate_hz"] < 2.0:
        return (f"'stale_timeout_s' = {values['stale_timeout_s']} must span at least two "
                f"expected periods (1/{values['expected_rate_hz']} s)")
    return None


class MocapBridgeNode(StvtolNode):
    """Mocap pose bridge (module docstring). ``kwargs`` go to ``rclpy.node.Node``."""

    kernel_modules = ("stvtol_mocap_bridge.kernels",)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self._values = declare(self, BRIDGE_PARAMS)
        reason = _check_cross_rules(self._values)
        if reason is not None:
            raise ParameterError(f"{self.get_name()}: invalid parameters: {reason}")
        attach_validator(self, BRIDGE_PARAMS, self._check_runtime)
        self.add_post_set_parameters_callback(self._apply_runtime)

        values = self._values
        self.estimator = MocapPoseEstimator(estimator_config_from(values))
        self.health = StreamHealth(round(values["stale_timeout_s"] * 1e9))
        self.pose_topic = values["pose_topic"] or f"/mocap/{values['body_name']}/pose"
        self._use_sim_time = bool(self.get_parameter("use_sim_time").value)
        self._status_period_ns = round(values["status_period_s"] * 1e9)
        self._last_clock_ns: int | None = None
        self._last_status_ns: int | None = None
        self._reported_rejected = 0
        self._reported_dropouts = 0
        self.odom_published = 0
        self._odometry_encoder = wire.OdometryEncoder(MAP_NED, BASE_LINK_FRD)
        self._filtered_pose = values["pose_output"] == "filtered"  # read-only parameter

        lockstep = bool(values["lockstep"])
        self._odom_pub = self.create_publisher(
            Odometry, values["odom_topic"], stream_qos(lockstep, sensor_like=False))
        self._status_pub = self.create_publisher(
            DiagnosticArray, values["status_topic"], lockstep_qos(depth=100))
        # Both inputs are read straight from their CDR (stvtol_common.wire's fast paths).
        self.create_subscription(
            PoseStamped, self.pose_topic, self._on_pose, stream_qos(lockstep, sensor_like=True),
            decode=wire.pose_stamped_fields)
        if self._use_sim_time:
            # Best effort matches reliable and best-effort /clock publishers alike.
            self.create_subscription(
                Clock, "/clock", self._on_clock,
                QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT),
                decode=wire.clock_fields)
        else:
            check_period = min(values["stale_timeout_s"] / 4.0, values["status_period_s"])
            self.create_timer(check_period, self._on_wall_timer)
        self.get_logger().info(
            f"bridging {self.pose_topic} ({values['mocap_frame']}) -> {values['odom_topic']}, "
            f"stale after {values['stale_timeout_s']} s, "
            f"{'sim' if self._use_sim_time else 'system'} time")

    # ---- parameters -------------------------------------------------------------------
    def _check_runtime(self, proposed: Mapping[str, Any]) -> str | None:
        merged = {**self._values, **proposed}
        return _check_cross_rules(merged)

    def _apply_runtime(self, parameters: list[Parameter]) -> None:
        changed = {p.name: p.value for p in parameters if p.name in self._values}
        self._values.update(changed)
        if any(name in changed for name in RUNTIME_ESTIMATOR_KEYS):
            self.estimator.config = estimator_config_from(self._values)
        if "stale_timeout_s" in changed:
            self.health.stale_timeout_ns = round(self._values["stale_timeout_s"] * 1e9)

    # ---- time -------------------------------------------------------------------------
    @property
    def clock_ns(self) -> int | None:
        """Newest ``/clock`` time processed [ns] (``None`` before the first / without sim time)."""
        return self._last_clock_ns

    def _now_ns(self) -> int:
        if self._use_sim_time and self._last_clock_ns is not None:
            return self._last_clock_ns
        return self.get_clock().now().nanoseconds

    def _on_clock(self, now_ns: int) -> None:
        """``now_ns``: the ``/clock`` time [ns] (:func:`stvtol_common.wire.clock_fields`)."""
        if self._last_clock_ns is not None and now_ns < self._last_clock_ns:
            self.get_logger().warning(
                f"/clock jumped back {self._last_clock_ns - now_ns} ns; status timing restarted")
            self._last_status_ns = None
        self._last_clock_ns = now_ns
        self._tick(now_ns)

    def _on_wall_timer(self) -> None:
        self._tick(self._now_ns())

    def _tick(self, now_ns: int) -> None:
        change = self.health.check(now_ns)
        if change is not None:
            self._log_transition(change, now_ns)
        due = (self._last_status_ns is None
               or now_ns - self._last_status_ns >= self._status_period_ns)
        if change is not None or due:
            self.publish_status(now_ns)

    # ---- data -------------------------------------------------------------------------
    def _on_pose(self, fields: tuple) -> None:
        """``fields``: :func:`stvtol_common.wire.pose_stamped_fields` of the sample."""
        stamp_ns, _, values = fields
        position, quaternion = values[:3], values[3:]
        estimator = self.estimator
        verdict = estimator.step(stamp_ns, position, quaternion)
        if not verdict.accepted:
            self.get_logger().warning(
                f"{self.pose_topic}: rejected sample stamped {stamp_ns / 1e9:.6f} s: "
                f"{_REJECTION_TEXT[verdict]} (position {position}, orientation {quaternion}); "
                f"{estimator.counters.rejected} rejected so far",
                throttle_duration_sec=1.0)
            return
        if verdict is Verdict.RESET and estimator.counters.resets > 1:
            self.get_logger().warning(
                f"{self.pose_topic}: filter re-initialised after a gap longer than "
                f"{estimator.config.reset_gap_s} s", throttle_duration_sec=1.0)
        self._odom_pub.publish(self._odometry(stamp_ns))
        self.odom_published += 1
        now_ns = self._now_ns()
        change = self.health.record_accepted(stamp_ns, now_ns)
        if change is not None:
            self._log_transition(change, now_ns)
            self.publish_status(now_ns)

    def _odometry(self, stamp_ns: int) -> bytes:
        """nav_msgs/Odometry's CDR of the sample just accepted (:class:`stvtol_common.wire.
        OdometryEncoder`): NED pose with its 6×6 covariance, FRD body velocity [m/s] and rates
        [rad/s] with theirs (:meth:`MocapPoseEstimator.odometry_values`)."""
        return self._odometry_encoder.encode(
            stamp_ns, *self.estimator.odometry_values(self._filtered_pose))

    # ---- diagnostics ------------------------------------------------------------------
    def _log_transition(self, state: StreamState, now_ns: int) -> None:
        age = self.health.age_ns(now_ns)
        if state is StreamState.STALE:
            since = "never received" if age is None else f"newest is {age / 1e9:.3f} s old"
            self.get_logger().warning(f"{self.pose_topic}: STALE ({since})")
        else:
            self.get_logger().info(f"{self.pose_topic}: OK (receiving again)")

    def status(self, now_ns: int) -> DiagnosticStatus:
        """The current ``DiagnosticStatus`` of the stream."""
        counters = self.estimator.counters
        health = self.health
        age = health.age_ns(now_ns)
        new_rejected = counters.rejected - self._reported_rejected
        new_dropouts = counters.dropouts - self._reported_dropouts
        status = DiagnosticStatus()
        status.name = f"{self.get_name()}: {self.pose_topic}"
        status.hardware_id = str(self._values["body_name"])
        if health.state is StreamState.STALE:
            status.level = DiagnosticStatus.STALE
            status.message = ("STALE: no pose received yet" if age is None
                              else f"STALE: newest pose is {age / 1e9:.3f} s old")
        elif new_rejected or new_dropouts:
            status.level = DiagnosticStatus.WARN
            status.message = (f"OK with faults since the last report: {new_rejected} rejected, "
                              f"{new_dropouts} dropped")
        else:
            status.level = DiagnosticStatus.OK
            status.message = "OK"
        values: dict[str, str] = {
            "state": health.state.value,
            "rate_hz": f"{health.rate_hz:.3f}",
            "expected_rate_hz": f"{self._values['expected_rate_hz']:.3f}",
            "latency_mean_s": f"{health.latency_mean_s:.6f}",
            "latency_max_s": f"{health.latency_max_s:.6f}",
            "age_s": "inf" if age is None else f"{age / 1e9:.6f}",
            "stale_timeout_s": f"{health.stale_timeout_ns / 1e9:.6f}",
            "stale_events": str(health.stale_events),
            "recoveries": str(health.recoveries),
        }
        values.update({key: str(value) for key, value in counters.as_dict().items()})
        values.update(self.undecodable_status())
        status.values = [KeyValue(key=key, value=value) for key, value in values.items()]
        return status

    def publish_status(self, now_ns: int) -> None:
        """Publish the diagnostics now (stamped ``now_ns``)."""
        msg = DiagnosticArray()
        msg.header.stamp = nanoseconds_to_stamp(max(now_ns, 0))
        msg.status = [self.status(now_ns)]
        self._status_pub.publish(msg)
        self._reported_rejected = self.estimator.counters.rejected
        self._reported_dropouts = self.estimator.counters.dropouts
        self._last_status_ns = now_ns


def main(argv: Sequence[str] | None = None) -> int:
    """``ros2 run stvtol_mocap_bridge bridge`` entry point."""
    return run_node(MocapBridgeNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
