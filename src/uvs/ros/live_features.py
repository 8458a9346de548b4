"""A ROS camera's frames tracked as they arrive: :class:`LiveFeatures`, the UVS node's feature
source; each tracked point goes out on ``/uvs/tracked_point`` (geometry_msgs/PointStamped: x = u,
y = v in pixels, z = depth in metres, NaN without), as the seed's tracker publishes it.
"""

from __future__ import annotations

import logging
import threading
import time

import numpy as np

from uvs.features.depth import region_depth
from uvs.features.tracked import TrackedFeatures
from uvs.protocols import FeatureLost, Frame, Tracker, TrackState
from uvs.ros.camera_topics import RosCamera
from uvs.ros.env import import_ros
from uvs.sim.pacing import CLOCK_STALL

log = logging.getLogger(__name__)

POINT_TOPIC = "/uvs/tracked_point"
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
        over ``max_backlog`` s behind it (only the frame taken is copied out of the camera)."""
        newest = self.camera.newest_stamp()
        if not self.camera.frames_between(self._stamp, newest - self.max_backlog):
            return self.camera.next_frame(self._stamp, timeout=0.1)
        if self.skipped == 0:
            log.warning("the tracker fell behind %s: skipping to newer frames", self.camera.topic)
        self.skipped += self.camera.frames_between(self._stamp, newest)
        return self.camera.next_frame(None, 0.0)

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
        msg.point.z = (
            np.nan
            if frame.depth is None
            else region_depth(frame.depth, state.corners, seen=state.seen)
        )
        self._pub.publish(msg)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        if self.skipped:
            log.warning("the tracker skipped %d frames of %s", self.skipped, self.camera.topic)
