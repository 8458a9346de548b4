"""The UVS node's run status on ROS 2, and the services that stop and pause the run.

``~/status`` (``/uvs_servo/status``; std_msgs/String, latched) carries one JSON object per
change: ``phase`` (connecting, ready, exploring, servoing, then the step's phase: waypoint,
convergence, waiting, resumed; ended), ``step``, ``error`` (px), ``paused`` (asked) and
``held`` (the loop holds the arm), ``outcome`` and ``reason`` once the run ended.
``~/stop`` (std_srvs/Trigger) requests the run's stop; ``~/pause`` (std_srvs/SetBool) pauses
(true) or resumes (false) it. Both act only through the run's
:class:`~uvs.control.stop.RunSignal`, which the servo loop checks before every motion and within
velocity steps (while paused it stops and holds the arm): a service never commands the arm, and
the status observer never blocks the loop.
"""

from __future__ import annotations

import json
import threading
from typing import Any

from uvs.control.stop import RunSignal

STATUS_TOPIC, STOP_SERVICE, PAUSE_SERVICE = "~/status", "~/stop", "~/pause"


class RunStatus:
    """Publishes a run's status on ``node`` and serves its stop and pause (an observer of the
    servo loop: every hook only publishes)."""

    def __init__(self, node, stop: RunSignal) -> None:  # noqa: ANN001 (rclpy Node)
        from std_msgs.msg import String
        from std_srvs.srv import SetBool, Trigger

        from uvs.ros2.task import latched

        self.node, self.stop, self._String = node, stop, String
        self._lock = threading.Lock()  # one publication or the close at a time
        self._closed = False
        self.status: dict[str, Any] = {"phase": "connecting", "step": 0, "held": False}
        self._pub = node.create_publisher(String, STATUS_TOPIC, latched())
        self._services = [
            node.create_service(Trigger, STOP_SERVICE, self._on_stop),
            node.create_service(SetBool, PAUSE_SERVICE, self._on_pause),
        ]
        self.publish()

    @property
    def topic(self) -> str:
        return self._pub.topic_name

    def publish(self, **changes: Any) -> None:
        """Update the status with ``changes`` and publish it (dropped once closed)."""
        with self._lock:
            self.status.update(changes)
            if not self._closed:
                self._pub.publish(self._String(data=json.dumps(self.status)))

    def _on_stop(self, _request, response):  # noqa: ANN001, ANN202
        self.stop.request("the stop service")
        response.success, response.message = True, f"stopping: {self.stop.reason}"
        return response

    def _on_pause(self, request, response):  # noqa: ANN001, ANN202
        if not self.stop.pause(request.data):
            response.success, response.message = False, f"stopping: {self.stop.reason}"
            return response
        self.publish(paused=request.data)
        response.success = True
        response.message = "paused: the arm holds" if request.data else "resumed"
        return response

    # the servo loop's observer hooks

    def on_explore(self, record) -> None:  # noqa: ANN001 (ExploreRecord)
        self.publish(phase="exploring", motion=record.motion, motions=record.motions)

    def on_plan(self, _waypoints, _goal) -> None:  # noqa: ANN001
        self.publish(phase="servoing")

    def on_hold(self, held: bool) -> None:
        self.publish(held=held)

    def on_step(self, record) -> None:  # noqa: ANN001 (StepRecord)
        self.publish(phase=record.phase, step=record.step, error=_number(record.image_error))

    def on_end(self, result) -> None:  # noqa: ANN001 (ServoResult)
        self.publish(
            phase="ended",
            step=result.steps,
            error=_number(result.final_image_error),
            outcome=result.outcome.name.lower(),
            reason=result.reason,
        )

    def close(self) -> None:
        """Publish nothing more; remove the services and the publisher (before the node)."""
        with self._lock:
            self._closed = True
            for service in self._services:
                self.node.destroy_service(service)
            self.node.destroy_publisher(self._pub)


def _number(value: float | None) -> float | None:
    return None if value is None or value != value else round(float(value), 3)


def status_of(run: Any) -> RunStatus:
    """The :class:`RunStatus` among a ROS 2 run's observers (its node is the UVS node)."""
    return next(o for o in run.observers if isinstance(o, RunStatus))
