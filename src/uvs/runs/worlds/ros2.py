"""``world = "ros2"``: a ros2_control arm (the one controller the run drives) and
realsense2_camera over ROS 2, through the ROS 2 UVS node (:mod:`uvs.ros2.node`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Literal

from pydantic import Field, field_validator, model_validator

from uvs.errors import ParameterError
from uvs.features.task import Task
from uvs.robots import robot
from uvs.ros2.camera import NAMESPACE as ROS2_CAMERA
from uvs.runs.run import Run
from uvs.runs.schema import NAMESPACE, REGION_HELP, RELATIVE_NAME, Strict, point_or_corners
from uvs.runs.worlds.nodes import SIMULATED_ONLY, check_node, description, node_settings

if TYPE_CHECKING:
    from uvs.ros2.node import Ros2Settings
    from uvs.runs.config import RunConfig

SECTION = "ros2"  # the configuration's section of this world
CONTROLLERS = ("trajectory", "velocity")


class Ros2Config(Strict):
    """``world = "ros2"``: a ros2_control arm and realsense2_camera over ROS 2: the lab's names
    (the preset's by default) and the one controller a run drives."""

    preset: str | None = Field(
        None,
        description="the controllers and joint names (ur, fr3, panda, kortex, wam7, wam4); "
        "default: the robot's",
    )
    controller: Literal[CONTROLLERS] = Field(  # type: ignore[valid-type]
        "trajectory",
        description="the one controller the run drives, exploring and servoing: trajectory "
        "(short segments that end at rest: the arm stops if uvs dies) or velocity (the forward "
        "velocity controller, which keeps its last command: it has no timeout)",
    )
    joints: list[str] | None = Field(
        None,
        min_length=1,
        description="the arm's joint names in the controllers' order, without tf_prefix; "
        "default: the preset's",
    )
    tf_prefix: str = Field(
        "", pattern=r"^[A-Za-z0-9_]*$", description="prefixes every joint name (e.g. left_)"
    )
    velocity_controller: str | None = Field(
        None,
        pattern=RELATIVE_NAME,
        description="the forward velocity controller (<name>/commands); default: the preset's",
    )
    trajectory_controller: str | None = Field(
        None,
        pattern=RELATIVE_NAME,
        description="the joint trajectory controller (<name>/joint_trajectory); default: the "
        "preset's",
    )
    position_controller: str | None = Field(
        None,
        pattern=RELATIVE_NAME,
        description="a forward position controller (<name>/commands) instead of a trajectory "
        "controller; default: none",
    )
    joint_states: str = Field(
        "joint_states", pattern=RELATIVE_NAME, description="the joint states' topic"
    )
    camera_namespace: str = Field(
        ROS2_CAMERA, pattern=NAMESPACE, description="realsense2_camera's topics"
    )
    region: list[float] | None = Field(None, description=REGION_HELP)
    reach: float = Field(
        8.0,
        gt=0,
        le=1000,
        description="px per frame the tracker follows: each move is timed so that the target "
        "moves about half of it per tracked frame (a set of joints' first move slowly)",
    )
    domain: int | None = Field(None, ge=0, le=101, description="ROS_DOMAIN_ID (none: the env's)")
    connect_timeout: float = Field(30.0, gt=0, le=600, description="s")
    use_sim_time: bool = Field(
        False, description="the UVS node on ROS time from /clock (a simulation's, as Gazebo's)"
    )

    _region = field_validator("region")(point_or_corners)

    @field_validator("preset")
    @classmethod
    def _known(cls, preset: str | None) -> str | None:
        from uvs.ros2.controllers import PRESETS

        if preset is not None and preset not in PRESETS:
            raise ValueError(f"one of {', '.join(sorted(PRESETS))}")
        return preset

    @model_validator(mode="after")
    def _one_position_controller(self) -> Ros2Config:
        if self.trajectory_controller is not None and self.position_controller is not None:
            raise ParameterError(
                "ros2.position_controller",
                self.position_controller,
                "none with ros2.trajectory_controller (one of the two)",
            )
        return self


def not_taken(config: RunConfig) -> list[str]:
    """The fields of the other sections this world ignores (they must stay at their defaults)."""
    return list(SIMULATED_ONLY)


def check(config: RunConfig) -> None:
    """This world's cross-field checks (a ParameterError names the field)."""
    check_node(config, SECTION)
    joints, dof = config.ros2.joints, robot(config.arm.robot).dof
    if joints is not None and len(set(joints)) != dof:
        raise ParameterError(
            "ros2.joints", joints, f"{dof} distinct names (the {config.arm.robot}'s)"
        )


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
