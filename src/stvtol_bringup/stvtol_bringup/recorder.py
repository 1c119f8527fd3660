"""``recorder`` node: record topics raw (serialized CDR) into a rosbag2/MCAP bag (design §9).

Subscribes with ``raw=True`` so payloads are written exactly as they travelled, never decoded.
Topics: the ``topics`` list plus everything under ``prefixes``. Contract topics (docs/design.md §3)
are subscribed at start-up, before any publisher exists, so tick 0 of a lockstep run is never
missed; other topics are discovered from the ROS graph every ``discovery_period_s`` (wall clock).
QoS follows the publishers like ``ros2 bag record``: reliable unless a publisher is best effort,
transient local only when every publisher is (``/stvtol/run/info`` is always subscribed transient
local, matching ``latched_qos()``), keep-last ``queue_depth`` deep.

SIGINT/SIGTERM → the bag is closed completely (summary, indexes, ``metadata.yaml``) and the process
exits 0. The open chunk is flushed to the file every ``flush_period_s``, so after SIGKILL every
chunk already written is readable and ``stvtol-bag repair`` rebuilds the bag.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription

from stvtol_bringup.bag_writer import COMPRESSIONS, BagWriter, qos_dict
from stvtol_bringup.contract import (
    CONTRACT_TYPES,
    DEFAULT_PREFIXES,
    LATCHED_TOPICS,
    RUN_INFO_TOPIC,
    selection,
    wanted,
)
from stvtol_bringup.drain import drain
from stvtol_bringup.msgdefs import MessageDefinitions, UnknownMessageType
from stvtol_bringup.ros_types import import_message_type
from stvtol_common.entry import EXIT_INTERRUPTED, EXIT_OK, run_node
from stvtol_common.node import StvtolNode
from stvtol_common.params import ParameterError, ParamSpec, attach_validator, declare
from stvtol_common.qos import LOCKSTEP_DEPTH, latched_qos, lockstep_qos

#: Most queued samples one callback takes from its subscription (:mod:`stvtol_bringup.drain`).
DRAIN_LIMIT = 500

SPECS = (
    ParamSpec("output", "", "Bag directory to create; empty = bags/run_<UTC date>_<time> under "
              "the working directory. Must not exist or be empty.", read_only=True),
    ParamSpec("topics", [RUN_INFO_TOPIC], "Topics recorded by name (absolute).", read_only=True),
    ParamSpec("prefixes", list(DEFAULT_PREFIXES), "Record every topic under these name prefixes "
              "(whole segments; '/' = everything). Use [''] for none.", read_only=True),
    ParamSpec("queue_depth", LOCKSTEP_DEPTH, "Keep-last depth of every subscription [messages].",
              minimum=10, maximum=1_000_000, read_only=True),
    ParamSpec("discovery_period_s", 0.2, "Graph polling period for new topics [s, wall].",
              minimum=0.01, maximum=10.0),
    ParamSpec("flush_period_s", 0.5, "Close the open MCAP chunk and push it to disk at least "
              "this often [s, wall]; bounds the loss on SIGKILL.", minimum=0.01, maximum=60.0),
    ParamSpec("chunk_size_bytes", 262_144, "MCAP chunk size before compression [bytes].",
              minimum=4096, maximum=64 * 1024 * 1024, read_only=True),
    ParamSpec("compression", "none", "MCAP chunk compression.", choices=tuple(COMPRESSIONS),
              read_only=True),
    ParamSpec("status_period_s", 1.0, "Period of the /stvtol/recorder/status diagnostics "
              "[s, wall].", minimum=0.1, maximum=60.0, read_only=True),
)

#: The recorder's own diagnostics; never recorded by itself.
STATUS_TOPIC = "/stvtol/recorder/status"


@dataclass
class RecordedTopic:
    """A subscription and the bag channel it feeds."""

    name: str
    msgtype: str
    subscription: Subscription
    best_effort: bool
    channel_id: int | None = None
    received: int = 0


def default_output_dir() -> Path:
    """``bags/run_<UTC yyyymmdd_HHMMSS>`` under the working directory."""
    return Path("bags") / time.strftime("run_%Y%m%d_%H%M%S", time.gmtime())


def _policy_name(value: Any) -> str:
    return getattr(value, "name", str(value)).lower()


class Recorder(StvtolNode):
    """Raw bag recorder; call :meth:`close` (run_node does) to finish the bag."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("recorder", **kwargs)
        self.params = declare(self, SPECS)
        attach_validator(self, SPECS)
        self.topic_list, self.prefix_list = selection(self.params["topics"],
                                                      self.params["prefixes"])
        output = self.params["output"].strip()
        directory = Path(output) if output else default_output_dir()
        try:
            self.writer = BagWriter(
                directory,
                chunk_size=int(self.params["chunk_size_bytes"]),
                compression=self.params["compression"],
                definitions=MessageDefinitions(),
            )
        except (FileExistsError, OSError) as error:
            raise ParameterError(
                f"recorder: invalid parameter 'output' = {output!r}: {error}"
            ) from None
        self.recorded: dict[str, RecordedTopic] = {}
        #: Publisher count of each topic at its last inspection (see :meth:`discover`).
        self._inspected_publishers: dict[str, int] = {}
        self._unknown_types: set[str] = set()
        #: Problems met so far (diagnostics): unknown/undefinable types, failed writes,
        #: undecodable run info.
        self.problems: dict[str, int] = {"unknown_type": 0, "write_error": 0,
                                         "bad_run_info": 0}
        self._use_sim_time = bool(self.get_parameter("use_sim_time").value)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        for topic, msgtype in CONTRACT_TYPES.items():
            if wanted(topic, self.topic_list, self.prefix_list):
                self._subscribe(topic, msgtype, best_effort=False)
        self._discovery_timer = self.create_timer(
            self.params["discovery_period_s"], self.discover, clock=steady
        )
        self._flush_timer = self.create_timer(
            self.params["flush_period_s"], self.writer.flush, clock=steady
        )
        self.status_publisher = self.create_publisher(DiagnosticArray, STATUS_TOPIC, 10)
        self._status_timer = self.create_timer(
            self.params["status_period_s"], self.publish_status, clock=steady
        )
        self.add_post_set_parameters_callback(self._on_period_change)
        self.discover()
        self.get_logger().info(f"recording into {self.writer.directory}")

    # -- parameters ---------------------------------------------------------------------------
    def _on_period_change(self, parameters: list[Any]) -> None:
        """Apply accepted period changes (runs after the validator has accepted them)."""
        for parameter in parameters:
            if parameter.name == "discovery_period_s":
                self._discovery_timer.timer_period_ns = int(parameter.value * 1e9)
            elif parameter.name == "flush_period_s":
                self._flush_timer.timer_period_ns = int(parameter.value * 1e9)

    # -- subscriptions ------------------------------------------------------------------------
    def _qos(self, topic: str, best_effort: bool, transient_local: bool) -> QoSProfile:
        if topic in LATCHED_TOPICS:
            return latched_qos()
        profile = lockstep_qos(int(self.params["queue_depth"]))
        if best_effort:
            profile.reliability = ReliabilityPolicy.BEST_EFFORT
        if transient_local:
            profile.durability = DurabilityPolicy.TRANSIENT_LOCAL
        return profile

    def _subscribe(
        self, topic: str, msgtype: str, best_effort: bool, transient_local: bool = False
    ) -> None:
        try:
            message_class = import_message_type(msgtype)
        except ImportError as error:
            if msgtype not in self._unknown_types:
                self._unknown_types.add(msgtype)
                self.problems["unknown_type"] += 1
                self.get_logger().error(f"cannot record {topic}: {error}")
            return
        previous = self.recorded.get(topic)
        if previous is not None:
            self.destroy_subscription(previous.subscription)
        entry = RecordedTopic(topic, msgtype, None, best_effort)  # type: ignore[arg-type]
        if previous is not None:
            entry.channel_id, entry.received = previous.channel_id, previous.received
        entry.subscription = self.create_subscription(
            message_class,
            topic,
            self._make_callback(entry),
            self._qos(topic, best_effort, transient_local),
            raw=True,
        )
        self.recorded[topic] = entry

    def _make_callback(self, entry: RecordedTopic) -> Callable[[bytes], None]:
        def record(data: bytes) -> None:
            self._record(entry, data)

        def on_message(data: bytes) -> None:
            record(data)
            drain(entry.subscription, record, DRAIN_LIMIT)

        return on_message

    def discover(self) -> None:
        """Subscribe to newly published wanted topics; follow best-effort publishers.

        A topic is inspected (its publishers' types and QoS) when it is new or its publisher
        count has changed since the last inspection: building the endpoint infos is the costly
        part of a poll (at 5 Hz over a graph's 20 topics, 8 % of the recorder's CPU
        in a lockstep run). A publisher replaced by another between two polls (same count)
        goes unnoticed until the count next changes.
        """
        for topic, types in self.get_topic_names_and_types():
            if topic == STATUS_TOPIC or not types:
                continue
            if not wanted(topic, self.topic_list, self.prefix_list):
                continue
            count = self.count_publishers(topic)
            if topic in self.recorded and self._inspected_publishers.get(topic) == count:
                continue
            self._inspected_publishers[topic] = count
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            # The graph lists our own subscription's type too: follow the publishers' types.
            types = sorted({p.topic_type for p in publishers})
            best_effort = any(
                p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for p in publishers
            )
            transient_local = all(
                p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers
            )
            entry = self.recorded.get(topic)
            if entry is None:
                if len(types) > 1:
                    self.get_logger().warning(
                        f"{topic} has several types {types}; using {types[0]}"
                    )
                self._subscribe(topic, types[0], best_effort, transient_local)
            elif entry.msgtype not in types and entry.channel_id is None:
                self.get_logger().warning(
                    f"{topic} is published as {types[0]}, not {entry.msgtype}; following the "
                    "publisher"
                )
                self._subscribe(topic, types[0], best_effort, transient_local)
            elif best_effort and not entry.best_effort and topic not in LATCHED_TOPICS:
                self.get_logger().warning(
                    f"{topic}: a best-effort publisher appeared; resubscribing best effort"
                )
                self._subscribe(topic, entry.msgtype, True)

    # -- data ---------------------------------------------------------------------------------
    def _offered_qos(self, topic: str) -> list[dict]:
        profiles = []
        for publisher in self.get_publishers_info_by_topic(topic):
            q = publisher.qos_profile
            profiles.append(
                qos_dict(
                    reliability=_policy_name(q.reliability),
                    durability=_policy_name(q.durability),
                    history=_policy_name(q.history),
                    depth=int(q.depth),
                )
            )
        return profiles

    def _record(self, entry: RecordedTopic, data: bytes) -> None:
        if self.writer.closed:
            return
        if entry.channel_id is None:
            try:
                entry.channel_id = self.writer.add_topic(
                    entry.name, entry.msgtype, self._offered_qos(entry.name)
                )
            except UnknownMessageType as error:
                self.problems["unknown_type"] += 1
                self.get_logger().error(f"cannot record {entry.name}: {error}",
                                        throttle_duration_sec=5.0)
                return
        # Receive time: sim time when use_sim_time is set (like `ros2 bag record
        # --use-sim-time`), else the system clock. rclpy's EventsExecutor hands raw callbacks no
        # message info, so the publisher's source timestamp is not available: publish = log time.
        log_time = self.get_clock().now().nanoseconds if self._use_sim_time else time.time_ns()
        try:
            self.writer.write(entry.channel_id, log_time, data)
        except OSError as error:  # disk full, file gone: keep running, say so
            self.problems["write_error"] += 1
            self.get_logger().error(f"writing {entry.name} to {self.writer.mcap_path} failed: "
                                    f"{error}", throttle_duration_sec=5.0)
            return
        entry.received += 1
        if entry.name == RUN_INFO_TOPIC:
            self._store_run_info(data)

    def _store_run_info(self, data: bytes) -> None:
        try:
            text = self.writer.definitions.typestore.deserialize_cdr(
                data, "std_msgs/msg/String"
            ).data
        except Exception as error:  # noqa: BLE001 - malformed payload: report, keep recording
            self.problems["bad_run_info"] += 1
            self.get_logger().warning(f"run info payload not decodable: {error}",
                                      throttle_duration_sec=5.0)
            return
        self.writer.set_custom_data("stvtol/run_info", text)

    def publish_status(self) -> None:
        """DiagnosticArray on /stvtol/recorder/status: counts per topic and problem counters."""
        problems = sum(self.problems.values())
        status = DiagnosticStatus(
            level=DiagnosticStatus.WARN if problems else DiagnosticStatus.OK,
            name="stvtol recorder",
            hardware_id=str(self.writer.directory),
            message=f"{self.writer.message_count} messages on {len(self.counts())} topics"
            + (f", {problems} problem(s)" if problems else ""),
            values=[KeyValue(key=f"count {name}", value=str(count))
                    for name, count in sorted(self.counts().items())]
            + [KeyValue(key=key, value=str(value)) for key, value in self.problems.items()],
        )
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.status_publisher.publish(array)

    def counts(self) -> dict[str, int]:
        """Messages recorded per topic so far."""
        return {name: entry.received for name, entry in self.recorded.items() if entry.received}

    def close(self) -> Path:
        """Finish the bag (idempotent) and return its directory."""
        if not self.writer.closed:
            directory = self.writer.close()
            total = self.writer.message_count
            print(
                f"recorder: wrote {total} messages on {len(self.counts())} topics to {directory}",
                file=sys.stderr,
                flush=True,
            )
        return self.writer.directory


def main(argv: list[str] | None = None) -> int:
    """Console script ``recorder``; a signal-initiated stop is the normal end (exit 0)."""
    status = run_node(Recorder, argv, executor_kind="single")
    return EXIT_OK if status == EXIT_INTERRUPTED else status


if __name__ == "__main__":
    sys.exit(main())
