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
from collections import deque

import numpy as np

from uvs.geometry import Intrinsics
from uvs.protocols import Frame
from uvs.ros.env import import_ros

COLOR = "color/image_raw"
COLOR_INFO = "color/camera_info"
DEPTH = "aligned_depth_to_color/image_raw"
DEPTH_INFO = "aligned_depth_to_color/camera_info"
log = logging.getLogger(__name__)

FRAME_BUFFER = 60  # frames kept on both ends of an image topic (2 s at 30 Hz)

IMAGE_BUFFER_BYTES = 1 << 24  # rospy's socket buffer: above a 640 x 480 image, or frames pile up


class StaleFrames(RuntimeError):
    """Camera frames stopped arriving."""


def _image(array: np.ndarray, encoding: str, stamp, frame_id: str):  # noqa: ANN001, ANN202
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


def depth_to_millimetres(depth: np.ndarray) -> np.ndarray:
    """Metres (NaN = none) to uint16 millimetres (0 = none), as realsense2_camera sends."""
    mm = np.nan_to_num(depth * 1000.0, nan=0.0, posinf=0.0, neginf=0.0)
    return np.clip(np.round(mm), 0, 65535).astype(np.uint16)


def millimetres_to_depth(mm: np.ndarray) -> np.ndarray:
    depth = mm.astype(np.float32) / np.float32(1000.0)
    depth[mm == 0] = np.nan
    return depth


def intrinsics_from_info(msg) -> Intrinsics:  # noqa: ANN001
    K = msg.K
    return Intrinsics(K[0], K[4], K[2], K[5], msg.width, msg.height)


class CameraPublisher:
    """Publishes frames on ``namespace``/{color,aligned_depth_to_color}/{image_raw,camera_info}."""

    def __init__(self, namespace: str = "/camera", frame_id: str = "camera"):
        rospy = self._rospy = import_ros("rospy")
        from sensor_msgs.msg import CameraInfo, Image

        ns = namespace.rstrip("/")
        self.frame_id = frame_id
        # images queue as many frames as a RosCamera keeps: a publisher thread starved on a
        # loaded machine delays frames rather than dropping them (the tracker then never sees
        # the region jump between two frames it was given)
        images = {"queue_size": FRAME_BUFFER}
        self._color = rospy.Publisher(f"{ns}/{COLOR}", Image, **images)
        self._color_info = rospy.Publisher(f"{ns}/{COLOR_INFO}", CameraInfo, queue_size=1)
        self._depth = rospy.Publisher(f"{ns}/{DEPTH}", Image, **images)
        self._depth_info = rospy.Publisher(f"{ns}/{DEPTH_INFO}", CameraInfo, queue_size=1)

    def publish(self, frame: Frame) -> None:
        stamp = self._rospy.Time.now()
        info = camera_info(frame.intrinsics, stamp, self.frame_id)
        self._color.publish(_image(frame.rgb, "rgb8", stamp, self.frame_id))
        self._color_info.publish(info)
        if frame.depth is not None:
            mm = depth_to_millimetres(frame.depth)
            self._depth.publish(_image(mm, "16UC1", stamp, self.frame_id))
            self._depth_info.publish(info)


class RosCamera:
    """A Camera reading realsense2_camera's topics: colour, aligned depth and camera_info.

    The last ``buffer`` colour frames (and depth images) are kept, so a consumer that falls
    behind can still take every frame in order (:meth:`next_frame`); :meth:`read` is the newest.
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
        # (arrival, message), oldest first
        self._colors: deque[tuple[float, object]] = deque(maxlen=buffer)
        self._depths: deque[tuple[float, object]] = deque(maxlen=buffer)
        self._info = None
        images = {"queue_size": buffer, "buff_size": IMAGE_BUFFER_BYTES}
        rospy.Subscriber(self.topic, Image, self._store(self._colors), **images)
        rospy.Subscriber(f"{ns}/{COLOR_INFO}", CameraInfo, self._on_info, queue_size=1)
        if depth:
            rospy.Subscriber(f"{ns}/{DEPTH}", Image, self._store(self._depths), **images)
        self._want_depth = depth
        with self._lock:
            if not self._lock.wait_for(self._ready, timeout):
                raise StaleFrames(f"no frames on {self.topic} within {timeout} s")
        self.intrinsics = intrinsics_from_info(self._info)

    def _store(self, frames: deque):  # noqa: ANN202
        def callback(msg) -> None:  # noqa: ANN001
            with self._lock:
                frames.append((time.monotonic(), msg))
                self._lock.notify_all()

        return callback

    def _on_info(self, msg) -> None:  # noqa: ANN001
        with self._lock:
            self._info = msg
            self._lock.notify_all()

    def _ready(self) -> bool:
        return (
            bool(self._colors)
            and self._info is not None
            and (bool(self._depths) or not self._want_depth)
        )

    def check(self) -> None:
        """Raise :class:`StaleFrames` if the newest frame is older than ``stale_after``."""
        with self._lock:
            arrived = self._colors[-1][0]
        age = time.monotonic() - arrived
        if age > self.stale_after:
            raise StaleFrames(
                f"the newest frame on {self.topic} is {age:.2f} s old (limit {self.stale_after} s)"
            )

    def newest_stamp(self) -> float:
        with self._lock:
            return self._colors[-1][1].header.stamp.to_sec()

    def next_frame(self, after: float | None, timeout: float) -> Frame | None:
        """The oldest kept frame stamped after ``after`` (None: the newest frame), waiting up to
        ``timeout`` s for one; None if none came."""

        def first() -> object | None:
            if after is None:
                return self._colors[-1][1]
            return next((m for _, m in self._colors if m.header.stamp.to_sec() > after), None)

        with self._lock:
            if not self._lock.wait_for(lambda: first() is not None, timeout):
                return None
            color = first()
            t = color.header.stamp.to_sec()
            full = len(self._colors) == self._colors.maxlen
            if after is not None and full and self._colors[0][1] is color:
                log.warning(
                    "%s: the consumer fell a whole buffer behind; frames were dropped", self.topic
                )
            depths = [d for _, d in self._depths]
            depth = min(depths, key=lambda d: abs(d.header.stamp.to_sec() - t), default=None)
        return self._frame(color, depth)

    def read(self) -> Frame:
        self.check()
        return self.next_frame(None, 0.0)

    def _frame(self, color, depth) -> Frame:  # noqa: ANN001 (sensor_msgs/Image)
        rgb = np.frombuffer(color.data, np.uint8).reshape(color.height, color.width, 3)
        if color.encoding == "bgr8":
            rgb = rgb[..., ::-1]
        metres = None
        if depth is not None:
            mm = np.frombuffer(depth.data, np.uint16).reshape(depth.height, depth.width)
            metres = millimetres_to_depth(mm)
        return Frame(
            rgb=rgb.copy(),
            depth=metres,
            stamp=color.header.stamp.to_sec(),
            intrinsics=self.intrinsics,
        )
