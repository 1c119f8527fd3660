"""``foxglove`` node: the graph's topics live over the Foxglove WebSocket protocol (issue 19).

Serves ``ws://127.0.0.1:<port>`` (loopback only) with the ``foxglove-sdk`` server. Every topic
of the graph (the ``topics`` list plus everything under ``prefixes``, as the recorder chooses
them) becomes a channel carrying the samples' raw CDR bytes, message encoding ``cdr``, with the
type's ROS 2 message definition as its schema (encoding ``ros2msg``, the text a rosbag2 MCAP file
holds: :mod:`stvtol_bringup.msgdefs`), so Foxglove decodes every topic. Three channels of its own:

* ``/foxglove/scene`` (``foxglove.SceneUpdate``) — the vehicle, the target (setpoint), the wind at
  the vehicle and the fan wall, every ``1/scene_rate_hz`` s of wall time
  (:mod:`stvtol_bringup.foxglove_scene`); the wall's geometry comes from the fawg parameters in
  ``/stvtol/run/info``, else from this node's ``wall_*`` parameters when ``wall`` is on;
* ``/foxglove/transforms`` (``foxglove.FrameTransforms``) — the z-up ``world`` frame above
  ``map_ned``;
* ``/foxglove/flight`` (JSON) — pitch θ [deg], altitude [m], target altitude, wind speed, one
  per sample of ``vehicle_topic``: what the shipped layout plots (θ needs no quaternion maths
  in the viewer, and has no Euler singularity at hover).

The node is a pure observer of the graph, so a lockstep run records the same payloads with it or
without it (tested): it publishes nothing on ROS, it is no node of the run plan (no other node's
``expected_readers`` or the plant's ``wait_for_subscribers`` counts it, the start gate does not
wait for it), and it subscribes best effort and volatile, keep-last ``queue_depth``: a writer never
keeps a sample or waits for an acknowledgement for it, a view that falls behind drops samples
(the server too: ``message_backlog`` per client). ``/stvtol/run/info`` alone is taken reliable and
transient local (``latched_qos``), one sample per run. Every channel is advertised from the start
(contract topics) or once the graph shows a publisher (others, polled every
``discovery_period_s``), but a topic is subscribed on ROS only while a client subscribes to its
channel, or to the scene or flight values it feeds (checked every 0.1 s): nobody watching, the
node takes no samples at all.

SIGINT/SIGTERM → the server is stopped and the process exits 0.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import foxglove
from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription

from stvtol_bringup import foxglove_scene as scene
from stvtol_bringup.contract import (
    CONTRACT_TYPES,
    DEFAULT_PREFIXES,
    LATCHED_TOPICS,
    RUN_INFO_TOPIC,
    normalise_topic,
    selection,
    wanted,
)
from stvtol_bringup.drain import drain
from stvtol_bringup.msgdefs import MessageDefinitions, UnknownMessageType
from stvtol_bringup.ros_types import import_message_type
from stvtol_common.entry import EXIT_INTERRUPTED, EXIT_OK, run_node
from stvtol_common.node import StvtolNode
from stvtol_common.params import ParameterError, ParamSpec, attach_validator, declare
from stvtol_common.qos import latched_qos

#: Interface the server binds: loopback only.
HOST = "127.0.0.1"
#: Most queued samples one callback takes from its subscription (as the recorder).
DRAIN_LIMIT = 200
#: How often the ROS subscriptions follow what the clients watch [s, wall].
SUBSCRIBE_PERIOD_S = 0.1
SCENE_TOPIC = "/foxglove/scene"
TRANSFORMS_TOPIC = "/foxglove/transforms"
FLIGHT_TOPIC = "/foxglove/flight"

SPECS = (
    ParamSpec("port", 8765, "TCP port of the WebSocket server on 127.0.0.1; 0 = any free port "
              "(the log names it).", minimum=0, maximum=65535, read_only=True),
    ParamSpec("topics", [RUN_INFO_TOPIC], "Topics served by name (absolute).", read_only=True),
    ParamSpec("prefixes", list(DEFAULT_PREFIXES), "Serve every topic under these name prefixes "
              "(whole segments; '/' = everything). Use [''] for none.", read_only=True),
    ParamSpec("queue_depth", 50, "Keep-last depth of every (best-effort) subscription "
              "[messages].", minimum=1, maximum=100_000, read_only=True),
    ParamSpec("discovery_period_s", 0.5, "Graph polling period for new topics [s, wall].",
              minimum=0.05, maximum=10.0, read_only=True),
    ParamSpec("scene_rate_hz", 20.0, "Rate of /foxglove/scene and /foxglove/transforms "
              "[Hz, wall].", minimum=0.5, maximum=200.0, read_only=True),
    ParamSpec("message_backlog", 1024, "Outgoing messages buffered per client before the "
              "oldest is dropped [messages].", minimum=16, maximum=1_000_000, read_only=True),
    ParamSpec("vehicle_topic", "/stvtol/odom", "nav_msgs/Odometry drawn as the vehicle (NED).",
              read_only=True),
    ParamSpec("target_topic", "/stvtol/setpoint", "geometry_msgs/PoseStamped drawn as the "
              "target (NED).", read_only=True),
    ParamSpec("wind_topic", "/wind/fawg/velocity", "geometry_msgs/Vector3Stamped drawn as the "
              "wind arrow at the vehicle (NED, m/s); empty = none.", read_only=True),
    ParamSpec("wall", True, "Draw the fan wall: as /stvtol/run/info's fawg parameters place it "
              "(a run without a fawg node has none), else as wall_center_ned/wall_azimuth_deg/"
              "wall_size_m (a real flight).", read_only=True),
    ParamSpec("wall_center_ned", [1.5, 0.0, -1.0], "Fan wall centre before the azimuth, NED "
              "[m] (used without run info).", read_only=True),
    ParamSpec("wall_azimuth_deg", 0.0, "Fan wall azimuth β [deg] (used without run info).",
              minimum=-360.0, maximum=360.0, read_only=True),
    ParamSpec("wall_size_m", [1.2, 1.2], "Fan area width, height [m] (used without run info).",
              read_only=True),
)


@dataclass
class ServedTopic:
    """A Foxglove channel and, while it is watched, the subscription that feeds it."""

    name: str
    msgtype: str
    message_class: type
    channel: foxglove.Channel
    subscription: Subscription | None = None
    forwarded: int = 0


def _best_effort(depth: int) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)


class FoxgloveBridge(StvtolNode):
    """The live view's server; :meth:`close` (run_node calls it) stops it."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("foxglove", **kwargs)
        self.params = declare(self, SPECS)
        attach_validator(self, SPECS)
        self.topic_list, self.prefix_list = selection(self.params["topics"],
                                                      self.params["prefixes"])
        self.vehicle_topic = normalise_topic(self.params["vehicle_topic"])
        self.target_topic = normalise_topic(self.params["target_topic"])
        wind = self.params["wind_topic"].strip()
        self.wind_topic = normalise_topic(wind) if wind else ""
        self._scene_inputs = {self.vehicle_topic, self.target_topic, self.wind_topic} - {""}
        self.wall: scene.WallBox | None = self._parameter_wall()
        self.definitions = MessageDefinitions()
        self.typestore = self.definitions.typestore
        self.fox_context = foxglove.Context()
        self.served: dict[str, ServedTopic] = {}
        self._unknown: set[str] = set()
        #: Latest raw sample of the topics the scene draws.
        self._latest: dict[str, bytes] = {}
        self._flight_extra: dict[str, float] = {}
        self.scene_channel = foxglove.channels.SceneUpdateChannel(SCENE_TOPIC,
                                                                  context=self.fox_context)
        self.transforms_channel = foxglove.channels.FrameTransformsChannel(
            TRANSFORMS_TOPIC, context=self.fox_context)
        self.flight_channel = foxglove.Channel(FLIGHT_TOPIC, schema=scene.FLIGHT_SCHEMA,
                                               context=self.fox_context)
        try:
            self.server = foxglove.start_server(
                name="stvtol", host=HOST, port=int(self.params["port"]), context=self.fox_context,
                message_backlog_size=int(self.params["message_backlog"]))
        except Exception as error:  # noqa: BLE001 - the SDK raises its own types (port in use)
            reason = str(error).removeprefix("FoxgloveError: ")
            raise ParameterError(f"foxglove: cannot serve on {HOST}:{self.params['port']}: "
                                 f"{reason}") from None
        self.port = int(self.server.port)
        for topic, msgtype in CONTRACT_TYPES.items():
            if wanted(topic, self.topic_list, self.prefix_list):
                self._serve(topic, msgtype)
        for topic in (self.vehicle_topic, self.target_topic, self.wind_topic, RUN_INFO_TOPIC):
            if topic and topic not in self.served and topic in CONTRACT_TYPES:
                self._serve(topic, CONTRACT_TYPES[topic])
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._discovery_timer = self.create_timer(self.params["discovery_period_s"],
                                                  self.discover, clock=steady)
        self._scene_timer = self.create_timer(1.0 / self.params["scene_rate_hz"],
                                              self.publish_scene, clock=steady)
        self._subscribe_timer = self.create_timer(SUBSCRIBE_PERIOD_S, self.follow_clients,
                                                  clock=steady)
        self.discover()
        self.follow_clients()
        self.get_logger().info(f"serving ws://{HOST}:{self.port} (Foxglove WebSocket)")

    # -- parameters ---------------------------------------------------------------------------
    def _parameter_wall(self) -> scene.WallBox | None:
        if not self.params["wall"]:
            return None
        center, size = self.params["wall_center_ned"], self.params["wall_size_m"]
        if len(center) != 3 or not all(math.isfinite(float(v)) for v in center):
            raise ParameterError(f"foxglove: invalid parameter 'wall_center_ned' = {center!r}: "
                                 "three finite numbers [m]")
        if len(size) != 2 or not all(math.isfinite(float(v)) and float(v) > 0 for v in size):
            raise ParameterError(f"foxglove: invalid parameter 'wall_size_m' = {size!r}: "
                                 "width and height, positive [m]")
        beta = math.radians(float(self.params["wall_azimuth_deg"]))
        x, y, z = (float(v) for v in center)
        c, s = math.cos(beta), math.sin(beta)
        return scene.WallBox((c * x - s * y, s * x + c * y, z), beta,
                             (scene.WALL_DEPTH_M, float(size[0]), float(size[1])))

    # -- subscriptions ------------------------------------------------------------------------
    def _serve(self, topic: str, msgtype: str) -> None:
        try:
            message_class = import_message_type(msgtype)
            definition = self.definitions.get(msgtype)
        except (ImportError, UnknownMessageType) as error:
            if msgtype not in self._unknown:
                self._unknown.add(msgtype)
                self.get_logger().error(f"cannot serve {topic}: {error}")
            return
        channel = foxglove.Channel(
            topic, message_encoding="cdr", context=self.fox_context,
            schema=foxglove.Schema(name=msgtype, encoding="ros2msg",
                                   data=definition.text.encode("utf8")))
        self.served[topic] = ServedTopic(topic, msgtype, message_class, channel)

    def _watched(self, entry: ServedTopic) -> bool:
        """Whether ``entry``'s samples are needed now: a client subscribes to its channel, or
        to the scene or flight values it feeds; the run info always (one latched sample)."""
        if entry.name == RUN_INFO_TOPIC or entry.channel.has_sinks():
            return True
        return entry.name in self._scene_inputs and (self.scene_channel.has_sinks()
                                                     or self.flight_channel.has_sinks())

    def follow_clients(self) -> None:
        """Subscribe to the topics the clients watch, unsubscribe from the others."""
        for entry in self.served.values():
            watched = self._watched(entry)
            if watched and entry.subscription is None:
                qos = (latched_qos() if entry.name in LATCHED_TOPICS
                       else _best_effort(int(self.params["queue_depth"])))
                entry.subscription = self.create_subscription(
                    entry.message_class, entry.name, self._make_callback(entry), qos, raw=True)
            elif not watched and entry.subscription is not None:
                self.destroy_subscription(entry.subscription)
                entry.subscription = None
                self._latest.pop(entry.name, None)

    def discover(self) -> None:
        """Serve newly published wanted topics (the publishers' type; the first of several)."""
        for topic, types in self.get_topic_names_and_types():
            if topic in self.served or not types:
                continue
            if not wanted(topic, self.topic_list, self.prefix_list):
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            published = sorted({p.topic_type for p in publishers})
            if published[0] not in self._unknown:
                self._serve(topic, published[0])

    # -- data ---------------------------------------------------------------------------------
    def _make_callback(self, entry: ServedTopic) -> Callable[[bytes], None]:
        keep = entry.name in self._scene_inputs or entry.name == RUN_INFO_TOPIC

        def forward(data: bytes) -> None:
            self._forward(entry, data, keep)

        def on_message(data: bytes) -> None:
            forward(data)
            if entry.subscription is not None:
                drain(entry.subscription, forward, DRAIN_LIMIT)

        return on_message

    def _forward(self, entry: ServedTopic, data: bytes, keep: bool) -> None:
        if entry.channel.has_sinks():
            entry.channel.log(bytes(data))
            entry.forwarded += 1
        if keep:
            self._latest[entry.name] = data
            if entry.name == RUN_INFO_TOPIC:
                self._on_run_info(data)
            elif entry.name == self.vehicle_topic and self.flight_channel.has_sinks():
                self._publish_flight(data)

    def _decode(self, data: bytes, msgtype: str) -> Any | None:
        try:
            return self.typestore.deserialize_cdr(data, msgtype)
        except Exception as error:  # noqa: BLE001 - a malformed sample: skip it, say so
            self.get_logger().warning(f"{msgtype} sample not decodable: {error}",
                                      throttle_duration_sec=5.0)
            return None

    def _on_run_info(self, data: bytes) -> None:
        message = self._decode(data, CONTRACT_TYPES[RUN_INFO_TOPIC])
        if message is None or not self.params["wall"]:
            return
        try:
            geometry = scene.wall_from_run_info(message.data)
        except (ValueError, TypeError) as error:
            self.get_logger().warning(f"run info: no wall geometry ({error})")
            return
        self.wall = None if geometry is None else scene.wall_box(geometry)

    def _pose_of(self, topic: str, msgtype: str) -> tuple[tuple[float, ...], tuple[float, ...],
                                                           int] | None:
        data = self._latest.get(topic)
        message = None if data is None else self._decode(data, msgtype)
        if message is None:
            return None
        pose = message.pose.pose if msgtype == "nav_msgs/msg/Odometry" else message.pose
        p, q = pose.position, pose.orientation
        stamp = message.header.stamp
        return ((p.x, p.y, p.z), (q.x, q.y, q.z, q.w),
                int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec))

    def _wind(self) -> tuple[float, float, float] | None:
        data = self._latest.get(self.wind_topic) if self.wind_topic else None
        message = None if data is None else self._decode(data, "geometry_msgs/msg/Vector3Stamped")
        if message is None:
            return None
        return (message.vector.x, message.vector.y, message.vector.z)

    def _publish_flight(self, data: bytes) -> None:
        message = self._decode(data, "nav_msgs/msg/Odometry")
        if message is None:
            return
        p, q = message.pose.pose.position, message.pose.pose.orientation
        try:
            values = scene.flight_values((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
        except ValueError:  # a zero quaternion
            return
        stamp = message.header.stamp
        values["stamp_s"] = stamp.sec + 1e-9 * stamp.nanosec
        values.update(self._flight_extra)
        self.flight_channel.log(json.dumps(values).encode("utf8"))

    def publish_scene(self) -> None:
        """The scene and the display transform (only while a client subscribes to them)."""
        now = time.time_ns()
        if self.transforms_channel.has_sinks():
            self.transforms_channel.log(scene.frame_transforms(now))
        scene_wanted = self.scene_channel.has_sinks()
        if not scene_wanted and not self.flight_channel.has_sinks():
            return
        vehicle = self._pose_of(self.vehicle_topic, "nav_msgs/msg/Odometry")
        target = self._pose_of(self.target_topic, "geometry_msgs/msg/PoseStamped")
        wind = self._wind()
        extra: dict[str, float] = {}
        if target is not None:
            extra.update(target_altitude_m=-float(target[0][2]),
                         target_north_m=float(target[0][0]))
        if wind is not None:
            extra["wind_speed_mps"] = math.sqrt(sum(float(v) ** 2 for v in wind))
        self._flight_extra = extra
        if scene_wanted:
            self.scene_channel.log(scene.scene_update(
                now, None if vehicle is None else vehicle[:2],
                None if target is None else target[0], wind, self.wall))

    def counts(self) -> dict[str, int]:
        """Samples forwarded to clients per topic so far."""
        return {name: entry.forwarded for name, entry in self.served.items() if entry.forwarded}

    def close(self) -> None:
        """Stop the server (idempotent)."""
        server = getattr(self, "server", None)
        if server is not None:
            server.stop()
            self.server = None


def main(argv: list[str] | None = None) -> int:
    """Console script ``foxglove``; a signal-initiated stop is the normal end (exit 0)."""
    status = run_node(FoxgloveBridge, argv, executor_kind="single")
    return EXIT_OK if status == EXIT_INTERRUPTED else status


if __name__ == "__main__":
    sys.exit(main())
