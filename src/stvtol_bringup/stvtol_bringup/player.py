"""``player`` node: republish a bag's topics, raw, with their original timing (docs/design.md §9).

Each selected topic gets a publisher of its recorded type (remapped name if asked, QoS like the
recording: reliable unless recorded best effort, transient local when it was latched) and its
messages go out as the recorded CDR bytes at ``wall_start + (t_log − t_begin)/rate``. Options:
start offset, loop, and ``/clock`` at ``clock_rate_hz`` carrying the bag time (the recorded
``/clock`` topic is then not replayed, as it would fight the generated one).

Typical use: replay ``/stvtol/odom``, ``/stvtol/imu`` and ``/stvtol/actuators/command`` of a
recorded flight into a different observer (remap its outputs or the inputs) and record its
estimates.
"""

from __future__ import annotations

import sys
import time
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg

from stvtol_bringup.contract import parse_remappings
from stvtol_bringup.playback import (
    BagOpenError,
    BagSource,
    PlaybackItem,
    bag_time_at,
    due_offset_ns,
)
from stvtol_bringup.ros_types import import_message_type
from stvtol_common.entry import RunFinished, run_node
from stvtol_common.node import StvtolNode
from stvtol_common.params import ParameterError, ParamSpec, attach_validator, declare
from stvtol_common.qos import LOCKSTEP_DEPTH, lockstep_qos
from stvtol_common.timing import nanoseconds_to_stamp

SPECS = (
    ParamSpec("bag", "", "Bag directory to play (required).", read_only=True),
    ParamSpec("rate", 1.0, "Playback speed factor (2 = twice as fast).", minimum=0.01,
              maximum=1000.0, read_only=True),
    ParamSpec("start_offset_s", 0.0, "Skip this much of the bag's beginning [s, bag time].",
              minimum=0.0, read_only=True),
    ParamSpec("topics", ["/"], "Topics to play: names or name prefixes ('/' = all).",
              read_only=True),
    ParamSpec("remappings", [""], "Output renames '/from:=/to' (empty entries ignored).",
              read_only=True),
    ParamSpec("loop", False, "Start over at the end.", read_only=True),
    ParamSpec("publish_clock", False, "Publish /clock with the bag time (and skip the recorded "
              "/clock).", read_only=True),
    ParamSpec("clock_rate_hz", 100.0, "Rate of the generated /clock [Hz].", minimum=1.0,
              maximum=10000.0, read_only=True),
    ParamSpec("start_delay_s", 0.5, "Wall delay before the first message, for discovery [s].",
              minimum=0.0, maximum=60.0, read_only=True),
    ParamSpec("wait_for_subscribers", 0, "Before starting, wait until every output topic has "
              "at least this many subscribers.", minimum=0, maximum=100, read_only=True),
    ParamSpec("queue_depth", LOCKSTEP_DEPTH, "Publisher keep-last depth [messages].",
              minimum=1, maximum=1_000_000, read_only=True),
    ParamSpec("poll_period_s", 0.001, "Scheduler timer period [s, wall]; bounds the timing "
              "jitter.", minimum=0.0002, maximum=0.1, read_only=True),
    ParamSpec("exit_on_end", True, "End the process when playback is over (no loop).",
              read_only=True),
)


