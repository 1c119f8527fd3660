"""Topics between the nodes of one process, handed over inside it (docs/design.md §4).

rclpy (Jazzy) has no intra-process transport: a sample from one node to another node of the same
process still goes through DDS and costs the subscriber one executor wake-up and take —
≈ 0.2–0.3 ms of CPU per delivery on the 2-core VM (docs/performance.md, item 7), several times
a node's own Python per tick. Nodes built with one :class:`IntraProcess` (the ``intra_process``
argument of :class:`stvtol_common.node.StvtolNode`) instead:

* **publish** as before — every sample still goes out over DDS, to the recorder, the plant and
  any other process — and hand the same CDR bytes to this process's subscriptions of the topic;
* **subscribe over DDS only to topics no node of the process publishes**, once per topic
  however many of the nodes take it (one DDS subscription with the first subscriber's QoS,
  fanned out here; a subscriber whose reliability or durability differs gets its own).

What a subscriber sees is unchanged: the same bytes through the same decoding, undecodable
counting and callbacks, in publication order, none lost (like a reliable keep-all stream).
Hand-over runs to completion: a sample published inside a callback (of a subscription or a
timer) is delivered after that callback has returned, from a FIFO queue — no callback of a node
ever runs inside another callback of the same process, as with an executor.

**Prompt topics first.** Inside a callback, only the DDS writes of :attr:`IntraProcess.
prompt_topics` — the process's outputs the rest of the graph waits for within the tick (the
flight stack's actuator command) — go out at once; the other topics' writes (the flight
stack's odometry, observer state, disturbance, reference, statuses: read outside only by
observers of the run — the recorder, a probe, a live view) are issued, in publication order,
once the hand-over has run to completion. Every sample is still written, and each topic's
samples in order; only the order *across* topics on the wire changes (each ≈ 30–40 µs of DDS
write kept off the path from the mocap pose to the command, docs/performance.md).

Subscriptions are made by :meth:`connect`, once every node of the process exists (a topic is
local when any of them publishes it, whatever the order they were built in). The group is not
thread-safe: its nodes are spun by one single-threaded executor (rclpy's SingleThreadedExecutor
or EventsExecutor, which run subscription and timer callbacks alike on the spinning thread).
"""

from __future__ import annotations

import copy
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

Callback = Callable[[bytes], Any]


@dataclass
class LocalSubscription:
    """What ``create_subscription`` returns for a subscription :class:`IntraProcess` serves."""

    topic_name: str
    node_name: str
    #: True once :meth:`IntraProcess.connect` made it a DDS subscription (or the fan-out of
    #: one); False while it is fed only by this process's publishers.
    over_dds: bool = False


@dataclass
class _Pending:
    node: Any  # the StvtolNode that asked
    msg_type: Any
    topic: str
    callback: Callback  # takes the sample's CDR bytes
    qos: Any
    kwargs: dict[str, Any]
    handle: LocalSubscription


@dataclass
class IntraProcess:
    """The hand-over between the nodes of one process (see the module docstring)."""

    #: Topics some node of the process publishes (resolved names).
    published: set[str] = field(default_factory=set)
    #: Local subscribers' byte callbacks per topic (filled by :meth:`connect`).
    local: dict[str, list[Callback]] = field(default_factory=dict)
    #: DDS subscriptions made by :meth:`connect`: (topic, node name) of each.
    dds: list[tuple[str, str]] = field(default_factory=list)
    #: Topics whose DDS writes go out as soon as they are published, even inside a callback;
    #: the others' wait until the hand-over is complete (see the module docstring).
    prompt_topics: frozenset[str] = frozenset()
    _pending: list[_Pending] = field(default_factory=list)
    _queue: deque = field(default_factory=deque)
    _writes: deque = field(default_factory=deque)
    _depth: int = 0
    connected: bool = False

    # -- building ------------------------------------------------------------------------
    def add_publisher(self, topic: str) -> None:
        """Note that a node of the process publishes ``topic``."""
        self.published.add(topic)

    def add_subscription(self, node: Any, msg_type: Any, topic: str, callback: Callback,
                         qos: Any, kwargs: dict[str, Any]) -> LocalSubscription:
        """Keep a subscription of ``node`` for :meth:`connect`; ``callback`` takes CDR bytes
        (``kwargs`` are the rest of ``create_subscription``'s, ``raw=True`` among them)."""
        if self.connected:
            raise RuntimeError(f"{topic}: subscriptions of an intra-process group must be made "
                               "before IntraProcess.connect()")
        handle = LocalSubscription(topic, node.get_name())
        self._pending.append(_Pending(node, msg_type, topic, callback, qos, kwargs, handle))
        return handle

    def connect(self) -> None:
        """Route every kept subscription: local topics here, the others over DDS (one
        subscription per topic and QoS, fanned out to its subscribers)."""
        groups: dict[tuple[str, Any, Any], list[_Pending]] = {}
        for pending in self._pending:
            if pending.topic in self.published:
                self.local.setdefault(pending.topic, []).append(pending.callback)
                continue
            key = (pending.topic, pending.qos.reliability, pending.qos.durability)
            groups.setdefault(key, []).append(pending)
        for members in groups.values():
            owner = members[0]
            callbacks = [m.callback for m in members]
            fan_out = callbacks[0] if len(callbacks) == 1 else _fan_out(callbacks)
            qos = copy.copy(owner.qos)
            qos.depth = max(m.qos.depth for m in members)
            owner.node.create_dds_subscription(owner.msg_type, owner.topic, self.entry(fan_out),
                                               qos, **owner.kwargs)
            self.dds.append((owner.topic, owner.node.get_name()))
            for member in members:
                member.handle.over_dds = True
        self._pending.clear()
        self.connected = True

    # -- running -------------------------------------------------------------------------
    def wants(self, topic: str) -> bool:
        """True when a node of the process subscribes to ``topic`` (hand its samples over)."""
        return topic in self.local

    def write(self, topic: str, write: Callable[[], Any]) -> None:
        """Issue the DDS write ``write`` of a sample on ``topic``: now when outside any callback
        or ``topic`` is prompt, else once the running hand-over is complete."""
        if self._depth == 0 or topic in self.prompt_topics:
            write()
        else:
            self._writes.append(write)

    def publish(self, topic: str, data: bytes) -> None:
        """Hand a published sample's CDR to the process's subscribers of ``topic``: now when
        published outside any callback, else once the running callback has returned."""
        callbacks = self.local.get(topic)
        if not callbacks:
            return
        self._queue.append((callbacks, data))
        if self._depth == 0:
            self._drain()

    def entry(self, callback: Callable[..., Any]) -> Callable[..., Any]:
        """``callback`` (a DDS subscription's or a timer's) with the samples it publishes
        delivered after it returns."""

        def entered(*args: Any) -> Any:
            self._depth += 1
            try:
                return callback(*args)
            finally:
                self._depth -= 1
                if self._depth == 0:
                    if self._queue:
                        self._drain()
                    while self._writes:
                        self._writes.popleft()()

        entered.__wrapped__ = callback  # rclpy inspects the signature (message / + info)
        return entered

    def _drain(self) -> None:
        self._depth += 1
        try:
            while self._queue:
                callbacks, data = self._queue.popleft()
                for callback in callbacks:
                    callback(data)
        finally:
            self._depth -= 1


def _fan_out(callbacks: list[Callback]) -> Callback:
    def every(data: bytes) -> None:
        for callback in callbacks:
            callback(data)

    return every
