"""The UVS node's ROS 2 side: an arm on the lab's ros2_control controllers (the one a run
drives), an RGB-D camera on realsense2_camera's topics, a tracker on every frame; :func:`connect`
hands them to a run.

Every frame is tracked in order (:class:`~uvs.features.live.LiveFeatures`). The node
``uvs_servo`` is the UVS node's own: uvs's log records go through its logger (console, log file,
``/rosout``; :func:`log_to_node`), it declares the run configuration as its parameters
(:mod:`uvs.ros2.params`), publishes the run's status and serves stop and pause
(:mod:`uvs.ros2.status`) and the annotated overlay (:mod:`uvs.ros2.overlay_topic`). With ``gui``
the user picks the task in the task window on the camera, which then shows the run
(:class:`~uvs.interface.gui_run.GuiRun`, as the ROS 1 node's). Every ROS 2 failure is a
:class:`~uvs.errors.Fault`: during a run it ends the run with its reason, the arm stopped.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import BaseModel

from uvs.control.stop import RunSignal
from uvs.features.live import LiveFeatures
from uvs.features.pace import Governor, PacedArm
from uvs.features.task import Task
from uvs.interface.gui_run import GuiRun, pick_task
from uvs.interface.live_session import LiveSession
from uvs.robots import robot
from uvs.ros2.arm import Ros2Arm
from uvs.ros2.camera import Ros2Camera
from uvs.ros2.controllers import PRESETS, Controllers, robot_preset
from uvs.ros2.env import Graph
from uvs.ros2.status import RunStatus
from uvs.ros2.task import wait_for_task
from uvs.tracking import make_tracker

log = logging.getLogger(__name__)

NODE_NAME = "uvs_servo"


class NodeLog(logging.Handler):
    """Hands log records to a ROS 2 node's logger (its console, log file and ``/rosout``), at
    their level (DEBUG ... CRITICAL as rcutils' DEBUG ... FATAL), each level from a line of its
    own: rclpy refuses a call site (file and line) that logs at two severities."""

    def __init__(self, node) -> None:  # noqa: ANN001 (rclpy Node)
        from rclpy.logging import LoggingSeverity

        super().__init__()
        self.setFormatter(logging.Formatter("%(name)s: %(message)s"))
        self.logger = logger = node.get_logger()
        logger.set_level(LoggingSeverity.DEBUG)  # the Python loggers' levels decide
        self._by_level = (
            lambda text: logger.debug(text),
            lambda text: logger.info(text),
            lambda text: logger.warning(text),
            lambda text: logger.error(text),
            lambda text: logger.fatal(text),
        )

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self._by_level[min(max(record.levelno // 10 - 1, 0), 4)](self.format(record))
        except Exception:
            self.handleError(record)


def log_to_node(node, name: str = "uvs") -> Callable[[], None]:  # noqa: ANN001
    """Route the ``name`` logger's records through ``node``'s logger instead of the root's
    handlers (which would print them a second time); returns the undo."""
    logger, handler = logging.getLogger(name), NodeLog(node)
    propagate, logger.propagate = logger.propagate, False
    logger.addHandler(handler)

    def undo() -> None:
        logger.removeHandler(handler)
        logger.propagate = propagate

    return undo


def lab_controllers(
    robot_name: str, preset: str | None, overrides: Mapping[str, Any]
) -> Controllers:
    """The controllers of ``preset`` (None: the robot's, its record's first) with the names
    ``overrides`` gives (None: the preset's); a forward position controller given instead of the
    preset's trajectory controller replaces it."""
    given = {k: v for k, v in overrides.items() if v is not None}
    if "joints" in given:
        given["joints"] = tuple(given["joints"])
    if "position" in given and "trajectory" not in given:
        given["trajectory"] = None
    return dataclasses.replace(PRESETS[preset or robot_preset(robot_name)], **given)


@dataclass(frozen=True)
class Ros2Settings:
    """Where the arm and camera are, what to track and which controller to drive: a view of the
    run configuration (``uvs.runs.worlds.ros2.settings``), every field given."""

    robot_name: str
    joints: tuple[int, ...]  # 0-based
    preset: str | None  # None: the robot's (its record's first)
    overrides: Mapping[str, Any]  # Controllers fields replacing the preset's (None: the preset's)
    interface: str  # the one controller driven: "trajectory" or "velocity"
    reach: float  # px per frame the tracker follows: the moves' pace (uvs.features.pace)
    camera_namespace: str
    tracker: str
    redetect: bool | None  # None: the tracker's default
    depth: bool
    task: Task | None  # None: the simulated system's pick
    gui: bool  # pick the task in the task window, which then shows the run
    stale_after: float  # s
    connect_timeout: float  # s
    domain: int | None  # ROS_DOMAIN_ID (None: the environment's)
    use_sim_time: bool  # the node on ROS time from /clock
    ros_args: tuple[str, ...]  # what follows --ros-args (remappings, params files)
    config: BaseModel  # the run configuration, declared as the node's parameters

    def controllers(self) -> Controllers:
        """The controllers the lab's names select (:func:`lab_controllers`)."""
        return lab_controllers(self.robot_name, self.preset, self.overrides)


@dataclass
class Ros2Session(LiveSession):
    """A connected UVS node: the arm, the live features of the task's region and the goal, the
    run's status and stop signal (and, with the GUI, the run's view: the arm's clock; a tracked
    target region); ``unlog`` stops routing uvs's logs to the node."""

    graph: Graph
    arm: PacedArm  # the Ros2Arm, its moves paced by what the tracker follows
    camera: Ros2Camera
    features: LiveFeatures
    goal: np.ndarray
    status: RunStatus
    unlog: Callable[[], None]
    view: GuiRun | None = None
    target: LiveFeatures | None = None

    @property
    def stop(self) -> RunSignal:
        return self.status.stop

    def close(self) -> None:
        self.close_live()
        self.status.close()
        self.arm.close()
        self.camera.close()
        self.unlog()
        self.graph.close()


def connect(settings: Ros2Settings) -> Ros2Session:
    """Join the user's graph (their DDS settings, else loopback; the settings' domain; on
    ``/clock``'s time with ``use_sim_time``), reach the arm and camera, pick or wait for the
    task, start the tracker.

    Raises a :class:`~uvs.errors.Fault` when something does not answer in time.
    """
    s = settings
    controllers = s.controllers()
    make_tracker(s.tracker, redetect=s.redetect)  # an unknown name fails before joining
    graph = Graph(s.domain, s.use_sim_time, private=False, args=s.ros_args)
    closers, gui = [graph.close], None
    try:
        node = graph.node(NODE_NAME)
        unlog = log_to_node(node)
        closers.append(unlog)
        from uvs.ros2.params import declare

        declare(node, s.config)
        arm = Ros2Arm(
            graph.node("uvs_arm"),
            robot(s.robot_name),
            s.joints,
            controllers,
            interface=s.interface,
            stale_after=s.stale_after,
            connect_timeout=s.connect_timeout,
        )
        closers.append(arm.close)
        status = RunStatus(node, RunSignal())
        closers.append(status.close)
        camera = Ros2Camera(
            graph.node("uvs_camera"),
            s.camera_namespace,
            depth=s.depth,
            timeout=s.connect_timeout,
            stale_after=s.stale_after,
        )
        closers.append(camera.close)
        arm.watches.append(camera.check)  # no motion goes on blind
        if s.gui:
            gui, task = pick_task(s.camera_namespace, camera, s.depth, "uvs ros2 servo")
            closers.append(gui.close)
        else:
            task = s.task or wait_for_task(graph.node("uvs_task"), timeout=s.connect_timeout)
        features, target = _track(camera, task.regions[0], s), None
        closers.append(features.close)
        goal = features.layout.check_target(task.goal, "target")
        if task.target_regions is not None:
            target = _track(camera, task.target_regions[0], s)
            closers.append(target.close)
    except BaseException:
        for close in reversed(closers):
            close()
        raise
    log.info("tracking %s with %s; goal %s", task.regions[0].tolist(), s.tracker, goal.tolist())
    status.publish(phase="ready")
    paced = PacedArm(arm, Governor(reach=s.reach), features.peak_motion)
    session = Ros2Session(graph, paced, camera, features, goal, status, unlog, target=target)
    if gui is not None:
        session.view = arm.clock = GuiRun(gui, features, goal, arm.clock)
        gui.stop = status.stop  # the run's signal: the window's keys stop and pause the run
    return session


def _track(camera: Ros2Camera, region: np.ndarray, settings: Ros2Settings) -> LiveFeatures:
    tracker = make_tracker(settings.tracker, redetect=settings.redetect)
    features = LiveFeatures(camera, tracker, depth=settings.depth)
    features.start(region)
    return features
