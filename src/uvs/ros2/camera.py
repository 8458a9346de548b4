"""RGB-D frames on realsense2_camera's ROS 2 topics (``align_depth.enable:=true``).

The ROS 2 wrapper puts a camera named ``camera`` in namespace ``camera``: colour on
``/camera/camera/color/image_raw``, aligned depth (16UC1 millimetres, 0 = none) on
``/camera/camera/aligned_depth_to_color/image_raw``, each with its ``camera_info``.
:class:`CameraPublisher` serves frames of any :class:`uvs.protocols.Camera` there (the simulated
RealSense); :class:`Ros2Camera` is a Camera reading them, so the real node works too.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from uvs.features.live import StaleFrames, stamp_age
from uvs.geometry import Intrinsics
from uvs.hardware.frame_topics import COLOR, COLOR_INFO, DEPTH, FramePublisher
from uvs.hardware.handoff import FrameHandOff
from uvs.hardware.messages import same_intrinsics
from uvs.hardware.pairing import FramePairing
from uvs.protocols import Frame
from uvs.ros2 import inputs
from uvs.ros2.polled import Polled
from uvs.safety.config import STALE_AFTER

__all__ = ["CameraPublisher", "Ros2Camera", "StaleFrames"]

log = logging.getLogger(__name__)

NAMESPACE = "/camera/camera"
QUEUE = 60  # images a publisher keeps for its subscribers (2 s at 30 Hz)
# images a subscriber keeps (1 s at 30 Hz) for its callback, which only decodes, pairs and hands
# them on (uvs.features.live tracks them in a thread of its own): only a subscription thread
# starved that long loses one
BACKLOG = 30
RELIABILITY = ("reliable", "best_effort")


def seconds(stamp) -> float:  # noqa: ANN001 (builtin_interfaces/Time)
    return stamp.sec + stamp.nanosec * 1e-9


def image_message(array: np.ndarray, encoding: str, header: Any) -> Any:
    """A sensor_msgs/Image of ``array`` (rows contiguous) with ``header``."""
    from sensor_msgs.msg import Image

    array = np.ascontiguousarray(array)
    msg = Image(header=header, height=array.shape[0], width=array.shape[1], encoding=encoding)
    msg.step = array.strides[0]
    msg.data = array.tobytes()
    return msg


def camera_info(intrinsics: Intrinsics, header: Any) -> Any:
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


def image_qos(reliability: str = "best_effort") -> Any:
    """Images' QoS: "best_effort" realsense2_camera's ``SENSOR_DATA`` (depth 5, volatile), or
    "reliable" (depth :data:`QUEUE`, volatile)."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

    if reliability not in RELIABILITY:
        raise ValueError(f"image reliability {reliability!r}: one of {', '.join(RELIABILITY)}")
    if reliability == "best_effort":
        return qos_profile_sensor_data
    return QoSProfile(depth=QUEUE, reliability=ReliabilityPolicy.RELIABLE)


