"""``mocap_emulator`` node: ``/stvtol/ground_truth/odom`` → ``/mocap/<body>/pose``.

A thin adapter over :class:`~stvtol_mocap_bridge.emulator_core.MocapEmulator` (batch size 1):
event-driven on the ground truth (lockstep, docs/design.md §4), the tick index comes from the
ground-truth stamp (``TickClock.tick_of``), and every released capture is published as a
``geometry_msgs/PoseStamped`` in the configured mocap convention, stamped with its capture time.
Ground-truth messages that are off the tick grid, repeat or go back in time, or carry NaN/Inf
are skipped, counted and logged (throttled) — a real mocap system would not see them either.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter

from stvtol_common import wire
from stvtol_common.entry import run_node
from stvtol_common.node import StvtolNode
from stvtol_common.params import ParameterError, ParamSpec, declare
from stvtol_common.qos import lockstep_qos, stream_qos
from stvtol_common.timing import TickClock
from stvtol_mocap_bridge.emulator_core import (
    EmulatorConfig,
    MocapEmulator,
    dropout_windows_from_flat,
)

NODE_NAME = "mocap_emulator"

EMULATOR_PARAMS: tuple[ParamSpec, ...] = (
    ParamSpec("body_name", "stvtol", "Rigid-body name; output topic /mocap/<body_name>/pose.",
              read_only=True),
    ParamSpec("pose_topic", "", "Output topic override (empty: /mocap/<body_name>/pose).",
              read_only=True),
    ParamSpec("mocap_frame", "enu", "Frame convention of the published pose (README 'Frames').",
              choices=("enu", "yup"), read_only=True),
    ParamSpec("frame_id", "world", "header.frame_id of the published pose (the mocap world).",
              read_only=True),
    ParamSpec("lockstep", True, "Lockstep QoS (reliable); false: best-effort sensor QoS.",
              read_only=True),
    ParamSpec("control_rate_hz", 200.0, "Tick rate of the ground truth [Hz] (docs/design.md §4).",
              minimum=1.0, maximum=100000.0, read_only=True),
    ParamSpec("rate_divisor", 1, "Capture every n-th tick (mocap rate = control rate / n).",
              minimum=1, maximum=1000, read_only=True),
    ParamSpec("latency_ticks", 0, "Delivery latency [ticks]: at tick k publish capture k - n.",
              minimum=0, maximum=10000, read_only=True),
    ParamSpec("position_noise_m", 0.001, "Position noise std per axis [m].",
              minimum=0.0, maximum=1.0, read_only=True),
    ParamSpec("attitude_noise_rad", 0.002, "Attitude noise std per body axis [rad].",
              minimum=0.0, maximum=1.0, read_only=True),
    ParamSpec("dropout_probability", 0.0, "Probability that a capture is lost.",
              minimum=0.0, maximum=1.0, read_only=True),
    ParamSpec("dropout_windows_s", [],
              "Scheduled dropouts as flat pairs [start, end, ...] of capture time [s], "
              "half-open [start, end); a zero-length pair is no window.", read_only=True,
              array_type=Parameter.Type.DOUBLE_ARRAY),
    ParamSpec("outlier_probability", 0.0, "Probability that a capture is an outlier (jump).",
              minimum=0.0, maximum=1.0, read_only=True),
    ParamSpec("outlier_times_s", [],
              "Scheduled outliers: the first capture at or after each time [s]; "
              "negative entries are ignored.", read_only=True,
              array_type=Parameter.Type.DOUBLE_ARRAY),
    ParamSpec("outlier_magnitude_m", 0.3, "Position offset of an outlier [m].",
              minimum=0.0, maximum=100.0, read_only=True),
    ParamSpec("seed", 0, "Seed of the noise/dropout/outlier generator.",
              minimum=0, maximum=2**62, read_only=True),
)


class MocapEmulatorNode(StvtolNode):
    """Mocap emulator (module docstring). ``kwargs`` go to ``rclpy.node.Node``."""

    kernel_modules = ("stvtol_mocap_bridge.kernels",)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        values = declare(self, EMULATOR_PARAMS)
        try:
            config = EmulatorConfig(
                frame=values["mocap_frame"],
                rate_divisor=values["rate_divisor"],
                latency_ticks=values["latency_ticks"],
                position_noise_m=values["position_noise_m"],
                attitude_noise_rad=values["attitude_noise_rad"],
                dropout_probability=values["dropout_probability"],
                dropout_windows_s=dropout_windows_from_flat(values["dropout_windows_s"]),
                outlier_probability=values["outlier_probability"],
                outlier_times_s=tuple(t for t in values["outlier_times_s"] if t >= 0.0),
                outlier_magnitude_m=values["outlier_magnitude_m"],
            )
        except ValueError as error:
            raise ParameterError(f"{self.get_name()}: invalid parameters: {error}") from error
        self.emulator = MocapEmulator(config, values["seed"])
        self.clock = TickClock(values["control_rate_hz"])
        self.frame_id = str(values["frame_id"])
        self.pose_topic = values["pose_topic"] or f"/mocap/{values['body_name']}/pose"
        self.last_tick: int | None = None
        self.published = 0
        self.dropped = 0
        self.outliers = 0
        self.skipped_ground_truth = 0

        lockstep = bool(values["lockstep"])
        self._pose_pub = self.create_publisher(
            PoseStamped, self.pose_topic, stream_qos(lockstep, sensor_like=True))
        self._pose_encoder = wire.PoseStampedEncoder(self.frame_id)
        # The ground truth is read straight from its CDR (stvtol_common.wire's fast paths).
        self.create_subscription(
            Odometry, "/stvtol/ground_truth/odom", self._on_ground_truth, lockstep_qos(),
            decode=wire.odometry_fields)
        self.get_logger().info(
            f"emulating {self.pose_topic} ({values['mocap_frame']}) at "
            f"{values['control_rate_hz'] / values['rate_divisor']:.1f} Hz, latency "
            f"{values['latency_ticks']} ticks, seed {values['seed']}")

    def _skip(self, why: str) -> None:
        self.skipped_ground_truth += 1
        self.get_logger().warning(
            f"/stvtol/ground_truth/odom: skipped a message: {why} "
            f"({self.skipped_ground_truth} skipped so far)", throttle_duration_sec=1.0)

    def _on_ground_truth(self, fields: tuple) -> None:
        """``fields``: :func:`stvtol_common.wire.odometry_fields` of the ground truth."""
        stamp_ns, _, _, values = fields
        tick = self.clock.tick_of_nanoseconds(stamp_ns)
        if tick is None:
            self._skip(f"stamp {stamp_ns} ns is not on the {self.clock.rate_hz} Hz tick grid")
            return
        if self.last_tick is not None and tick <= self.last_tick:
            self._skip(f"tick {tick} is not after the last tick {self.last_tick}")
            return
        position, quaternion = values[0:3], values[3:7]
        norm = math.sqrt(sum(c * c for c in quaternion))
        if not (all(map(math.isfinite, position + quaternion)) and norm > 0.0):
            self._skip(f"tick {tick}: NaN/Inf or zero quaternion in the pose")
            return
        self.last_tick = tick
        for sample in self.emulator.step(tick, stamp_ns, position,
                                         tuple(c / norm for c in quaternion)):
            self.outliers += int(sample.outlier[0] and sample.delivered[0])
            if not sample.delivered[0]:
                self.dropped += 1
                continue
            self._pose_pub.publish(self._pose_encoder.encode(
                sample.stamp_ns, sample.position[0], sample.quaternion_xyzw[0]))
            self.published += 1


def main(argv: Sequence[str] | None = None) -> int:
    """``ros2 run stvtol_mocap_bridge mocap_emulator`` entry point."""
    return run_node(MocapEmulatorNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
