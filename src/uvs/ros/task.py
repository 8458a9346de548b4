"""What the UVS node tracks and where it goes: a region in the image and a goal feature vector.

The simulated system publishes the pick a user would make (``uvs.sim.mujoco.picking``) on a
latched topic, so the UVS node can run headless; on the real robot both come from the command
line. The message is a ``std_msgs/String`` holding JSON, readable with ``rostopic echo``.
"""

from __future__ import annotations

import queue

from uvs.errors import NoTask
from uvs.features.task import Task
from uvs.ros.env import import_ros
from uvs.ros.inputs import Refusals, Refused

TASK_TOPIC = "/uvs_sim/task"
MAX_TASK_CHARS = 100_000  # a task is a few hundred characters of JSON


def publish_task(task: Task, topic: str = TASK_TOPIC):  # noqa: ANN201 (rospy publisher)
    """Latch ``task`` on ``topic``; keep the returned publisher alive."""
    rospy = import_ros("rospy")
    from std_msgs.msg import String

    publisher = rospy.Publisher(topic, String, queue_size=1, latch=True)
    publisher.publish(String(data=task.to_json()))
    return publisher


def parse_task(text: str) -> Task:
    """The task in ``text`` (the topic's JSON), or :class:`~uvs.ros.inputs.Refused`."""
    if len(text) > MAX_TASK_CHARS:
        raise Refused(f"a task of {len(text)} characters (at most {MAX_TASK_CHARS})")
    try:
        return Task.from_json(text)
    except (ValueError, KeyError, TypeError, IndexError, RecursionError) as exc:
        raise Refused(f"not a task ({type(exc).__name__}: {exc})") from None


def wait_for_task(topic: str = TASK_TOPIC, timeout: float = 10.0) -> Task:
    """The first valid task on ``topic`` (latched by the simulated system); malformed ones are
    logged and ignored."""
    rospy = import_ros("rospy")
    from std_msgs.msg import String

    refused, tasks = Refusals(topic), queue.Queue()

    def on_task(msg) -> None:  # noqa: ANN001 (rospy message)
        try:
            tasks.put(parse_task(msg.data))
        except Refused as exc:
            refused(exc)

    subscriber = rospy.Subscriber(topic, String, on_task, queue_size=1)
    try:
        return tasks.get(timeout=timeout)
    except queue.Empty:
        raise NoTask(
            f"no task on {topic} within {timeout} s{refused.note()}: start `uvs ros sim-wam` "
            "(mujoco) or give --region and --target"
        ) from None
    finally:
        subscriber.unregister()
