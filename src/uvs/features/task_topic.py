"""The task topic both ROS sides read the same way: a region in the image and a goal feature
vector, as JSON in a ``std_msgs/String`` (readable with ``rostopic echo`` / ``ros2 topic echo``).

A simulated system latches the pick a user would make on :data:`TASK_TOPIC`, so a UVS node can
run headless; on a real robot the task comes from the command line or the GUI.
"""

from __future__ import annotations

import queue
from typing import Protocol

from uvs.errors import NoTask
from uvs.features.task import Task

TASK_TOPIC = "/uvs_sim/task"
MAX_TASK_CHARS = 100_000  # a task is a few hundred characters of JSON


class Refusals(Protocol):
    """Where a transport counts what it refused (:class:`uvs.hardware.messages.Refusals`)."""

    def __call__(self, reason: object) -> None: ...

    def note(self) -> str: ...


def parse_task(text: str) -> Task:
    """The task in ``text`` (the topic's JSON); ``ValueError`` saying why it is none."""
    if len(text) > MAX_TASK_CHARS:
        raise ValueError(f"a task of {len(text)} characters (at most {MAX_TASK_CHARS})")
    try:
        return Task.from_json(text)
    except (ValueError, KeyError, TypeError, IndexError, RecursionError) as exc:
        raise ValueError(f"not a task ({type(exc).__name__}: {exc})") from None


class TaskInbox:
    """The tasks a subscription to ``topic`` hands over (call it with each message's text):
    valid ones queue, malformed ones go to ``refused`` (logged, counted)."""

    def __init__(self, topic: str, refused: Refusals) -> None:
        self.topic, self.refused = topic, refused
        self._tasks: queue.Queue[Task] = queue.Queue()

    def __call__(self, text: str) -> None:
        try:
            self._tasks.put(parse_task(text))
        except ValueError as exc:
            self.refused(exc)

    def wait(self, timeout: float, hint: str) -> Task:
        """The first valid task within ``timeout`` s, else :class:`~uvs.errors.NoTask` ending
        with ``hint`` (what to start)."""
        try:
            return self._tasks.get(timeout=timeout)
        except queue.Empty:
            raise NoTask(
                f"no task on {self.topic} within {timeout} s{self.refused.note()}: {hint}"
            ) from None
