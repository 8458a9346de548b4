"""What the ROS 1 and ROS 2 worlds take of a run configuration alike (their UVS nodes' settings
are views of it, every field given)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from uvs.errors import ParameterError
from uvs.features.task import Task
from uvs.runs.schema import MARKER, PRIVILEGED
from uvs.tracking import make_tracker

if TYPE_CHECKING:
    from uvs.runs.config import RunConfig

# what only the simulated worlds take: a ROS world refuses them unless at their defaults
SIMULATED_ONLY = (
    "realtime",
    "arm.start",
    "arm.target_spread",
    "cameras.pixel_noise",
    "cameras.depth_noise",
    "cameras.latency",
)


def check_node(config: RunConfig, section: str) -> None:
    """What both ROS worlds refuse alike: more than the one camera of the node's topics, a
    source that is not a tracker, and a region that is half given or given beside the GUI's
    pick (``section``: the world's, ros or ros2)."""
    if config.camera_count != 1:
        raise ParameterError(
            "cameras.count", config.camera_count, f"one camera with world {section} (its topics)"
        )
    if config.tracker.name in (PRIVILEGED, MARKER):
        raise ParameterError(
            "tracker.name", config.tracker.name, f"a real tracker with world {section}"
        )
    name, region = f"{section}.region", config.region
    if config.gui and region is not None:
        raise ParameterError(name, region, "none with gui (--gui picks it)")
    if (region is None) != (config.target is None):
        raise ParameterError(name, region, f"{name} and target together (--region and --target)")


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
