"""The MuJoCo world behind ROS 2 (``uvs ros2 sim``): its arm, every joint active, behind the
simulated ros2_control controllers; its camera on realsense2_camera's topics; the pick a user
would make latched on :data:`~uvs.features.task_topic.TASK_TOPIC`.

The world's controller is the physics underneath: the trajectory controller's points are its
position set-points, every tick; it follows a velocity until the next command (its wam_node-like
0.3 s timeout is lifted: a forward velocity controller does not time out).
"""

from __future__ import annotations

import math

from uvs.features.task import Task
from uvs.ros2.camera import NAMESPACE
from uvs.ros2.controllers import Controllers
from uvs.ros2.sim import SimControl
from uvs.ros2.task import publish_task
from uvs.sim.mujoco.driver_view import every_joint
from uvs.sim.mujoco.world import CAMERA_SETS, MujocoWorld

CAMERA = CAMERA_SETS[1][0]


class MujocoSystem:
    """The simulated ros2_control arm and RealSense of ``world`` on ``node``, and ``task``
    (``active``, ``image_reliability``, ``sim_time``, ``real_time``: see
    :class:`~uvs.ros2.sim.SimControl`)."""

    def __init__(
        self,
        node,  # noqa: ANN001 (a spinning rclpy Node)
        world: MujocoWorld,
        task: Task,
        controllers: Controllers,
        *,
        camera_namespace: str = NAMESPACE,
        camera_rate: float = 30.0,
        camera: str = CAMERA,
        active: str = "trajectory",
        image_reliability: str = "reliable",
        sim_time: bool = False,
        real_time: bool = False,
    ) -> None:
        self.world = world
        world.arm.controller.velocity_timeout = math.inf
        self.control = SimControl(
            node,
            every_joint(world),
            controllers,
            camera=lambda: world.camera(camera),
            close_camera=world.close,
            camera_rate=camera_rate,
            camera_namespace=camera_namespace,
            image_reliability=image_reliability,
            active=active,
            sim_time=sim_time,
            real_time=real_time,
        )
        self._task = publish_task(node, task)

    def start(self) -> None:
        self.control.start()

    def close(self) -> None:
        self.control.close()
