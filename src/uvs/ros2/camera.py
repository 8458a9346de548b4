"""RGB-D frames on realsense2_camera's ROS 2 topics (``align_depth.enable:=true``).

The ROS 2 wrapper puts a camera named ``camera`` in namespace ``camera``: colour on
``/camera/camera/color/image_raw``, aligned depth (16UC1 millimetres, 0 = none) on
``/camera/camera/aligned_depth_to_color/image_raw``, each with its ``camera_info``.
:class:`CameraPublisher` serves frames of any :class:`uvs.protocols.Camera` there (the simulated
RealSense); :class:`Ros2Camera` is a Camera reading them, so the real node works too.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from collections.abc import Callable

import numpy as np

from uvs.errors import Fault
from uvs.geometry import Intrinsics
from uvs.hardware.messages import millimetres, same_intrinsics
from uvs.protocols import Frame
from uvs.ros2 import inputs
from uvs.ros2.polled import Polled

log = logging.getLogger(__name__)

NAMESPACE = "/camera/camera"
COLOR, COLOR_INFO = "color/image_raw", "color/camera_info"
DEPTH, DEPTH_INFO = "aligned_depth_to_color/image_raw", "aligned_depth_to_color/camera_info"
# images a publisher keeps for its subscribers (2 s at 30 Hz), and colour and depth images
# waiting for their pair
QUEUE = 60
# images a subscriber keeps (0.27 s at 30 Hz): a tracker a little behind catches up in order, one
# further behind gets newer frames (the older are dropped), so the frames it measures stay
# current (as the ROS 1 node's, uvs.ros.live_features)
BACKLOG = 8
PAIRING = 0.02  # s: colour and depth with stamps this close are one frame

FrameListener = Callable[[Frame], None]


class StaleFrames(Fault):
    """Camera frames stopped arriving (or only refused ones arrive)."""


def seconds(stamp) -> float:  # noqa: ANN001 (builtin_interfaces/Time)
    return stamp.sec + stamp.nanosec * 1e-9


def image_message(array: np.ndarray, encoding: str, header):  # noqa: ANN001, ANN201
    """A sensor_msgs/Image of ``array`` (rows contiguous) with ``header``."""
    from sensor_msgs.msg import Image

    array = np.ascontiguousarray(array)
    msg = Image(header=header, height=array.shape[0], width=array.shape[1], encoding=encoding)
    msg.step = array.strides[0]
    msg.data = array.tobytes()
    return msg


def camera_info(intrinsics: Intrinsics, header):  # noqa: ANN001, ANN201
    """sensor_msgs/CameraInfo of an undistorted pinhole camera."""
    from sensor_msgs.msg import CameraInfo

    i = intrinsics
    return CameraInfo(
        header=header,
        height=i.height,
        width=i.width,
        distortion_model="plumb_bob",
        d=[0.0] * 5,
        k=[i.fx, 0.0, i.cx, 0.0, i.fy, i.cy, 0.0, 0.0, 1.0],
        r=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p=[i.fx, 0.0, i.cx, 0.0, 0.0, i.fy, i.cy, 0.0, 0.0, 0.0, 1.0, 0.0],
    )


class CameraPublisher:
    """Publishes frames on ``namespace``/{color,aligned_depth_to_color}/{image_raw,camera_info},
    stamped with the node's clock at publication or the stamp given."""

    def __init__(
        self, node, namespace: str = NAMESPACE, frame_id: str = "camera_color_optical_frame"
    ):  # noqa: ANN001, E501
        from sensor_msgs.msg import CameraInfo, Image

        ns = namespace.rstrip("/")
        self.node, self.frame_id = node, frame_id
        self._color = node.create_publisher(Image, f"{ns}/{COLOR}", QUEUE)
        self._color_info = node.create_publisher(CameraInfo, f"{ns}/{COLOR_INFO}", QUEUE)
        self._depth = node.create_publisher(Image, f"{ns}/{DEPTH}", QUEUE)
        self._depth_info = node.create_publisher(CameraInfo, f"{ns}/{DEPTH_INFO}", QUEUE)

    def publish(self, frame: Frame, stamp: float | None = None) -> float:
        """Publish ``frame`` stamped ``stamp`` s of ROS time (None: the node's clock now, e.g.
        the simulated instant it shows); returns the stamp (s)."""
        from builtin_interfaces.msg import Time
        from std_msgs.msg import Header

        if stamp is None:
            when = self.node.get_clock().now().to_msg()
        else:
            ns = round(stamp * 1e9)
            when = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        header = Header(stamp=when, frame_id=self.frame_id)
        info = camera_info(frame.intrinsics, header)
        if frame.depth is not None:  # depth first: a colour image completes a frame
            self._depth_info.publish(info)
            self._depth.publish(image_message(millimetres(frame.depth), "16UC1", header))
        self._color_info.publish(info)
        self._color.publish(image_message(frame.rgb, "rgb8", header))
        return seconds(header.stamp)


