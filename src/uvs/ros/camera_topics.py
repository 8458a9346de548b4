"""RGB-D frames on ROS in realsense2_camera's names (``align_depth:=true``).

``CameraPublisher`` puts frames of any :class:`uvs.protocols.Camera` on those topics (the
simulated camera node); ``RosCamera`` is a Camera that reads them, so the real
realsense2_camera node works too.
Depth travels as 16UC1 millimetres (0 = no data) and is metres (NaN = no data) inside uvs.
"""

from __future__ import annotations

import logging
import threading
import time
import warnings
from collections import deque

import numpy as np

from uvs.errors import Fault
from uvs.geometry import Intrinsics
from uvs.hardware.messages import depth_metres, millimetres, same_intrinsics
from uvs.protocols import Frame
from uvs.ros import inputs
from uvs.ros.env import import_ros

COLOR = "color/image_raw"
COLOR_INFO = "color/camera_info"
DEPTH = "aligned_depth_to_color/image_raw"
DEPTH_INFO = "aligned_depth_to_color/camera_info"
log = logging.getLogger(__name__)

FRAME_BUFFER = 60  # frames kept on both ends of an image topic (2 s at 30 Hz)

IMAGE_BUFFER_BYTES = 1 << 24  # rospy's socket buffer: above a 640 x 480 image, or frames pile up


class StaleFrames(Fault):
    """Camera frames stopped arriving (or only malformed ones arrive)."""


def image_message(array: np.ndarray, encoding: str, stamp, frame_id: str):  # noqa: ANN001, ANN201
    """A sensor_msgs/Image of ``array`` (rows contiguous)."""
    from sensor_msgs.msg import Image

    msg = Image(height=array.shape[0], width=array.shape[1], encoding=encoding, is_bigendian=0)
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.step = array.strides[0]
    msg.data = np.ascontiguousarray(array).tobytes()
    return msg


