"""``world = "ros"``: a WAM over wam_node and a camera over realsense2_camera's topics, through
the ROS 1 UVS node (:mod:`uvs.ros.uvs_node`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from uvs.features.task import Task
from uvs.runs.config import RunConfig
from uvs.runs.run import Run
from uvs.runs.worlds.nodes import description, node_settings

if TYPE_CHECKING:
    from uvs.ros.uvs_node import UvsSettings


def settings(config: RunConfig, task: Task | None = None) -> UvsSettings:
    """The ROS 1 UVS node's settings: the view of ``config`` it connects with."""
    from uvs.ros.uvs_node import UvsSettings

    ros = config.ros
    return UvsSettings(
        **node_settings(config, task),
        wam_namespace=ros.wam_namespace,
        camera_namespace=ros.camera_namespace,
        connect_timeout=ros.connect_timeout,
    )


def open(config: RunConfig, task: Task | None = None) -> Run:
    """Connect the UVS node (its task: ``task``, else the configured region and target, the
    GUI's pick or the simulated system's) and hand its session to the run."""
    from uvs.ros.uvs_node import connect

    session = connect(settings(config, task))
    ros, view = config.ros, session.view
    run = Run.of(
        config,
        session,
        description(config, f"on {ros.wam_namespace}, camera {ros.camera_namespace}"),
        observers=[] if view is None else [view],
    )
    if view is not None:
        view.gui.stop = run.stop
    return run
