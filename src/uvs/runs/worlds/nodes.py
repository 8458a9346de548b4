"""What the ROS 1 and ROS 2 worlds take of a run configuration alike (their UVS nodes' settings
are views of it, every field given)."""

from __future__ import annotations

from typing import Any

from uvs.features.task import Task
from uvs.runs.config import RunConfig
from uvs.tracking import make_tracker


def node_settings(config: RunConfig, task: Task | None) -> dict[str, Any]:
    """The settings both UVS nodes take: the arm's joints (0-based), the tracker, the task
    (given, from the world's region and the target, or None: the GUI's pick or the simulated
    system's). An unknown tracker fails here, before anything connects."""
    make_tracker(config.tracker.name, redetect=config.tracker.redetect)
    if task is None and config.region is not None:
        task = Task([config.region], config.target)
    return {
        "robot_name": config.arm.robot,
        "joints": tuple(j - 1 for j in config.active_joints),
        "tracker": config.tracker.name,
        "redetect": config.tracker.redetect,
        "depth": config.depth,
        "gui": config.gui,
        "task": task,
        "stale_after": config.safety.stale_after,
    }


def description(config: RunConfig, where: str) -> str:
    """A ROS run's one-line description."""
    return (
        f"{config.arm.robot} joints {config.active_joints} {where}, tracker {config.tracker.name}"
    )
