"""The one place that assembles a run: ``build(config) -> Run`` opens the configured world
(:mod:`uvs.runs.worlds`: its arm, cameras, trackers, features and goal); ``Run.execute(observers)
-> RunResult`` explores and servos through :class:`~uvs.control.servo.Servo`, the same way for
the demo, ``uvs servo --config``, the experiments, the benches and the ROS nodes."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from uvs.errors import ParameterError
from uvs.features.task import Task
from uvs.runs.config import RunConfig
from uvs.runs.run import Run
from uvs.runs.worlds import world as world_module
from uvs.runs.worlds.mujoco import auto_task
from uvs.sim.base import SimWorld

if TYPE_CHECKING:
    from uvs.sim.mujoco.world import MujocoWorld

__all__ = ["auto_task", "build", "build_world", "demo_world"]  # the demo's world and pick too

SIMULATED = ("geometric", "mujoco")


def build_world(config: RunConfig) -> SimWorld:
    """The simulated world of ``config`` (to drive or change before :func:`build` opens it)."""
    if config.world not in SIMULATED:
        raise ParameterError("world", config.world, "a simulated world (geometric or mujoco)")
    return world_module(config.world).build(config)


def build(
    config: RunConfig,
    world: SimWorld | None = None,
    task: Task | None = None,
    ros_args: Sequence[str] = (),
) -> Run:
    """Assemble the run of ``config``: on ``world`` if given (a simulated one), with ``task``
    instead of the automatic, GUI or configured pick, ``ros_args`` (ROS 2's ``--ros-args``:
    remappings, params files). Nothing moves."""
    opened, given = world_module(config.world), {}
    if world is not None:
        if config.world not in SIMULATED:
            raise ParameterError("world", type(world).__name__, f"none with world {config.world}")
        given["world"] = world
    if ros_args:
        if config.world != "ros2":
            raise ParameterError("ros_args", list(ros_args), f"none with world {config.world}")
        given["ros_args"] = tuple(ros_args)
    return opened.open(config, task, **given)


def demo_world(
    seed: int = 0, robot: str = "wam7", scene: str = RunConfig.model_fields["scene"].default
) -> tuple[MujocoWorld, Task]:
    """The demo's MuJoCo world of episode ``seed`` (on ``robot``, in ``scene``) and the pick a
    user would make in it."""
    world = build_world(RunConfig(world="mujoco", seed=seed, scene=scene, arm={"robot": robot}))
    return world, auto_task(world, seed)[0]
