"""The task topic on ROS 1 (:mod:`uvs.features.task_topic`): the simulated system latches the
pick a user would make (``uvs.sim.mujoco.picking``), so the UVS node can run headless; on the
real robot the task comes from the command line.
"""

from __future__ import annotations

from uvs.features.task import Task
from uvs.features.task_topic import TASK_TOPIC, TaskInbox
from uvs.ros.env import import_ros
from uvs.ros.inputs import Refusals


def publish_task(task: Task, topic: str = TASK_TOPIC):  # noqa: ANN201 (rospy publisher)
    """Latch ``task`` on ``topic``; keep the returned publisher alive."""
    rospy = import_ros("rospy")
    from std_msgs.msg import String

    publisher = rospy.Publisher(topic, String, queue_size=1, latch=True)
    publisher.publish(String(data=task.to_json()))
    return publisher


def wait_for_task(topic: str = TASK_TOPIC, timeout: float = 10.0) -> Task:
    """The first valid task on ``topic`` (latched by the simulated system); malformed ones are
    logged and ignored."""
    rospy = import_ros("rospy")
    from std_msgs.msg import String

    inbox = TaskInbox(topic, Refusals(topic))
    subscriber = rospy.Subscriber(topic, String, lambda msg: inbox(msg.data), queue_size=1)
    try:
        return inbox.wait(timeout, "start `uvs ros sim-wam` (mujoco) or give --region and --target")
    finally:
        subscriber.unregister()
