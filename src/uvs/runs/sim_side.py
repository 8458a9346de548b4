"""The simulated robot side's configuration and builder, as a run has ``RunConfig`` and
``build()``: the simulated wam_node (``uvs ros sim-wam``, ``uvs ros up``) and the simulated
ros2_control arm and RealSense (``uvs ros2 sim``, ``uvs ros2 up``).

Each is one validated model (:class:`SimWamConfig`, :class:`Ros2SimConfig`); the CLI's flags
are views of its fields (``uvs.cli.ros_options.add_sim_fields``) and the ``up`` commands hand
the sim process a config as flags (:func:`arguments`). The fields a run's configuration also
has (robot, seed, namespaces, the controller) are that model's fields, defaults and checks
included; every arm is the record of :mod:`uvs.robots` and every MuJoCo world the demo's
(:func:`uvs.runs.build.demo_world`: the servo scene on the robot, its pick and goal).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal

from pydantic import Field, model_validator

from uvs.errors import ParameterError
from uvs.robots import ROBOTS, robot
from uvs.ros2.camera import RELIABILITY
from uvs.ros2.controllers import PRESETS, Controllers, preset, robot_preset
from uvs.runs.config import ArmConfig, Ros2Config, RosConfig, RunConfig
from uvs.runs.schema import Strict
from uvs.runs.worlds.ros2 import CONTROLLERS
from uvs.sim.scenes import SCENES

if TYPE_CHECKING:
    from uvs.ros.sim_mujoco import MujocoWamNode
    from uvs.ros.sim_wam_node import SimWamNode
    from uvs.ros2.sim_mujoco import MujocoSystem

PHYSICS = ("mujoco", "kinematic")
NODE_NAME = r"^[A-Za-z][A-Za-z0-9_]*$"  # a ROS base name
REAL_TIME = (
    "keep wall-clock pace, dropping camera frames that cannot be rendered in time (default: "
    "render every frame, slower than real time on a loaded machine)"
)


class SimSide(Strict):
    """What every simulated robot side has: the arm, the demo episode and its scene (a run's
    fields), the camera's rate and the simulation's pace."""

    robot: Literal[tuple(ROBOTS)] = ArmConfig.model_fields["robot"]  # type: ignore[valid-type]
    seed: int = RunConfig.model_fields["seed"]
    scene: Literal[tuple(SCENES)] = RunConfig.model_fields["scene"]  # type: ignore[valid-type]
    camera_rate: float = Field(30.0, gt=0, le=90, description="camera frames per second")
    real_time: bool = Field(False, description=REAL_TIME)


class SimWamConfig(SimSide):
    """``uvs ros sim-wam``: a simulated Barrett wam_node (and, on MuJoCo, a RealSense)."""

    physics: Literal[PHYSICS] = Field(  # type: ignore[valid-type]
        "mujoco", description="mujoco: dynamics and a rendered RGB-D camera; kinematic: joints only"
    )
    namespace: str = RosConfig.model_fields["wam_namespace"]
    node_name: str = Field(
        "wam_node",
        pattern=NODE_NAME,
        description="the node's name: two nodes of one name cannot share a master",
    )
    camera_namespace: str = RosConfig.model_fields["camera_namespace"]
    sim_time: bool = Field(
        True,
        description="/clock and /use_sim_time true, as Gazebo (no: stamps on the wall clock, "
        "for clients that use wall time)",
    )


class Ros2SimConfig(SimSide):
    """``uvs ros2 sim``: the MuJoCo arm behind ros2_control's topics, its camera on
    realsense2_camera's."""

    preset: str | None = Ros2Config.model_fields["preset"]
    camera_namespace: str = Ros2Config.model_fields["camera_namespace"]
    active_controller: Literal[CONTROLLERS] = Field(  # type: ignore[valid-type]
        Ros2Config.model_fields["controller"].default,
        description="the one active controller, as ur_robot_driver runs one: commands to the "
        "other are ignored (and counted)",
    )
    image_qos: Literal[RELIABILITY] = Field(  # type: ignore[valid-type]
        "reliable",
        description="the images' reliability (best_effort: realsense2_camera's SENSOR_DATA)",
    )
    sim_time: bool = Field(
        False,
        description="publish /clock and stamp on it, as Gazebo (clients then need use_sim_time: "
        "uvs ros2 servo --sim-time)",
    )

    @model_validator(mode="after")
    def _preset_fits_the_robot(self) -> Ros2SimConfig:
        dof = robot(self.robot).dof
        if self.preset is not None and self.preset not in PRESETS:
            raise ParameterError("preset", self.preset, f"one of {', '.join(sorted(PRESETS))}")
        if len(self.controllers().joints) != dof:
            raise ParameterError("preset", self.preset, f"a preset with the {self.robot}'s joints")
        return self

    def controllers(self) -> Controllers:
        """The controllers and joint names the simulated driver serves."""
        return preset(self.preset or robot_preset(self.robot))


def arguments(config: SimSide) -> list[str]:
    """The command-line flags that give ``config`` (``uvs ros sim-wam`` / ``uvs ros2 sim``):
    ``--field-name value``, booleans as ``--field-name`` / ``--no-field-name``."""
    argv = []
    for name, value in config.model_dump().items():
        flag = "--" + name.replace("_", "-")
        if isinstance(value, bool):
            argv.append(flag if value else "--no-" + flag[2:])
        elif value is not None:
            argv += [flag, str(value)]
    return argv


def _demo(config: SimSide) -> tuple[Any, Any]:
    from uvs.runs.build import demo_world

    return demo_world(config.seed, config.robot, config.scene)


def sim_wam(config: SimWamConfig) -> SimWamNode | MujocoWamNode:
    """The simulated wam_node of ``config`` on the master this process joined as a node (with
    ``/use_sim_time`` set as ``config.sim_time``)."""
    from uvs.ros.sim_wam_node import SimWamNode, simulated_wam

    arm = robot(config.robot)
    if config.physics == "kinematic":
        return SimWamNode(arm, simulated_wam(arm), config.namespace, sim_time=config.sim_time)
    from uvs.ros.sim_mujoco import MujocoWamNode, mujoco_wam

    return MujocoWamNode(
        mujoco_wam(*_demo(config)),
        config.namespace,
        config.camera_namespace,
        config.camera_rate,
        sim_time=config.sim_time,
        real_time=config.real_time,
    )


def ros2_sim(config: Ros2SimConfig, node: Any) -> MujocoSystem:
    """The simulated ros2_control arm and RealSense of ``config`` on the rclpy ``node``."""
    from uvs.ros2.sim_mujoco import MujocoSystem

    world, task = _demo(config)
    return MujocoSystem(
        node,
        world,
        task,
        config.controllers(),
        camera_namespace=config.camera_namespace,
        camera_rate=config.camera_rate,
        image_reliability=config.image_qos,
        active=config.active_controller,
        sim_time=config.sim_time,
        real_time=config.real_time,
    )
