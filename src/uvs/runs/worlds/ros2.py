"""``world = "ros2"``: a ros2_control arm (the one controller the run drives) and
realsense2_camera over ROS 2, through the ROS 2 UVS node (:mod:`uvs.ros2.node`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from uvs.features.task import Task
from uvs.runs.config import RunConfig
from uvs.runs.run import Run
from uvs.runs.worlds.nodes import description, node_settings

if TYPE_CHECKING:
    from uvs.ros2.node import Ros2Settings


def settings(
    config: RunConfig, task: Task | None = None, ros_args: Sequence[str] = ()
) -> Ros2Settings:
    """The ROS 2 UVS node's settings of ``config`` (``ros_args``: what follows ``--ros-args``):
    the lab's names (the preset's where not given) and the one controller the run drives."""
    from uvs.ros2.node import Ros2Settings

    ros2 = config.ros2
    names = {
        "joints": ros2.joints,
        "tf_prefix": ros2.tf_prefix,
        "velocity": ros2.velocity_controller,
        "trajectory": ros2.trajectory_controller,
        "position": ros2.position_controller,
        "joint_states": ros2.joint_states,
    }
    return Ros2Settings(
        **node_settings(config, task),
        preset=ros2.preset,
        overrides=names,
        interface=ros2.controller,
        reach=ros2.reach,
        camera_namespace=ros2.camera_namespace,
        connect_timeout=ros2.connect_timeout,
        domain=ros2.domain,
        use_sim_time=ros2.use_sim_time,
        ros_args=tuple(ros_args),
        config=config,
    )


def open(config: RunConfig, task: Task | None = None, ros_args: Sequence[str] = ()) -> Run:
    """Join the user's graph, connect the UVS node (its task as on ROS 1) and hand its session
    to the run; the node's status topic and stop/pause services act on the run's stop signal."""
    from uvs.ros2.node import connect

    ros2 = config.ros2
    session = connect(settings(config, task, ros_args))
    view = session.view
    return Run.of(
        config,
        session,
        description(
            config, f"over ROS 2 ({ros2.controller} controller), camera {ros2.camera_namespace}"
        ),
        observers=[session.status] + ([] if view is None else [view]),
        stop=session.stop,  # the GUI's keys, the status node's services
    )
