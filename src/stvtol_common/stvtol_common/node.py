"""The rclpy ``Node`` every stvtol node derives from: the same API, fewer wait-set entities,
and the end of a run as a value rather than an exception through the executor.

rclpy (Jazzy, 7.1.6) gives every publisher and subscription default QoS event handlers
(incompatible QoS, incompatible type) unless told otherwise. Each handler is a waitable that
the Python executors put into a freshly built wait set on every wait, so at 200 Hz lockstep, with
one wait per message in the tick chain (DESIGN.md §4), they cost more than the messages: the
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
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node

from stvtol_common.entry import RunFinished


class StvtolNode(Node):
    """``rclpy.node.Node`` without the default per-endpoint QoS event handlers; a callback's
    :class:`RunFinished` ends up in :attr:`run_finished` (the first one wins)."""

    #: How the node's run ended, once a callback has raised RunFinished; None while running.
    run_finished: RunFinished | None = None

    def _catching_run_finished(self, callback: Callable[..., Any]) -> Callable[..., Any]:
        # functools.wraps keeps the signature rclpy inspects (message / message + info).
        @functools.wraps(callback)
        def wrapped(*args: Any) -> Any:
            try:
                return callback(*args)
            except RunFinished as finished:
                if self.run_finished is None:
                    self.run_finished = finished
                return None

        return wrapped

    def create_publisher(self, *args: Any, event_callbacks: Any = None, **kwargs: Any) -> Any:
        """As :meth:`rclpy.node.Node.create_publisher`; no default event handlers."""
        if event_callbacks is None:
            event_callbacks = PublisherEventCallbacks(use_default_callbacks=False)
        return super().create_publisher(*args, event_callbacks=event_callbacks, **kwargs)

    def create_subscription(self, *args: Any, event_callbacks: Any = None,
                            **kwargs: Any) -> Any:
        """As :meth:`rclpy.node.Node.create_subscription`; no default event handlers."""
        if event_callbacks is None:
            event_callbacks = SubscriptionEventCallbacks(use_default_callbacks=False)
        msg_type, topic, callback, *rest = args
        return super().create_subscription(msg_type, topic,
                                           self._catching_run_finished(callback), *rest,
                                           event_callbacks=event_callbacks, **kwargs)

    def create_timer(self, timer_period_sec: float, callback: Callable[..., Any],
                     *args: Any, **kwargs: Any) -> Any:
        """As :meth:`rclpy.node.Node.create_timer`; RunFinished is caught (see above)."""
        return super().create_timer(timer_period_sec, self._catching_run_finished(callback),
                                    *args, **kwargs)
