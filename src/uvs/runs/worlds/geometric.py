"""``world = "geometric"``: the scene's kinematic arm and pinhole cameras (or the perfect-3-D
sensor) seeing the marker's projection (:mod:`uvs.sim.geometric`); no images."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from uvs.errors import ParameterError
from uvs.features.layout import FeatureLayout
from uvs.features.task import Task
from uvs.runs.run import Run
from uvs.sim.base import SimWorld
from uvs.sim.geometric import GeometricWorld

if TYPE_CHECKING:
    from uvs.runs.config import RunConfig

SECTION = None  # no section of its own


def not_taken(config: RunConfig) -> list[str]:
    """The fields this world ignores (they must stay at their defaults): every source is the
    projected marker."""
    return ["realtime", "tracker.redetect"]


def check(config: RunConfig) -> None:
    """This world's cross-field checks."""
    if config.gui:
        raise ParameterError("gui", True, "images: the mujoco or ros world")


def sensor_options(config: RunConfig) -> dict[str, Any]:
    """What every simulated world's sensor takes of ``config`` (its noise seeded apart from the
    goal's)."""
    cams = config.cameras
    return {
        "cameras": config.camera_count,
        "depth": config.depth,
        "pixel_noise": cams.pixel_noise,
        "depth_noise": cams.depth_noise,
        "latency": cams.latency,
        "rng": np.random.default_rng([config.seed, 1]),
    }


def build(config: RunConfig) -> GeometricWorld:
    """The geometric world of ``config``."""
    cams = config.cameras
    return GeometricWorld.build(
        config.servo_scene(),
        **sensor_options(config),
        perfect_3d=cams.model == "perfect-3d",
        intrinsics=cams.intrinsics(config.camera_count),
    )


def goal_for(world: SimWorld, seed: int) -> np.ndarray:
    """The goal of episode ``seed``: the same for every method compared on that seed."""
    return world.sample_target(np.random.default_rng([seed, 0]))[1]


def checked_goal(config: RunConfig, layout: FeatureLayout, default: np.ndarray) -> np.ndarray:
    """The configured target (else ``default``), checked against ``layout``."""
    return layout.check_target(config.target if config.target else default, "target")


def projected(config: RunConfig, world: SimWorld) -> Run:
    """The run on ``world``'s projected marker (the world is closed with the run)."""
    goal = checked_goal(config, world.layout, goal_for(world, config.seed))
    return Run(
        config,
        world.arm,
        world.sensor,
        world.layout,
        goal,
        world.clock,
        f"{config.world} WAM ({', '.join(world.arm.joint_names)}), {config.camera_count} "
        "camera(s) seeing the marker's projection",
        world=world,
        closers=[getattr(world, "close", lambda: None)],
    )


def refuse_task(task: Task | None, where: str) -> None:
    """A task's regions are image regions: refused where nothing is tracked in images."""
    if task is not None:
        raise ParameterError("task", task.regions, f"none on {where} (no images to track)")


def open(config: RunConfig, task: Task | None = None, world: SimWorld | None = None) -> Run:
    """The run of ``config`` on ``world`` (default: :func:`build`'s)."""
    refuse_task(task, "the geometric world")
    return projected(config, world or build(config))