def subscription_qos() -> Any:
    """Best-effort, volatile, depth :data:`BACKLOG`: hears reliable and best-effort
    publishers."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=BACKLOG, reliability=ReliabilityPolicy.BEST_EFFORT)


class CameraPublisher(FramePublisher):
    """Publishes frames on ``namespace``/{color,aligned_depth_to_color}/{image_raw,camera_info}
    (:class:`~uvs.hardware.frame_topics.FramePublisher`), stamped with the node's clock at
    publication or the stamp given; images ``reliability`` (:func:`image_qos`), camera_info
    reliable."""

    def __init__(
        self,
        node,  # noqa: ANN001 (rclpy Node)
        namespace: str = NAMESPACE,
        frame_id: str = "camera_color_optical_frame",
        *,
        reliability: str = "reliable",
    ) -> None:
        self.node, self._images = node, image_qos(reliability)
        super().__init__(namespace, frame_id)

    def _advertise(self, topic: str, image: bool) -> Any:
        from sensor_msgs.msg import CameraInfo, Image

        if image:
            return self.node.create_publisher(Image, topic, self._images)
        return self.node.create_publisher(CameraInfo, topic, QUEUE)

    def _header(self, stamp: float | None) -> tuple[Any, float]:
        from builtin_interfaces.msg import Time
        from std_msgs.msg import Header

        if stamp is None:
            when = self.node.get_clock().now().to_msg()
        else:
            ns = round(stamp * 1e9)
            when = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        return Header(stamp=when, frame_id=self.frame_id), seconds(when)

    def _image(self, array: np.ndarray, encoding: str, header: Any) -> Any:
        return image_message(array, encoding, header)

    def _info(self, intrinsics: Intrinsics, header: Any) -> Any:
        return camera_info(intrinsics, header)


class Ros2Camera:
    """A Camera on realsense2_camera's ROS 2 topics: colour, aligned depth and camera_info
    (a :class:`uvs.features.live.LiveCamera`).

    Images are subscribed best-effort (:func:`subscription_qos`); a frame is a colour image and
    its depth image (:class:`~uvs.hardware.pairing.FramePairing`), kept (the newest, for
    :meth:`read`) and handed to each of ``listeners`` in the subscription's thread, in order
    (:class:`~uvs.hardware.handoff.FrameHandOff`).
    Images are taken from the first camera_info on; one whose encoding, bytes or size are wrong
    is refused, as is a camera_info that differs from the first (the newest camera_info is taken
    with each image, kept by :class:`~uvs.ros2.polled.Polled`, not decoded per message). Frames are
    stamped with their header's time (s); a frame's age is the node clock's now minus its stamp
    (ROS time on ``use_sim_time``, else the system clock realsense2_camera stamps with), so every
    delay after the exposure, uvs's own included, counts against ``stale_after``.
    """

    def __init__(
        self,
        node,  # noqa: ANN001 (a spinning rclpy Node)
        namespace: str = NAMESPACE,
        *,
        depth: bool = True,
        timeout: float = 5.0,
        stale_after: float = STALE_AFTER,
    ) -> None:
        from sensor_msgs.msg import CameraInfo, Image

        ns = namespace.rstrip("/")
        self.node, self.topic, self.stale_after = node, f"{ns}/{COLOR}", stale_after
        self.intrinsics: Intrinsics | None = None
        self.refused = inputs.Refusals(ns)
        self._frames = FrameHandOff(lambda: self.intrinsics)
        self.listeners = self._frames.listeners
        self._pairing = FramePairing(self._frames, depth=depth)
        self._info = Polled(node, CameraInfo, f"{ns}/{COLOR_INFO}")
        qos = subscription_qos()
        self._subs = [node.create_subscription(Image, self.topic, self._on_color, qos)]
        if depth:
            self._subs.append(node.create_subscription(Image, f"{ns}/{DEPTH}", self._on_depth, qos))
        if self._frames.after(-math.inf, timeout) is None:
            self.close()
            raise StaleFrames(f"no frames on {self.topic} within {timeout} s{self.refused.note()}")

    def now(self) -> float:
        """The node clock's time (s): ROS time on ``use_sim_time``, else the system clock."""
        return self.node.get_clock().now().nanoseconds * 1e-9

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
        self._pairing.color(seconds(msg.header.stamp), pixels)

    def _on_depth(self, msg) -> None:  # noqa: ANN001
        pixels = self._pixels(msg, ("16UC1", "32FC1"))
        if pixels is not None:
            self._pairing.depth(seconds(msg.header.stamp), pixels)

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

    def check(self, ahead: float = 0.0) -> float:
        """:class:`StaleFrames` if the newest frame is stamped over ``stale_after`` s ago, or
        will be in ``ahead`` s (a watch of :class:`~uvs.ros2.arm.Ros2Arm`: its stopping time);
        else when it goes stale (s, node clock)."""
        stamp = self._frames.frame.stamp
        stamp_age(self, stamp, self.refused.note(), ahead)
        return stamp + self.stale_after

    def next_frame(self, after: float, timeout: float) -> Frame | None:
        """The newest frame once one is stamped after ``after``, waiting up to ``timeout`` s."""
        return self._frames.after(after, timeout)

    def read(self) -> Frame:
        self.check()
        return self._frames.frame

    def close(self) -> None:
        for sub in self._subs:
            self.node.destroy_subscription(sub)
        self._subs.clear()
        self._info.close()
