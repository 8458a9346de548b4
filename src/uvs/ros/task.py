"""What the UVS node tracks and where it goes: a region in the image and a goal feature vector.

The simulated system publishes the pick a user would make (``uvs.sim.mujoco.picking``) on a
latched topic, so the UVS node can run headless; on the real robot both come from the command
line. The message is a ``std_msgs/String`` holding JSON, readable with ``rostopic echo``.
"""

from __future__ import annotations

from uvs.features.task import Task
from uvs.ros.env import import_ros

TASK_TOPIC = "/uvs_sim/task"


def publish_task(task: Task, topic: str = TASK_TOPIC):  # noqa: ANN201 (rospy publisher)
    """Latch ``task`` on ``topic``; keep the returned publisher alive."""
    rospy = import_ros("rospy")
    from std_msgs.msg import String

    publisher = rospy.Publisher(topic, String, queue_size=1, latch=True)
    publisher.publish(String(data=task.to_json()))
    return publisher


def wait_for_task(topic: str = TASK_TOPIC, timeout: float = 10.0) -> Task:
    """The task latched on ``topic`` (by the simulated system)."""
    rospy = import_ros("rospy")
    from std_msgs.msg import String

    try:
        msg = rospy.wait_for_message(topic, String, timeout=timeout)
    except rospy.ROSException:
        raise TimeoutError(
            f"no task on {topic} within {timeout} s: start `uvs ros sim-wam` (mujoco) or give "
            "--region and --target"
        ) from None
    return Task.from_json(msg.data)
