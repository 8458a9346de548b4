"""The task topic both ROS sides read (uvs.features.task_topic): valid tasks queue, malformed ones
are refused and named when no task comes."""

from __future__ import annotations

import threading

import pytest

from uvs.errors import NoTask
from uvs.features.task_topic import TaskInbox
from uvs.hardware.messages import Refusals

TASK = '{"regions": [[1, 2]], "goal": [5, 6]}'


def test_the_first_valid_task_is_taken_and_malformed_ones_are_refused() -> None:
    refused = Refusals("/uvs_sim/task")
    inbox = TaskInbox("/uvs_sim/task", refused)
    inbox("not json")
    inbox("x" * 200_000)
    threading.Timer(0.05, inbox, (TASK,)).start()  # from a subscription's thread
    task = inbox.wait(5.0, "start the sim")
    assert task.goal.tolist() == [5.0, 6.0]
    assert refused.count == 2 and "200000 characters" in refused.last


def test_no_task_names_the_topic_the_last_refusal_and_what_to_start() -> None:
    inbox = TaskInbox("/probe/task", Refusals("/probe/task"))
    inbox('{"goal": [1]}')
    with pytest.raises(NoTask, match=r"no task on /probe/task within 0.01 s \(1 refused: not a t"):
        inbox.wait(0.01, "start `uvs ros2 sim`")
    with pytest.raises(NoTask, match="start `uvs ros2 sim`"):
        inbox.wait(0.01, "start `uvs ros2 sim`")
