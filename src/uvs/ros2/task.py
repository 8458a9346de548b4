"""The task topic on ROS 2 (:mod:`uvs.features.task_topic`), latched as ROS 1's: reliable and
transient-local (:func:`latched`), so a UVS node that starts late still gets the simulated
system's pick."""

from __future__ import annotations

from typing import Any

from uvs.features.task import Task
from uvs.features.task_topic import TASK_TOPIC, TaskInbox
from uvs.ros2.inputs import Refusals


def latched(depth: int = 1) -> Any:
    """A reliable, transient-local QoS: late subscribers get the last message (ROS 1's latch)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


def publish_task(node, task: Task, topic: str = TASK_TOPIC) -> Any:  # noqa: ANN001 (rclpy Node)
    """Latch ``task`` on ``topic``; keep the returned publisher alive."""
    from std_msgs.msg import String

    publisher = node.create_publisher(String, topic, latched())
    publisher.publish(String(data=task.to_json()))
    return publisher


def wait_for_task(node, topic: str = TASK_TOPIC, timeout: float = 10.0) -> Task:  # noqa: ANN001
    """The first valid task on ``topic`` (latched by the simulated system); malformed ones are
    logged and ignored."""
    from std_msgs.msg import String

    inbox = TaskInbox(topic, Refusals(topic))
    subscription = node.create_subscription(String, topic, lambda m: inbox(m.data), latched())
    try:
        return inbox.wait(timeout, "start `uvs ros2 sim` or give a region and a target")
    finally:
        node.destroy_subscription(subscription)