class Player(StvtolNode):
    """Bag player; ``done`` becomes True after the last message when not looping."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("player", **kwargs)
        self.params = declare(self, SPECS)
        attach_validator(self, SPECS)
        if not self.params["bag"].strip():
            raise ParameterError(
                "player: invalid parameter 'bag' = '': a bag directory is required"
            )
        try:
            remappings = parse_remappings(r for r in self.params["remappings"] if r.strip())
        except ValueError as error:
            raise ParameterError(f"player: invalid parameter 'remappings': {error}") from None
        selection = [t for t in self.params["topics"] if t.strip()] or ["/"]
        exclude = ["/clock"] if self.params["publish_clock"] else []
        try:
            self.source = BagSource(self.params["bag"], selection, remappings, exclude)
        except BagOpenError as error:
            raise ParameterError(f"player: invalid parameter 'bag': {error}") from None
        self.rate = float(self.params["rate"])
        self.begin_ns = self.source.begin_ns(self.params["start_offset_s"])
        self.publishers_by_topic: dict[str, Publisher] = {}
        for played in self.source.topics.values():
            try:
                message_class = import_message_type(played.msgtype)
            except ImportError as error:
                raise ParameterError(f"player: cannot play {played.source}: {error}") from None
            qos = lockstep_qos(int(self.params["queue_depth"]))
            if not played.reliable:
                qos.reliability = ReliabilityPolicy.BEST_EFFORT
            if played.transient_local:
                qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
            self.publishers_by_topic[played.target] = self.create_publisher(
                message_class, played.target, qos
            )
        self.clock_publisher = (
            self.create_publisher(ClockMsg, "/clock", lockstep_qos(10))
            if self.params["publish_clock"] else None
        )
        self.published = 0
        self.loops = 0
        self.done = False
        self._pending: PlaybackItem | None = None
        self._items = self.source.items(self.params["start_offset_s"])
        self._wall_start_ns: int | None = None
        self._created_ns = time.monotonic_ns()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(self.params["poll_period_s"], self._on_timer, clock=steady)
        if self.clock_publisher is not None:
            self._clock_timer = self.create_timer(
                1.0 / self.params["clock_rate_hz"], self._publish_clock, clock=steady
            )
        self.get_logger().info(
            f"playing {len(self.publishers_by_topic)} topics of {self.source.path} at "
            f"rate {self.rate}"
        )

    def _ready(self) -> bool:
        now = time.monotonic_ns()
        if now - self._created_ns < self.params["start_delay_s"] * 1e9:
            return False
        needed = self.params["wait_for_subscribers"]
        return all(p.get_subscription_count() >= needed for p in self.publishers_by_topic.values())

    def _publish_clock(self) -> None:
        if self._wall_start_ns is None or self.done or self.clock_publisher is None:
            return
        elapsed = time.monotonic_ns() - self._wall_start_ns
        bag_time = min(bag_time_at(elapsed, self.begin_ns, self.rate), self.source.last_ns)
        self.clock_publisher.publish(ClockMsg(clock=nanoseconds_to_stamp(bag_time)))

    def _next(self) -> PlaybackItem | None:
        if self._pending is None:
            self._pending = next(self._items, None)
        return self._pending

    def _on_timer(self) -> None:
        if self.done:
            return
        if self._wall_start_ns is None:
            if not self._ready():
                return
            self._wall_start_ns = time.monotonic_ns()
        try:
            while True:
                item = self._next()
                if item is None:
                    self._at_end()
                    return
                offset = due_offset_ns(item.bag_time_ns, self.begin_ns, self.rate)
                due = self._wall_start_ns + offset
                if time.monotonic_ns() < due:
                    return
                self.publishers_by_topic[item.topic].publish(item.data)
                self.published += 1
                self._pending = None
        except BagOpenError as error:
            self.done = True
            raise RunFinished(str(error), status=1) from None

    def _at_end(self) -> None:
        if self.params["loop"]:
            self.loops += 1
            self._items = self.source.items(self.params["start_offset_s"])
            self._wall_start_ns = time.monotonic_ns()
            return
        self.done = True
        self.get_logger().info(f"playback finished: {self.published} messages")
        if self.params["exit_on_end"]:
            for publisher in self.publishers_by_topic.values():
                publisher.wait_for_all_acked(Duration(seconds=2.0))
            raise RunFinished(f"player: published {self.published} messages")

    def close(self) -> None:
        """Release the bag."""
        self.source.close()


def main(argv: list[str] | None = None) -> int:
    """Console script ``player``."""
    return run_node(Player, argv, executor_kind="single")


if __name__ == "__main__":
    sys.exit(main())
