"""What the UVS node tracks and where it goes: a region in the image and a goal feature vector.

The simulated system publishes the pick a user would make (``uvs.sim.mujoco.picking``) on a
latched topic, so the UVS node can run headless; on the real robot both come from the command
line. The message is a ``std_msgs/String`` holding JSON, readable with ``rostopic echo``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from uvs.errors import ParameterError
from uvs.ros.env import import_ros

TASK_TOPIC = "/uvs_sim/task"


@dataclass(frozen=True)
class Task:
    """A region (one point or 4 corners, pixels) and the goal (u, v[, z]) of its centre."""

    region: np.ndarray
    target: np.ndarray

    def __post_init__(self) -> None:
        region = np.asarray(self.region, float).reshape(-1, 2)
        if len(region) not in (1, 4) or not np.all(np.isfinite(region)):
            raise ParameterError("region", self.region, "a point (u v) or 4 corners (8 numbers)")
        target = np.asarray(self.target, float)
        if target.size not in (2, 3) or not np.all(np.isfinite(target)):
            raise ParameterError("target", self.target, "u v or u v z (pixels, metres)")
        object.__setattr__(self, "region", region)
        object.__setattr__(self, "target", target)

    def to_json(self) -> str:
        return json.dumps({"region": self.region.tolist(), "target": self.target.tolist()})

    @classmethod
    def from_json(cls, text: str) -> Task:
        data = json.loads(text)
        return cls(np.asarray(data["region"]), np.asarray(data["target"]))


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
