"""The UVS node's ROS side: a WAM over wam_node, an RGB-D camera over realsense2_camera's topics,
a tracker on every frame; :func:`connect` hands them to the run builder (``uvs.runs.build``),
which explores and servos as for every other run.

Every frame is tracked, in order, in a thread (:class:`LiveFeatures`) and each tracked point goes
out on ``/uvs/tracked_point`` (geometry_msgs/PointStamped: x = u, y = v in pixels, z = depth in
metres, NaN without), as the seed's tracker publishes it. Every ROS failure is a
:class:`~uvs.errors.Fault` (stale or malformed joint_states or frames, a hung or dead wam_node, no
task): during a run it ends the run with its reason, the arm stopped.

With ``gui`` the user picks the region and target in the task GUI on the camera topics
(:func:`uvs.interface.selection.pick_selection`), and the same window then shows the run
(:class:`GuiRun`).
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from uvs.control.records import StepRecord
from uvs.errors import Fault
from uvs.features.depth import region_depth
from uvs.features.task import Task
from uvs.features.tracked import TrackedFeatures
from uvs.interface.overlay import OverlayView, view_from
from uvs.protocols import Clock, FeatureLost, Frame, Tracker, TrackState
from uvs.robots import robot
from uvs.ros.camera_topics import RosCamera
from uvs.ros.env import check_master, import_ros, init_node
from uvs.ros.task import wait_for_task
from uvs.ros.wam_client import WamClient
from uvs.sim.pacing import CLOCK_STALL
from uvs.tracking import make_tracker

if TYPE_CHECKING:
    from uvs.interface.gui import TaskGUI

log = logging.getLogger(__name__)

POINT_TOPIC = "/uvs/tracked_point"
TARGET_TOPIC = "/uvs/tracked_target"  # a target region's tracked centre (GUI pick with ``t``)
# What stops the UVS node: while connecting the CLI reports it as one line; during a run it ends
# the run with its reason, the arm stopped.
STOPS = (Fault, FeatureLost)
SHOW = 0.02  # s of the arm's clock between two looks for a newly tracked frame in the GUI
POLL = 0.05  # s of wall time between two looks at the simulated clock while tracking catches up
MAX_BACKLOG = 0.25  # s of stamps a tracker may be behind the newest frame before it skips ahead


class LiveFeatures:
    """:class:`TrackedFeatures` of one ROS camera, tracked in a thread on every frame, in order.

    A tracker that falls a little behind (a busy moment) catches up on the camera's kept frames
    in order: between skipped frames the region moves further. One more than ``max_backlog`` s
    of stamps behind the newest frame (a machine too slow for the frame rate) skips to the
    newest (``skipped`` counts the frames it left out; a tracker that then loses the region
    re-detects it while the servo waits). :meth:`measure` waits until every frame that had
    arrived when it was called is tracked, so a measurement is as recent as the arm's state; a
    tracker more than ``camera.stale_after`` s behind (of ROS time on simulated time) is
    :class:`FeatureLost`.
    """

    def __init__(
        self,
        camera: RosCamera,
        tracker: Tracker,
        *,
        depth: bool,
        topic: str = POINT_TOPIC,
        max_backlog: float = MAX_BACKLOG,
    ):
        rospy = self._rospy = import_ros("rospy")
        from geometry_msgs.msg import PointStamped

        self.camera, self.max_backlog, self.skipped = camera, max_backlog, 0
        self.tracked = TrackedFeatures([camera.intrinsics], [tracker], depth=depth)
        self.layout, self.size = self.tracked.layout, self.tracked.size
        self._msg = PointStamped()
        self._pub = rospy.Publisher(topic, PointStamped, queue_size=1)
        self._lock = threading.Condition()  # notified on every tracked frame
        self._stamp = -np.inf  # of the newest frame handed to the tracker
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="uvs-tracking", daemon=True)

    def start(self, region: np.ndarray) -> None:
        """Start the tracker on ``region`` (a point or 4 corners) in the newest frame, then track
        every later frame in the thread."""
        frame = self.camera.read()
        self.tracked.initialize([frame], [region])
        self._stamp = frame.stamp
        self._thread.start()

    def measure(self) -> np.ndarray:
        self.camera.check()  # StaleFrames when the stream stopped
        camera, newest = self.camera, self.camera.newest_stamp()
        limit = camera.stale_after
        with self._lock:
            if camera.sim_time:  # ``limit`` of simulated time (it waits for frames to render)
                give_up = time.monotonic() + CLOCK_STALL
                while not self._lock.wait_for(lambda: self._stamp >= newest, POLL):
                    if camera.ros_time() - newest > limit or time.monotonic() > give_up:
                        raise self._behind(limit)
            elif not self._lock.wait_for(lambda: self._stamp >= newest, limit):
                raise self._behind(limit)
            return self.tracked.measure()

    def _behind(self, limit: float) -> FeatureLost:
        return FeatureLost(f"the tracker fell over {limit} s behind {self.camera.topic}")

    def _run(self) -> None:
        while not self._stop.is_set():
            frame = self._next()
            if frame is None:
                continue  # stale frames: ``measure`` raises StaleFrames
            with self._lock:
                try:
                    self.tracked.push(0, frame)
                except Exception as exc:  # a tracker that fails ends the run with the reason
                    log.debug("the tracker failed", exc_info=True)
                    self.tracked.fail(f"the tracker failed: {type(exc).__name__}: {exc}")
                self._stamp = frame.stamp
                frame, state = self.tracked.latest(0)
                self._lock.notify_all()
            self._publish(state, frame)

    def _next(self) -> Frame | None:
        """The next frame to track: the oldest untracked one, or the newest when the oldest is
        over ``max_backlog`` s behind it."""
        frame = self.camera.next_frame(self._stamp, timeout=0.1)
        if frame is None or self.camera.newest_stamp() - frame.stamp <= self.max_backlog:
            return frame
        newest = self.camera.next_frame(None, 0.0)
        skipped = self.camera.frames_between(self._stamp, newest.stamp)
        if self.skipped == 0:
            log.warning("the tracker fell behind %s: skipping to newer frames", self.camera.topic)
        self.skipped += skipped
        return newest

    def latest(self, newer_than: float | None, timeout: float) -> tuple[Frame, TrackState] | None:
        """The newest tracked frame and state once one is stamped after ``newer_than`` (None:
        any), waiting up to ``timeout`` s; None if none came."""

        def ready() -> bool:
            latest = self.tracked.latest(0)
            return latest is not None and (newer_than is None or latest[0].stamp > newer_than)

        with self._lock:
            if self._lock.wait_for(ready, timeout):
                return self.tracked.latest(0)
        return None

    def _publish(self, state: TrackState, frame: Frame) -> None:
        msg = self._msg
        msg.header.stamp = self._rospy.Time.from_sec(frame.stamp)
        msg.point.x, msg.point.y = (float(c) for c in state.center)
        msg.point.z = np.nan if frame.depth is None else region_depth(frame.depth, state.corners)
        self._pub.publish(msg)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        if self.skipped:
            log.warning("the tracker skipped %d frames of %s", self.skipped, self.camera.topic)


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
