"""Take what is queued on a raw subscription in one callback (recorder, live view).

Under a burst the executor's per-callback cost (its wait-set rebuild) dominates; taking the
queued samples straight from the subscription handle, the way the executor itself does, lifts
the sustained rate well above 10 000 msg/s. Bounded, so other topics and timers still get
their turn.
"""

from __future__ import annotations

from collections.abc import Callable

from rclpy.exceptions import InvalidHandle
from rclpy.subscription import Subscription


def drain(subscription: Subscription, handle: Callable[[bytes], None], limit: int) -> None:
    """Hand up to ``limit`` queued raw samples of ``subscription`` to ``handle``; stops when the
    queue is empty or the subscription has been destroyed."""
    try:
        with subscription.handle:
            for _ in range(limit):
                taken = subscription.handle.take_message(subscription.msg_type, True)
                if taken is None:
                    return
                handle(taken[0])
    except InvalidHandle:
        return
