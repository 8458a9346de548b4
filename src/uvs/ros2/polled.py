"""Subscriptions whose newest message is taken when it is needed.

For a topic where only the newest message matters (joint states, camera_info): the
subscription keeps the newest (KEEP_LAST, depth 1), its callback stores it serialized with its
arrival under a lock, and :meth:`Polled.take` deserializes the newest on demand (a 500 Hz
driver's messages are mostly never read). Only public rclpy: a ``raw`` subscription, a
two-argument callback (rclpy then passes the ``MessageInfo``, whose ``received_timestamp`` is
the middleware's reception, so the arrival does not include the executor's delay) and
``rclpy.serialization``. The executor's wake per message costs this process CPU
(``bench/ros2_polled.py``).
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

    def __init__(self, node, kind: type, topic: str) -> None:  # noqa: ANN001 (rclpy Node)
        self.node, self.kind, self.topic = node, kind, topic
        self._lock = threading.Lock()
        self._newest: tuple[bytes, float] | None = None
        self.subscription = node.create_subscription(
            kind, topic, self._arrived, newest_only(), raw=True
        )

    def _arrived(self, data: bytes, info) -> None:  # noqa: ANN001 (rclpy MessageInfo)
        """Keep ``data`` with its arrival: the middleware's reception stamp (system clock) moved
        to the monotonic clock; without one (a middleware that does not fill it in), now."""
        now = time.monotonic()
        received = info.get("received_timestamp", 0) * 1e-9
        arrived = now if received <= 0 else min(now, now - (time.time() - received))
        with self._lock:
            self._newest = (data, arrived)

    def take(self) -> tuple[object, float] | None:
        """The newest message not taken yet and when it arrived (``time.monotonic()``), or None."""
        from rclpy.serialization import deserialize_message

        with self._lock:
            taken, self._newest = self._newest, None
        if taken is None:
            return None
        return deserialize_message(taken[0], self.kind), taken[1]

    def close(self) -> None:
        self.node.destroy_subscription(self.subscription)
