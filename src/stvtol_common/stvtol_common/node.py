"""The rclpy ``Node`` every stvtol node derives from: the same API, fewer wait-set entities,
and the end of a run as a value rather than an exception through the executor.

rclpy (Jazzy, 7.1.6) gives every publisher and subscription default QoS event handlers
(incompatible QoS, incompatible type) unless told otherwise. Each handler is a waitable that
the Python executors put into a freshly built wait set on every wait, so at 200 Hz lockstep, with
one wait per message in the tick chain (docs/design.md §4), they cost more than the messages: the
composed paper_fawg_hover graph ran at real-time factor 0.35 with them and 0.53 without
(SingleThreadedExecutor, 4 s, same machine, back to back).

:class:`StvtolNode` creates publishers and subscriptions without those default handlers when
the caller passes no ``event_callbacks`` of its own. A QoS mismatch is not lost: the graph
runner's start gate checks every publisher/subscription pair with
``rclpy.qos.qos_check_compatible`` before tick 0 and refuses to start, naming topic and nodes;
outside the runner, a lockstep input that never arrives ends in the consumer's input timeout,
which names the topic.

Every subscription and timer callback is wrapped so that a :class:`~stvtol_common.entry.
RunFinished` raised inside it is stored in :attr:`StvtolNode.run_finished` instead of
propagating into the executor: rclpy's EventsExecutor logs any callback exception at FATAL
with a traceback before re-raising it, which made every normal end of a run look like a crash.
The spin loops (:func:`stvtol_common.entry.run_node`, the composed graph) check the attribute.

A publisher's first sample waits until the DDS writer has matched every subscription the ROS
graph shows on its topic (≤ 1 s), and at least the number of readers the graph runner expects
there (read-only parameter ``expected_readers``, ``topic:count`` entries; ≤ 10 s) — see
:meth:`StvtolNode._match_before_first_publish`.

Subscriptions to the per-tick message types (:data:`stvtol_common.wire.DECODED_TYPES`) take the
sample's CDR bytes and decode them with rosbags, a several times cheaper path than rclpy's
message conversion (:mod:`stvtol_common.wire`); a payload that does not decode is dropped,
counted in :attr:`StvtolNode.undecodable_messages` and logged with its topic. Publishers take
rosbags message objects (the :mod:`stvtol_common.wire` builders) as well as rclpy messages, and
publish the former's CDR as a serialized message.

Nodes built with one :class:`~stvtol_common.intra_process.IntraProcess` (``intra_process=``;
the flight stack, :mod:`stvtol_bringup.flight_stack`) hand the topics published among them to
each other inside the process and subscribe over DDS only to the others, once per topic; their
subscriptions are made when the group is connected, after every node exists.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Iterable
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.task import Future

from stvtol_common.compiled import warm
from stvtol_common.entry import RunFinished
from stvtol_common.intra_process import IntraProcess
from stvtol_common.wire import (
    DECODED_TYPES,
    UndecodableMessageError,
    decoder,
    encode,
    is_wire_message,
    type_name,
)

#: Longest wait [s] of a publisher's first sample for its writer to match the graph's readers
#: (a reader whose QoS can never match would otherwise hold it forever).
FIRST_PUBLISH_MATCH_TIMEOUT_S = 1.0
#: Longest wait [s] of a first sample for the readers named in ``expected_readers``: under load
#: a node's own view of the graph can lag the runner's by seconds (seen with two graphs
#: starting at once), so the graph count alone can be short of a reader that exists.
EXPECTED_READERS_TIMEOUT_S = 10.0


class StvtolNode(Node):
    """``rclpy.node.Node`` without the default per-endpoint QoS event handlers; a callback's
    :class:`RunFinished` ends up in :attr:`run_finished` (the first one wins)."""

    #: The compiled-kernel modules the node's callbacks call (``stvtol_common.compiled``):
    #: loaded from their cache when the node is built, so no tick pays the ~0.1 s per kernel
    #: of a first call.
    kernel_modules: tuple[str, ...] = ()

    def __init__(self, *args: Any, intra_process: IntraProcess | None = None,
                 **kwargs: Any) -> None:
        warm(self.kernel_modules)
        #: The hand-over shared with the other nodes of this process, if any
        #: (:mod:`stvtol_common.intra_process`); None: every topic over DDS.
        self.intra_process = intra_process
        #: Received samples dropped because their payload did not decode, per topic.
        self.undecodable_messages: dict[str, int] = {}
        #: Done, with the RunFinished, once a callback has ended the run (the first one wins):
        #: what :func:`stvtol_common.entry.run_node` spins until.
        self.finished_future = Future()
        super().__init__(*args, **kwargs)
        self.declare_parameter("expected_readers", Parameter.Type.STRING_ARRAY,
                               ParameterDescriptor(
                                   description="Readers a topic must have matched before this "
                                   "node's first sample on it, as 'topic:count' (set by the "
                                   "graph runner; empty: the graph's own count).",
                                   read_only=True))

    def undecodable_status(self) -> dict[str, str]:
        """Diagnostics entries for the dropped undecodable samples: ``undecodable <topic>`` →
        count, for the topics that had any (what each node adds to its status array)."""
        return {f"undecodable {topic}": str(count)
                for topic, count in sorted(self.undecodable_messages.items())}

    @property
    def run_finished(self) -> RunFinished | None:
        """How the node's run ended, once a callback has raised RunFinished; None while
        running."""
        return self.finished_future.result() if self.finished_future.done() else None

    def _catching_run_finished(self, callback: Callable[..., Any]) -> Callable[..., Any]:
        # functools.wraps keeps the signature rclpy inspects (message / message + info).
        @functools.wraps(callback)
        def wrapped(*args: Any) -> Any:
            try:
                return callback(*args)
            except RunFinished as finished:
                if not self.finished_future.done():
                    self.finished_future.set_result(finished)
                return None

        return wrapped

    def _entry(self, callback: Callable[..., Any]) -> Callable[..., Any]:
        """A callback the executor calls: with an intra-process group, what it publishes is
        handed over after it returns (:meth:`IntraProcess.entry`)."""
        return callback if self.intra_process is None else self.intra_process.entry(callback)

    def create_publisher(self, *args: Any, event_callbacks: Any = None, **kwargs: Any) -> Any:
        """As :meth:`rclpy.node.Node.create_publisher`; no default event handlers."""
        if event_callbacks is None:
            event_callbacks = PublisherEventCallbacks(use_default_callbacks=False)
        publisher = super().create_publisher(*args, event_callbacks=event_callbacks, **kwargs)
        self._encoding(publisher)
        self._match_before_first_publish(publisher)
        return publisher

    def _encoding(self, publisher: Any) -> None:
        """Let ``publisher.publish`` take rosbags message objects too (:mod:`stvtol_common.
        wire` builders): their CDR goes out as a serialized message. rclpy messages and bytes
        are published as before. With an intra-process group, the sample's CDR is also handed
        to the process's own subscribers of the topic, and its DDS write goes out when the
        group says (:meth:`IntraProcess.write`: inside a callback, prompt topics at once)."""
        publish = publisher.publish
        intra = self.intra_process
        if intra is None:
            def publish_any(message: Any) -> None:
                publish(encode(message) if is_wire_message(message) else message)
        else:
            topic = publisher.topic_name
            intra.add_publisher(topic)

            def publish_any(message: Any) -> None:
                data = encode(message) if is_wire_message(message) else message
                intra.write(topic, lambda: publish(data))
                if intra.wants(topic):
                    intra.publish(topic, data if isinstance(data, bytes)
                                  else serialize_message(data))

        publisher.publish = publish_any

    def _match_before_first_publish(self, publisher: Any) -> None:
        """Hold the publisher's first sample until its DDS writer has matched every reader the
        graph shows on the topic (at most FIRST_PUBLISH_MATCH_TIMEOUT_S) and at least the
        ``expected_readers`` count of the topic (at most EXPECTED_READERS_TIMEOUT_S).

        Discovery is not symmetric: the ROS graph (what the runner's start gate sees) can list
        a subscription before this writer has matched it, and this node's own graph view can
        lag the runner's; a volatile sample published in that window never reaches the reader
        — in lockstep the tick that sample belonged to then stalls the whole run (seen at tick
        0 with two graphs starting at once). Only the first publish waits; later ones go
        straight through.
        """
        publish = publisher.publish

        def first_publish(message: Any) -> None:
            publisher.publish = publish  # from now on the plain bound method
            topic = publisher.topic_name
            expected = self.expected_readers().get(topic, 0)
            started = time.monotonic()
            while (waited := time.monotonic() - started) < EXPECTED_READERS_TIMEOUT_S:
                matched = publisher.get_subscription_count()
                if matched >= expected and (matched >= self.count_subscribers(topic)
                                            or waited >= FIRST_PUBLISH_MATCH_TIMEOUT_S):
                    break
                time.sleep(0.002)
            publish(message)

        publisher.publish = first_publish

    def expected_readers(self) -> dict[str, int]:
        """``expected_readers`` as {topic: count} (empty when not set)."""
        # Not declared yet while Node.__init__ publishes its first parameter event.
        parameter = self.get_parameter_or("expected_readers", None)
        entries = (parameter.value if parameter is not None else None) or []
        counts = {}
        for entry in entries:
            topic, _, count = entry.rpartition(":")
            counts[topic] = int(count)
        return counts

    def create_subscription(self, *args: Any, event_callbacks: Any = None,
                            decode: Callable[[bytes], Any] | None = None,
                            **kwargs: Any) -> Any:
        """As :meth:`rclpy.node.Node.create_subscription`; no default event handlers.

        ``decode``: the node's own decoder of the raw sample (e.g. :func:`stvtol_common.wire.
        odometry_fields`) instead of the rosbags message object; a sample it refuses with
        :class:`~stvtol_common.wire.UndecodableMessageError` is dropped and counted alike."""
        if event_callbacks is None:
            event_callbacks = SubscriptionEventCallbacks(use_default_callbacks=False)
        msg_type, topic, callback, *rest = args
        name = type_name(msg_type)
        if decode is not None or (name in DECODED_TYPES and not kwargs.get("raw", False)):
            callback = self._decoding(topic, name, callback, decode)
            kwargs["raw"] = True
        callback = self._catching_run_finished(callback)
        if self.intra_process is None:
            return self.create_dds_subscription(msg_type, topic, self._entry(callback), *rest,
                                                event_callbacks=event_callbacks, **kwargs)
        # Kept for IntraProcess.connect(), as a callback of the sample's CDR bytes.
        if not kwargs.get("raw", False):
            typed = callback

            def callback(data: bytes) -> Any:
                return typed(deserialize_message(data, msg_type))
        if len(rest) > 1:
            raise TypeError("create_subscription in an intra-process group: pass only the QoS "
                            "positionally")
        qos = rest[0] if rest else kwargs.pop("qos_profile")
        kwargs.update(event_callbacks=event_callbacks, raw=True)
        return self.intra_process.add_subscription(self, msg_type, self.resolve_topic_name(topic),
                                                   callback, qos, kwargs)

    def create_dds_subscription(self, *args: Any, **kwargs: Any) -> Any:
        """rclpy's own ``create_subscription`` (the callback as given)."""
        return super().create_subscription(*args, **kwargs)

    def _decoding(self, topic: str, name: str, callback: Callable[[Any], Any],
                  decode: Callable[[bytes], Any] | None = None) -> Callable[[bytes], Any]:
        """``callback`` fed from raw samples decoded by ``decode`` (default: rosbags, see the
        module docstring)."""
        decode = decode or decoder(name)

        def on_sample(data: bytes) -> Any:
            try:
                message = decode(data)
            except UndecodableMessageError as error:
                count = self.undecodable_messages.get(topic, 0) + 1
                self.undecodable_messages[topic] = count
                self.get_logger().error(f"{topic}: dropped a sample that does not decode "
                                        f"({error}) [undecodable={count}]",
                                        throttle_duration_sec=5.0)
                return None
            return callback(message)

        return on_sample

    def create_timer(self, timer_period_sec: float, callback: Callable[..., Any],
                     *args: Any, **kwargs: Any) -> Any:
        """As :meth:`rclpy.node.Node.create_timer`; RunFinished is caught (see above)."""
        return super().create_timer(timer_period_sec,
                                    self._entry(self._catching_run_finished(callback)),
                                    *args, **kwargs)


def first_run_finished(nodes: Iterable[object]) -> RunFinished | None:
    """The first ``run_finished`` recorded by any of ``nodes`` (plain rclpy nodes have none)."""
    return next((finished for node in nodes
                 if (finished := getattr(node, "run_finished", None)) is not None), None)
