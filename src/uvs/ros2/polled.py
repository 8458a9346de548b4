"""Subscriptions whose newest message is taken when it is needed, never by an executor.

For a topic where only the newest message matters (joint states, camera_info): the middleware
keeps the newest (KEEP_LAST, depth 1) and :meth:`Polled.take` takes it on demand, so a message
nobody reads costs this process no Python (rclpy's executor spends ~0.3-0.5 ms of Python under the
GIL per message it hands to a callback: at 100 Hz of joint states, time the servo thread waits
for). The subscription is in a callback group no executor runs.
"""

from __future__ import annotations

import time


def never_run():  # noqa: ANN201 (rclpy CallbackGroup)
    """A callback group no executor runs (its subscriptions are not even waited on)."""
    from rclpy.callback_groups import CallbackGroup

    class Never(CallbackGroup):
        def can_execute(self, entity) -> bool:  # noqa: ANN001
            return False

        def beginning_execution(self, entity) -> bool:  # noqa: ANN001
            return False

        def ending_execution(self, entity) -> None:  # noqa: ANN001
            pass

    return Never()


def _unused(_msg) -> None:  # noqa: ANN001
    raise AssertionError("a polled subscription's callback never runs")


class Polled:
    """The newest ``kind`` message on ``topic`` (reliable, volatile, depth 1) whenever
    :meth:`take` is called."""

    def __init__(self, node, kind: type, topic: str):  # noqa: ANN001 (rclpy Node)
        self.node, self.topic = node, topic
        self.subscription = node.create_subscription(
            kind, topic, _unused, 1, callback_group=never_run()
        )

    def take(self) -> tuple[object, float] | None:
        """The newest message not taken yet and when it arrived (``time.monotonic()``), or None.

        The arrival is the middleware's reception stamp (system clock), moved to the monotonic
        clock; without one (a middleware that does not fill it in), the time of the take.
        """
        sub = self.subscription
        with sub.handle:
            taken = sub.handle.take_message(sub.msg_type, sub.raw)
        if taken is None:
            return None
        msg, info = taken
        now = time.monotonic()
        received = info.get("received_timestamp", 0) * 1e-9
        if received <= 0:
            return msg, now
        return msg, min(now, now - (time.time() - received))

    def close(self) -> None:
        self.node.destroy_subscription(self.subscription)
