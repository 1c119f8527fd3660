"""The rclpy ``Node`` every stvtol node derives from: the same API, fewer wait-set entities.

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
"""

from __future__ import annotations

from typing import Any

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node


class StvtolNode(Node):
    """``rclpy.node.Node`` without the default per-endpoint QoS event handlers."""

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
        return super().create_subscription(*args, event_callbacks=event_callbacks, **kwargs)
