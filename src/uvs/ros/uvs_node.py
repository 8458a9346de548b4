"""The UVS node: a WAM over wam_node, an RGB-D camera over realsense2_camera's topics, a tracker,
exploratory Jacobian and the servo (velocity mode by default), all on ROS.

Frames are tracked as they arrive (a thread waits on the colour topic) and each tracked point goes
out on ``/uvs/tracked_point`` (geometry_msgs/PointStamped: x = u, y = v in pixels, z = depth in
metres, NaN without), as the seed's tracker publishes it. Stale joint_states
(:class:`~uvs.ros.wam_client.StaleData`) or frames (:class:`~uvs.protocols.FeatureLost`) stop the
arm and say why.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from uvs.control.jacobian import explore_jacobian
from uvs.control.records import Observer
from uvs.control.servo import Servo, ServoConfig, ServoResult
from uvs.control.vision import TrackedFeatures, region_depth
from uvs.protocols import FeatureLost, Frame, TrackState
from uvs.robots import RobotDescription
from uvs.ros.camera_topics import RosCamera, StaleFrames
from uvs.ros.env import check_master, import_ros
from uvs.ros.task import Task, wait_for_task
from uvs.ros.wam_client import StaleData, WamClient
from uvs.tracking import make_tracker

log = logging.getLogger(__name__)

POINT_TOPIC = "/uvs/tracked_point"
# Why a run can stop before the servo ends it itself: the CLI reports these as one line.
STOPS = (StaleData, StaleFrames, FeatureLost, TimeoutError)


class LiveFeatures:
    """:class:`TrackedFeatures` of one ROS camera, tracked on every new frame in a thread."""

    def __init__(self, tracked: TrackedFeatures, camera: RosCamera, topic: str = POINT_TOPIC):
        rospy = self._rospy = import_ros("rospy")
        from geometry_msgs.msg import PointStamped

        self.tracked, self.camera = tracked, camera
        self.layout, self.size = tracked.layout, tracked.size
        self._msg = PointStamped()
        self._pub = rospy.Publisher(topic, PointStamped, queue_size=1)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="uvs-tracking", daemon=True)
        self._thread.start()

    def measure(self) -> np.ndarray:
        with self._lock:
            return self.tracked.measure()

    def _run(self) -> None:
        stamp = None
        while not self._stop.is_set():
            newer = self.camera.wait_for_frame(stamp, timeout=0.1)
            if newer is None:
                continue  # stale frames: ``measure`` raises FeatureLost through the camera
            stamp = newer
            with self._lock:
                self.tracked.poll()
                state, frame = self.tracked.states[0], self.tracked.frames[0]
            self._publish(state, frame)

    def _publish(self, state: TrackState, frame: Frame) -> None:
        msg = self._msg
        msg.header.stamp = self._rospy.Time.from_sec(frame.stamp)
        msg.point.x, msg.point.y = (float(c) for c in state.center)
        msg.point.z = np.nan if frame.depth is None else region_depth(frame.depth, state.corners)
        self._pub.publish(msg)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)


@dataclass(frozen=True)
class UvsSettings:
    """Where the robot and camera are, what to track, and the servo's choices."""

    robot: RobotDescription
    joints: tuple[int, ...] = (0, 1, 3)
    wam_namespace: str = "/wam"
    camera_namespace: str = "/camera"
    tracker: str = "esm"
    depth: bool = True
    task: Task | None = None  # None: the simulated system's pick (uvs.ros.task.TASK_TOPIC)
    servo: ServoConfig = field(default_factory=ServoConfig)
    delta: float = 0.15  # exploratory motion (rad)
    stale_after: float = 0.5  # s
    connect_timeout: float = 20.0  # s


@dataclass
class UvsSession:
    """A connected UVS node: the arm, the live features of the task's region and the goal."""

    settings: UvsSettings
    arm: WamClient
    features: LiveFeatures
    goal: np.ndarray

    def run(self, observers: Sequence[Observer] = ()) -> ServoResult:
        """Explore the Jacobian, then servo to the goal (the arm is stopped in every case)."""
        s = self.settings
        try:
            J0 = explore_jacobian(self.arm, self.features, s.delta)
            log.info("initial Jacobian %s", J0.tolist())
            servo = Servo(self.arm, self.features, self.features.layout, s.servo, observers)
            return servo.run(self.goal, J0)
        finally:
            self.arm.stop()

    def close(self) -> None:
        self.features.close()
        self.arm.close()


def connect(settings: UvsSettings, node_name: str = "uvs_servo") -> UvsSession:
    """Join the master, reach the arm and the camera, start the tracker on the task's region.

    Raises one of :data:`STOPS` when something does not answer in time.
    """
    s = settings
    check_master()
    rospy = import_ros("rospy")
    if not rospy.core.is_initialized():
        rospy.init_node(node_name, disable_signals=True)
    arm = WamClient(
        s.robot,
        s.joints,
        namespace=s.wam_namespace,
        stale_after=s.stale_after,
        connect_timeout=s.connect_timeout,
    )
    try:
        camera = RosCamera(
            s.camera_namespace, depth=s.depth, timeout=s.connect_timeout, stale_after=s.stale_after
        )
        task = s.task or wait_for_task(timeout=s.connect_timeout)
        tracked = TrackedFeatures([camera], [make_tracker(s.tracker)], depth=s.depth)
        goal = tracked.layout.check_target(task.target, "target")
        tracked.initialize([task.region])
    except BaseException:
        arm.close()
        raise
    log.info("tracking %s with %s; goal %s", task.region.tolist(), s.tracker, goal.tolist())
    return UvsSession(s, arm, LiveFeatures(tracked, camera), goal)


def run_uvs(
    settings: UvsSettings, observers: Sequence[Observer] = (), node_name: str = "uvs_servo"
) -> ServoResult:
    """:func:`connect`, then :meth:`UvsSession.run`; everything is released afterwards."""
    session = connect(settings, node_name)
    try:
        return session.run(observers)
    finally:
        session.close()
