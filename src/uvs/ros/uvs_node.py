"""The UVS node's ROS side: a WAM over wam_node, an RGB-D camera over realsense2_camera's topics,
a tracker on every frame; :func:`connect` hands them to the run builder (``uvs.runs.build``),
which explores and servos as for every other run.

Every frame is tracked in a thread (:class:`~uvs.ros.live_features.LiveFeatures`), each tracked
point published as the seed's tracker does. Every ROS failure is a
:class:`~uvs.errors.Fault` (stale or malformed joint_states or frames, a hung or dead wam_node, no
task): during a run it ends the run with its reason, the arm stopped.

With ``gui`` the user picks the region and target in the task GUI on the camera topics
(:func:`uvs.interface.selection.pick_selection`), and the same window then shows the run
(:class:`~uvs.interface.gui_run.GuiRun`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from uvs.errors import Fault
from uvs.features.task import Task
from uvs.interface.gui_run import GuiRun, pick_task
from uvs.interface.live_session import LiveSession
from uvs.protocols import FeatureLost
from uvs.robots import robot
from uvs.ros.camera_topics import RosCamera
from uvs.ros.env import check_master, init_node
from uvs.ros.live_features import LiveFeatures
from uvs.ros.task import wait_for_task
from uvs.ros.wam_client import WamClient
from uvs.tracking import make_tracker

log = logging.getLogger(__name__)

TARGET_TOPIC = "/uvs/tracked_target"  # a target region's tracked centre (GUI pick with ``t``)
# What stops the UVS node: while connecting the CLI reports it as one line; during a run it ends
# the run with its reason, the arm stopped.
STOPS = (Fault, FeatureLost)


@dataclass(frozen=True)
class UvsSettings:
    """Where the robot and camera are and what to track: a view of the run configuration
    (``uvs.runs.worlds.ros.settings``), every field given."""

    robot_name: str
    joints: tuple[int, ...]  # 0-based
    wam_namespace: str
    camera_namespace: str
    tracker: str
    redetect: bool | None  # None: the tracker's default
    depth: bool
    task: Task | None  # None: the simulated system's pick (uvs.ros.task.TASK_TOPIC)
    gui: bool  # pick the task in the task GUI, which then shows the run (task unused)
    stale_after: float  # s
    connect_timeout: float  # s


@dataclass
class UvsSession(LiveSession):
    """A connected UVS node: the arm, the live features of the task's region and the goal
    (and, with the GUI, the run's view: the arm's clock)."""

    settings: UvsSettings
    arm: WamClient
    features: LiveFeatures
    goal: np.ndarray
    view: GuiRun | None = None
    target: LiveFeatures | None = None  # a tracked target region: the goal follows it

    def close(self) -> None:
        self.close_live()
        self.arm.close()


def connect(settings: UvsSettings, node_name: str = "uvs_servo") -> UvsSession:
    """Join the master, reach the arm and the camera, start the tracker on the task's region.

    Raises one of :data:`STOPS` when something does not answer in time.
    """
    s = settings
    check_master()
    init_node(node_name)
    arm = WamClient(
        robot(s.robot_name),
        s.joints,
        namespace=s.wam_namespace,
        stale_after=s.stale_after,
        connect_timeout=s.connect_timeout,
    )
    gui, started = None, []
    try:
        camera = RosCamera(
            s.camera_namespace, depth=s.depth, timeout=s.connect_timeout, stale_after=s.stale_after
        )
        if s.gui:
            gui, task = pick_task(s.camera_namespace, camera, s.depth, "uvs ros servo")
        else:
            task = s.task or wait_for_task(timeout=s.connect_timeout)
        features = LiveFeatures(camera, make_tracker(s.tracker, redetect=s.redetect), depth=s.depth)
        goal = features.layout.check_target(task.goal, "target")
        features.start(task.regions[0])
        started.append(features)
        target = None
        if task.target_regions is not None:
            target = LiveFeatures(
                camera,
                make_tracker(s.tracker, redetect=s.redetect),
                depth=s.depth,
                topic=TARGET_TOPIC,
            )
            target.start(task.target_regions[0])
            started.append(target)
    except BaseException:
        if gui is not None:
            gui.close()
        for tracking in started:
            tracking.close()
        arm.close()
        raise
    log.info("tracking %s with %s; goal %s", task.regions[0].tolist(), s.tracker, goal.tolist())
    if gui is None:
        return UvsSession(s, arm, features, goal)
    view = arm.clock = GuiRun(gui, features, goal, arm.clock)
    return UvsSession(s, arm, features, goal, view, target)
