"""Subscriptions whose newest message is taken when it is needed.

For a topic where only the newest message matters (joint states, camera_info): the
subscription keeps the newest (KEEP_LAST, depth 1), its callback stores it with its arrival under
a lock, and :meth:`Polled.take` takes it. Only public rclpy: the callback takes the message's
``MessageInfo`` (rclpy passes it to a two-argument callback), whose ``received_timestamp`` is the
middleware's reception, so the arrival does not include the executor's delay.
"""

from __future__ import annotations

import threading
import time


def newest_only():  # noqa: ANN201 (rclpy QoSProfile)
    """Reliable, volatile, KEEP_LAST depth 1."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


class Polled:
    """The newest ``kind`` message on ``topic`` whenever :meth:`take` is called (``node`` must
    be spinning)."""

    def __init__(self, node, kind: type, topic: str):  # noqa: ANN001 (rclpy Node)
        self.node, self.topic = node, topic
        self._lock = threading.Lock()
        self._newest: tuple[object, float] | None = None
        self.subscription = node.create_subscription(kind, topic, self._arrived, newest_only())

    def _arrived(self, msg, info) -> None:  # noqa: ANN001 (message, rclpy MessageInfo)
        """Keep ``msg`` with its arrival: the middleware's reception stamp (system clock) moved
        to the monotonic clock; without one (a middleware that does not fill it in), now."""
        now = time.monotonic()
        received = info.get("received_timestamp", 0) * 1e-9
        arrived = now if received <= 0 else min(now, now - (time.time() - received))
        with self._lock:
            self._newest = (msg, arrived)

    def take(self) -> tuple[object, float] | None:
        """The newest message not taken yet and when it arrived (``time.monotonic()``), or None."""
        with self._lock:
            taken, self._newest = self._newest, None
        return taken

    def close(self) -> None:
        self.node.destroy_subscription(self.subscription)