class Ros2Camera:
    """A Camera on realsense2_camera's ROS 2 topics: colour, aligned depth and camera_info.

    A frame is a colour image and the depth image stamped within :data:`PAIRING` s of it
    (whichever comes second completes it; frames complete in order); it is kept (the newest,
    for :meth:`read`) and handed to each listener in the subscription's thread, in order.
    Images are taken from the first camera_info on; one whose encoding, bytes or size are wrong
    is refused, as is a camera_info that differs from the first (the newest camera_info is taken
    with each image, not handed to a callback: :class:`~uvs.ros2.polled.Polled`). Frames are
    stamped with their header's time (s). A frame is stale ``stale_after`` s after it arrived
    (wall clock); on a node with ``use_sim_time``, ``stale_after`` s of the node's ROS time after
    its stamp (a simulation waiting for its camera ages no frame; the arm's clock watches the
    simulation).
    """

    def __init__(
        self,
        node,  # noqa: ANN001 (a spinning rclpy Node)
        namespace: str = NAMESPACE,
        *,
        depth: bool = True,
        timeout: float = 5.0,
        stale_after: float = 0.5,
    ):
        from sensor_msgs.msg import CameraInfo, Image

        ns = namespace.rstrip("/")
        self.node, self.topic, self.stale_after = node, f"{ns}/{COLOR}", stale_after
        self.intrinsics: Intrinsics | None = None
        self.refused = inputs.Refusals(ns)
        self.listeners: list[FrameListener] = []
        self._lock = threading.Condition()
        self._frame: Frame | None = None
        self._arrived = -np.inf  # monotonic time of the newest frame
        self._sim_time = bool(node.get_parameter("use_sim_time").value)
        # (stamp, pixels), oldest first: colour images waiting for their depth, depth images
        self._colors: deque[tuple[float, np.ndarray]] = deque(maxlen=QUEUE)
        self._depths: deque[tuple[float, np.ndarray]] = deque(maxlen=QUEUE)
        self.unpaired = 0  # colour images dropped without a depth image
        self._want_depth = depth
        self._info = Polled(node, CameraInfo, f"{ns}/{COLOR_INFO}")
        self._subs = [node.create_subscription(Image, self.topic, self._on_color, BACKLOG)]
        if depth:
            self._subs.append(
                node.create_subscription(Image, f"{ns}/{DEPTH}", self._on_depth, BACKLOG)
            )
        with self._lock:
            if not self._lock.wait_for(lambda: self._frame is not None, timeout):
                self.close()
                raise StaleFrames(
                    f"no frames on {self.topic} within {timeout} s{self.refused.note()}"
                )

    def _pixels(self, msg, encodings: tuple[str, ...]) -> np.ndarray | None:  # noqa: ANN001
        self._take_info()
        try:
            if self.intrinsics is None:
                return None  # taken from the first camera_info on
            pixels = inputs.image(msg, encodings)
            size = (self.intrinsics.height, self.intrinsics.width)
            if pixels.shape[:2] != size:
                raise inputs.Refused(f"a {pixels.shape[1]}x{pixels.shape[0]} image, not {size}")
        except inputs.Refused as exc:
            self.refused(exc)
            return None
        return pixels

    def _on_color(self, msg) -> None:  # noqa: ANN001
        pixels = self._pixels(msg, ("rgb8", "bgr8"))
        if pixels is None:
            return
        if msg.encoding == "bgr8":
            pixels = np.ascontiguousarray(pixels[..., ::-1])
        self._colors.append((seconds(msg.header.stamp), pixels))
        self._complete()

    def _on_depth(self, msg) -> None:  # noqa: ANN001
        pixels = self._pixels(msg, ("16UC1", "32FC1"))
        if pixels is not None:
            self._depths.append((seconds(msg.header.stamp), pixels))
            self._complete()

    def _complete(self) -> None:
        """Make frames of the waiting colour images, oldest first, as their depth arrives (one
        whose depth never comes, a newer depth being here, is dropped)."""
        while self._colors:
            stamp, rgb = self._colors[0]
            metres = None
            if self._want_depth:
                depth = next((d for d in self._depths if abs(d[0] - stamp) <= PAIRING), None)
                if depth is None:
                    if self._depths and self._depths[-1][0] > stamp + PAIRING:
                        self._colors.popleft()
                        self.unpaired += 1
                        continue
                    return
                while self._depths[0] is not depth:
                    self._depths.popleft()
                metres = inputs.depth_metres(depth[1])
            self._colors.popleft()
            frame = Frame(rgb=rgb, depth=metres, stamp=stamp, intrinsics=self.intrinsics)
            with self._lock:
                self._frame, self._arrived = frame, time.monotonic()
                self._lock.notify_all()
            for listener in self.listeners:
                listener(frame)

    def _take_info(self) -> None:
        """Take the newest camera_info, if one arrived since the last (refused: it differs from
        the first)."""
        taken = self._info.take()
        if taken is None:
            return
        try:
            intrinsics = same_intrinsics(self.intrinsics, inputs.intrinsics(taken[0]))
        except inputs.Refused as exc:
            self.refused(exc)
            return
        self.intrinsics = intrinsics

    def check(self) -> None:
        """:class:`StaleFrames` if the newest frame is over ``stale_after`` s old."""
        if self._sim_time:
            age = self.node.get_clock().now().nanoseconds * 1e-9 - self._frame.stamp
        else:
            age = time.monotonic() - self._arrived
        if age > self.stale_after:
            raise StaleFrames(
                f"the newest frame on {self.topic} is {age:.2f} s old "
                f"(limit {self.stale_after} s){self.refused.note()}"
            )

    def next_frame(self, after: float, timeout: float) -> Frame | None:
        """The newest frame once one is stamped after ``after``, waiting up to ``timeout`` s."""
        with self._lock:
            if self._lock.wait_for(lambda: self._frame.stamp > after, timeout):
                return self._frame
        return None

    def read(self) -> Frame:
        self.check()
        return self._frame

    def close(self) -> None:
        for sub in self._subs:
            self.node.destroy_subscription(sub)
        self._subs.clear()
        self._info.close()
