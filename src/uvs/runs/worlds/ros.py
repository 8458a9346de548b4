"""``world = "ros"``: a WAM over wam_node and a camera over realsense2_camera's topics, through
the ROS 1 UVS node (:mod:`uvs.ros.uvs_node`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from pydantic import Field, field_validator

from uvs.errors import ParameterError
from uvs.features.task import Task
from uvs.ros.camera_topics import NAMESPACE as ROS_CAMERA
from uvs.ros.wam_client import NAMESPACE as WAM
from uvs.runs.run import Run
from uvs.runs.schema import REGION_HELP, Strict, point_or_corners
from uvs.runs.worlds.nodes import SIMULATED_ONLY, check_node, description, node_settings

if TYPE_CHECKING:
    from uvs.ros.uvs_node import UvsSettings
    from uvs.runs.config import RunConfig

SECTION = "ros"  # the configuration's section of this world


class RosConfig(Strict):
    """``world = "ros"``: the WAM and the camera over ROS (``uvs ros servo``'s settings)."""

    wam_namespace: str = Field(WAM, pattern=r"^/[A-Za-z0-9_/]*$", description="wam_node")
    camera_namespace: str = Field(
        ROS_CAMERA, pattern=r"^/[A-Za-z0-9_/]*$", description="realsense2_camera"
    )
    region: list[float] | None = Field(None, description=REGION_HELP)
    real: bool = Field(False, description="a real robot: no simulated pick")
    connect_timeout: float = Field(20.0, gt=0, le=600, description="s")

    _region = field_validator("region")(point_or_corners)


def not_taken(config: RunConfig) -> list[str]:
    """The fields of the other sections this world ignores (they must stay at their defaults)."""
    return list(SIMULATED_ONLY)


def check(config: RunConfig) -> None:
    """This world's cross-field checks (a ParameterError names the field)."""
    check_node(config, SECTION)
    ros = config.ros
    if ros.real and not config.gui and ros.region is None:
        raise ParameterError(
            "ros.region", ros.region, "--region and --target (or --gui) with ros.real"
        )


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
