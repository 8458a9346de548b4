"""The UVS node's ROS side: a WAM over wam_node, an RGB-D camera over realsense2_camera's topics,
a tracker on every frame; :func:`connect` hands them to the run builder (``uvs.runs.build``),
which explores and servos as for every other run.

Every frame is tracked in a thread (:class:`~uvs.ros.live_features.LiveFeatures`), each tracked
point published as the seed's tracker does. Every ROS failure is a
:class:`~uvs.errors.Fault` (stale or malformed joint_states or frames, a hung or dead wam_node, no
task): during a run it ends the run with its reason, the arm stopped.

With ``gui`` the user picks the region and target in the task GUI on the camera topics
(:func:`uvs.interface.selection.pick_selection`), and the same window then shows the run
(:class:`GuiRun`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from uvs.control.records import StepRecord
from uvs.errors import Fault
from uvs.features.task import Task
from uvs.interface.overlay import OverlayView, view_from
from uvs.protocols import Clock, FeatureLost, TrackState
from uvs.robots import robot
from uvs.ros.camera_topics import RosCamera
from uvs.ros.env import check_master, init_node
from uvs.ros.live_features import LiveFeatures
from uvs.ros.task import wait_for_task
from uvs.ros.wam_client import WamClient
from uvs.tracking import make_tracker

if TYPE_CHECKING:
    from uvs.interface.gui import TaskGUI

log = logging.getLogger(__name__)

TARGET_TOPIC = "/uvs/tracked_target"  # a target region's tracked centre (GUI pick with ``t``)
# What stops the UVS node: while connecting the CLI reports it as one line; during a run it ends
# the run with its reason, the arm stopped.
STOPS = (Fault, FeatureLost)
SHOW = 0.02  # s of the arm's clock between two looks for a newly tracked frame in the GUI


class GuiRun:
    """The arm's clock (wall or simulated time) whose waits show the run in the task GUI, and an
    observer of the servo.

    Every wait (the servo's velocity steps, the arm's ``move_to``) shows each newly tracked frame
    with the overlay: the region and the target while exploring, then the servo's plan and step.
    The GUI's keys work: stop and quit request the run's stop (the GUI's ``stop`` signal, which
    the servo loop checks between motions and within velocity steps); pause stops the arm's
    velocity stream and blocks :meth:`sleep` until resumed (a ``move_to`` under way, at most one
    exploratory motion, still ends).
    """

    def __init__(self, gui: TaskGUI, features: LiveFeatures, goal: np.ndarray, clock: Clock):
        self.gui, self.features, self.goal, self.clock = gui, features, goal, clock
        self.waypoints: np.ndarray | None = None
        self._shown: float | None = None

    def on_plan(self, waypoints: np.ndarray, _goal: np.ndarray) -> None:
        self.waypoints = waypoints

    def on_step(self, record: StepRecord) -> None:
        self.gui.on_step(record)

    def now(self) -> float:
        return self.clock.now()

    def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` of the arm's clock (with its watchdogs) in slices of :data:`SHOW`,
        showing the newest tracked frame after each."""
        end = self.clock.now() + seconds
        while (remaining := end - self.clock.now()) > 0:
            self.clock.sleep(min(remaining, SHOW))
            tracked = self.features.latest(self._shown, 0.0)
            if tracked is not None:
                frame, state = tracked
                self._shown = frame.stamp
                self.gui.on_frame(frame, self._view(state))

    def _view(self, state: TrackState) -> OverlayView:
        layout = self.features.layout
        if self.waypoints is None:
            target = layout.uv(self.goal, 0)[0]
            return OverlayView(state.corners, state.center, target, phase="exploring")
        return view_from(self.gui.record, layout, 0, state, self.waypoints)


@dataclass(frozen=True)
class UvsSettings:
    """Where the robot and camera are and what to track (from the run configuration)."""

    robot_name: str = "wam7"
    joints: tuple[int, ...] = (0, 1, 3)  # 0-based
    wam_namespace: str = "/wam"
    camera_namespace: str = "/camera"
    tracker: str = "esm"
    depth: bool = True
    task: Task | None = None  # None: the simulated system's pick (uvs.ros.task.TASK_TOPIC)
    gui: bool = False  # pick the task in the task GUI, which then shows the run (task unused)
    stale_after: float = 0.5  # s
    connect_timeout: float = 20.0  # s


@dataclass
class UvsSession:
    """A connected UVS node: the arm, the live features of the task's region and the goal
    (and, with the GUI, the run's view: the arm's clock)."""

    settings: UvsSettings
    arm: WamClient
    features: LiveFeatures
    goal: np.ndarray
    view: GuiRun | None = None
    target: LiveFeatures | None = None  # a tracked target region: the goal follows it

    def close(self) -> None:
        if self.view is not None:
            self.view.gui.close()
        self.features.close()
        if self.target is not None:
            self.target.close()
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
            gui, task = _pick(camera, s)
        else:
            task = s.task or wait_for_task(timeout=s.connect_timeout)
        features = LiveFeatures(camera, make_tracker(s.tracker), depth=s.depth)
        goal = features.layout.check_target(task.goal, "target")
        features.start(task.regions[0])
        started.append(features)
        target = None
        if task.target_regions is not None:
            target = LiveFeatures(
                camera, make_tracker(s.tracker), depth=s.depth, topic=TARGET_TOPIC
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
    gui.arm = arm  # stopped on pause
    return UvsSession(s, arm, features, goal, view, target)


def _pick(camera: RosCamera, settings: UvsSettings) -> tuple[TaskGUI, Task]:
    """The user's pick in the task GUI on ``camera`` (its window then shows the run)."""
    from uvs.interface.selection import pick_selection

    gui, regions, goal, targets = pick_selection(
        {settings.camera_namespace: camera}, settings.depth, "uvs ros servo"
    )
    return gui, Task(regions, goal, targets)