def camera_info(intrinsics: Intrinsics, stamp, frame_id: str):  # noqa: ANN001, ANN202
    """sensor_msgs/CameraInfo of an undistorted pinhole camera."""
    from sensor_msgs.msg import CameraInfo

    i = intrinsics
    msg = CameraInfo(height=i.height, width=i.width, distortion_model="plumb_bob")
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.D = [0.0] * 5
    msg.K = [i.fx, 0.0, i.cx, 0.0, i.fy, i.cy, 0.0, 0.0, 1.0]
    msg.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.P = [i.fx, 0.0, i.cx, 0.0, 0.0, i.fy, i.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg


class CameraPublisher:
    """Publishes frames on ``namespace``/{color,aligned_depth_to_color}/{image_raw,camera_info}.

    Images queue up to ``queue`` frames (as many as a RosCamera keeps by default: a publisher
    thread starved on a loaded machine delays frames rather than dropping them, so the tracker
    never sees the region jump between two frames it was given); with ``queue=None``
    :meth:`publish` returns only once the images are written to every subscriber's connection
    (a simulation that waits for it never runs ahead of the frames its clients have).
    """

    def __init__(
        self, namespace: str = "/camera", frame_id: str = "camera", queue: int | None = FRAME_BUFFER
    ):
        rospy = self._rospy = import_ros("rospy")
        from sensor_msgs.msg import CameraInfo, Image

        ns = namespace.rstrip("/")
        self.frame_id = frame_id
        with warnings.catch_warnings():  # rospy warns of synchronous publication
            warnings.simplefilter("ignore", SyntaxWarning)
            self._color = rospy.Publisher(f"{ns}/{COLOR}", Image, queue_size=queue)
            self._depth = rospy.Publisher(f"{ns}/{DEPTH}", Image, queue_size=queue)
        self._color_info = rospy.Publisher(f"{ns}/{COLOR_INFO}", CameraInfo, queue_size=1)
        self._depth_info = rospy.Publisher(f"{ns}/{DEPTH_INFO}", CameraInfo, queue_size=1)

    def publish(self, frame: Frame, stamp: float | None = None) -> None:
        """Publish ``frame`` stamped ``stamp`` s of ROS time (None: now), e.g. the simulated
        instant it shows."""
        rospy = self._rospy
        stamp = rospy.Time.now() if stamp is None else rospy.Time.from_sec(stamp)
        info = camera_info(frame.intrinsics, stamp, self.frame_id)
        if frame.depth is not None:  # depth first: the colour image's arrival is the frame's
            mm = millimetres(frame.depth)
            self._depth.publish(image_message(mm, "16UC1", stamp, self.frame_id))
            self._depth_info.publish(info)
        self._color.publish(image_message(frame.rgb, "rgb8", stamp, self.frame_id))
        self._color_info.publish(info)


class RosCamera:
    """A Camera reading realsense2_camera's topics: colour, aligned depth and camera_info.

    The last ``buffer`` colour frames (and depth images) are kept, so a consumer that falls
    behind can still take every frame in order (:meth:`next_frame`); :meth:`read` is the newest.
    Images are kept from the first camera_info on; one whose encoding, bytes or size (that of the
    first camera_info) are wrong is refused (:mod:`uvs.ros.inputs`), as is a camera_info that
    differs from the first.

    A frame is stale ``stale_after`` s after it arrived, on the wall clock; on simulated time
    (``/use_sim_time``), ``stale_after`` s of ROS time after its stamp: a simulation waiting
    for its camera ages no frame, and the arm's clock watches the simulation itself
    (:class:`~uvs.sim.pacing.FollowedClock`).
    """

    def __init__(
        self,
        namespace: str = "/camera",
        *,
        depth: bool = True,
        timeout: float = 5.0,
        stale_after: float = 0.5,
        buffer: int = FRAME_BUFFER,
    ):
        rospy = import_ros("rospy")
        from sensor_msgs.msg import CameraInfo, Image

        ns = namespace.rstrip("/")
        self.topic, self.stale_after = f"{ns}/{COLOR}", stale_after
        self._lock = threading.Condition()
        # (arrival, stamp, pixels), oldest first
        self._colors: deque[tuple[float, float, np.ndarray]] = deque(maxlen=buffer)
        self._depths: deque[tuple[float, float, np.ndarray]] = deque(maxlen=buffer)
        self.intrinsics: Intrinsics | None = None
        self.refused = inputs.Refusals(ns)
        images = {"queue_size": buffer, "buff_size": IMAGE_BUFFER_BYTES}
        colors = self._store(self._colors, ("rgb8", "bgr8"))
        rospy.Subscriber(self.topic, Image, colors, **images)
        rospy.Subscriber(f"{ns}/{COLOR_INFO}", CameraInfo, self._on_info, queue_size=1)
        if depth:
            depths = self._store(self._depths, ("16UC1",))
            rospy.Subscriber(f"{ns}/{DEPTH}", Image, depths, **images)
        self._want_depth = depth
        self.sim_time = not rospy.rostime.is_wallclock()  # ages in ROS time since the stamps
        self.ros_time = rospy.get_time
        with self._lock:
            if not self._lock.wait_for(self._ready, timeout):
                raise StaleFrames(
                    f"no frames on {self.topic} within {timeout} s{self.refused.note()}"
                )

    def _store(self, frames: deque, encodings: tuple[str, ...]):  # noqa: ANN202
        def callback(msg) -> None:  # noqa: ANN001
            try:
                pixels = inputs.image(msg, encodings)
                size = self.intrinsics and (self.intrinsics.height, self.intrinsics.width)
                if size and pixels.shape[:2] != size:
                    raise inputs.Refused(f"a {pixels.shape[1]}x{pixels.shape[0]} image")
            except inputs.Refused as exc:
                self.refused(exc)
                return
            if self.intrinsics is None:
                return  # kept from the first camera_info on
            if msg.encoding == "bgr8":
                pixels = np.ascontiguousarray(pixels[..., ::-1])
            with self._lock:
                frames.append((time.monotonic(), msg.header.stamp.to_sec(), pixels))
                self._lock.notify_all()

        return callback

    def _on_info(self, msg) -> None:  # noqa: ANN001
        try:
            intrinsics = same_intrinsics(self.intrinsics, inputs.intrinsics(msg))
        except inputs.Refused as exc:
            self.refused(exc)
            return
        with self._lock:
            self.intrinsics = intrinsics
            self._lock.notify_all()

    def _ready(self) -> bool:
        return bool(self._colors) and (bool(self._depths) or not self._want_depth)

    def check(self) -> None:
        """Raise :class:`StaleFrames` if the newest frame is older than ``stale_after``."""
        with self._lock:
            arrived, stamp = self._colors[-1][:2]
        age = self.ros_time() - stamp if self.sim_time else time.monotonic() - arrived
        if age > self.stale_after:
            raise StaleFrames(
                f"the newest frame on {self.topic} is {age:.2f} s old (limit {self.stale_after} s)"
                + self.refused.note()
            )

    def newest_stamp(self) -> float:
        with self._lock:
            return self._colors[-1][1]

    def frames_between(self, after: float, until: float) -> int:
        """How many kept frames are stamped after ``after`` and before ``until``."""
        with self._lock:
            return sum(after < c[1] < until for c in self._colors)

    def next_frame(self, after: float | None, timeout: float) -> Frame | None:
        """The oldest kept frame stamped after ``after`` (None: the newest frame), waiting up to
        ``timeout`` s for one; None if none came."""

        def first() -> tuple[float, float, np.ndarray] | None:
            if after is None:
                return self._colors[-1]
            return next((c for c in self._colors if c[1] > after), None)

        with self._lock:
            if not self._lock.wait_for(lambda: first() is not None, timeout):
                return None
            color = first()
            t = color[1]
            full = len(self._colors) == self._colors.maxlen
            if after is not None and full and self._colors[0] is color:
                log.warning(
                    "%s: the consumer fell a whole buffer behind; frames were dropped", self.topic
                )
            depth = min(self._depths, key=lambda d: abs(d[1] - t), default=None)
        metres = None if depth is None else depth_metres(depth[2])
        return Frame(rgb=color[2].copy(), depth=metres, stamp=t, intrinsics=self.intrinsics)

    def read(self) -> Frame:
        self.check()
        return self.next_frame(None, 0.0)
