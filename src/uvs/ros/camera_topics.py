"""RGB-D frames on ROS in realsense2_camera's names (``align_depth:=true``).

``CameraPublisher`` puts frames of any :class:`uvs.protocols.Camera` on those topics (the
simulated camera node); ``RosCamera`` is a Camera that reads them, so the real
realsense2_camera node works too.
Depth travels as 16UC1 millimetres (0 = no data) and is metres (NaN = no data) inside uvs.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from uvs.features.live import StaleFrames, stamp_age
from uvs.geometry import Intrinsics
from uvs.hardware.frame_topics import COLOR, COLOR_INFO, DEPTH, FramePublisher
from uvs.hardware.handoff import FrameHandOff
from uvs.hardware.messages import same_intrinsics
from uvs.hardware.pairing import FramePairing
from uvs.protocols import Frame
from uvs.ros import inputs
from uvs.ros.env import import_ros
from uvs.safety.config import STALE_AFTER

NAMESPACE = "/camera"  # realsense2_camera's (ROS 1)

FRAME_BUFFER = 60  # frames kept on both ends of an image topic (2 s at 30 Hz)

IMAGE_BUFFER_BYTES = 1 << 24  # rospy's socket buffer: above a 640 x 480 image, or frames pile up

__all__ = ["CameraPublisher", "RosCamera", "StaleFrames"]


def image_message(array: np.ndarray, encoding: str, stamp: Any, frame_id: str) -> Any:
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


class CameraPublisher(FramePublisher):
    """Publishes frames on ``namespace``/{color,aligned_depth_to_color}/{image_raw,camera_info}
    (:class:`~uvs.hardware.frame_topics.FramePublisher`).

    Images queue up to ``queue`` frames (as many as a RosCamera keeps by default: a publisher
    thread starved on a loaded machine delays frames rather than dropping them, so the tracker
    never sees the region jump between two frames it was given); with ``queue=None``
    :meth:`publish` returns only once the images are written to every subscriber's connection
    (a simulation that waits for it never runs ahead of the frames its clients have).
    """

    def __init__(
        self, namespace: str = NAMESPACE, frame_id: str = "camera", queue: int | None = FRAME_BUFFER
    ) -> None:
        self._rospy, self._queue = import_ros("rospy"), queue
        super().__init__(namespace, frame_id)

    def _advertise(self, topic: str, image: bool) -> Any:
        from sensor_msgs.msg import CameraInfo, Image

        if not image:
            return self._rospy.Publisher(topic, CameraInfo, queue_size=1)
        with warnings.catch_warnings():  # rospy warns of synchronous publication
            warnings.simplefilter("ignore", SyntaxWarning)
            return self._rospy.Publisher(topic, Image, queue_size=self._queue)

    def _header(self, stamp: float | None) -> tuple[Any, float]:
        Time = self._rospy.Time
        when = Time.now() if stamp is None else Time.from_sec(stamp)
        return when, when.to_sec()

    def _image(self, array: np.ndarray, encoding: str, header: Any) -> Any:
        return image_message(array, encoding, header, self.frame_id)

    def _info(self, intrinsics: Intrinsics, header: Any) -> Any:
        return camera_info(intrinsics, header, self.frame_id)


class RosCamera:
    """A Camera reading realsense2_camera's topics: colour, aligned depth and camera_info
    (a :class:`uvs.features.live.LiveCamera`).

    A frame is a colour image and its depth image (:class:`~uvs.hardware.pairing.FramePairing`),
    kept (the newest, for :meth:`read`) and handed to each of ``listeners`` in the subscription's
    thread, in order (:class:`~uvs.hardware.handoff.FrameHandOff`); the subscriptions keep
    ``buffer`` images for their callbacks, which only decode and pair them. Images are kept
    from the first camera_info on; one whose encoding, bytes or size (that of the first
    camera_info) are wrong is refused (:mod:`uvs.ros.inputs`), as is a camera_info that differs
    from the first.

    A frame's age is ROS time now minus its stamp (``rospy.get_time``: simulated time on
    ``/use_sim_time``, else the system clock realsense2_camera stamps with), so every delay
    after the exposure, uvs's own included, counts against ``stale_after``.
    """

    def __init__(
        self,
        namespace: str = NAMESPACE,
        *,
        depth: bool = True,
        timeout: float = 5.0,
        stale_after: float = STALE_AFTER,
        buffer: int = FRAME_BUFFER,
    ) -> None:
        rospy = import_ros("rospy")
        from sensor_msgs.msg import CameraInfo, Image

        ns = namespace.rstrip("/")
        self.topic, self.stale_after = f"{ns}/{COLOR}", stale_after
        self.now: Callable[[], float] = rospy.get_time
        self.intrinsics: Intrinsics | None = None
        self._frames = FrameHandOff(lambda: self.intrinsics)
        self.listeners = self._frames.listeners
        self._pairing = FramePairing(self._frames, depth=depth, keep=buffer)
        self.refused = inputs.Refusals(ns)
        images = {"queue_size": buffer, "buff_size": IMAGE_BUFFER_BYTES}
        colors = self._images(self._pairing.color, ("rgb8", "bgr8"))
        rospy.Subscriber(self.topic, Image, colors, **images)
        rospy.Subscriber(f"{ns}/{COLOR_INFO}", CameraInfo, self._on_info, queue_size=1)
        if depth:
            depths = self._images(self._pairing.depth, ("16UC1",))
            rospy.Subscriber(f"{ns}/{DEPTH}", Image, depths, **images)
        if self._frames.after(-math.inf, timeout) is None:
            raise StaleFrames(f"no frames on {self.topic} within {timeout} s{self.refused.note()}")

    def _images(self, pair: Callable[[float, np.ndarray], None], encodings: tuple[str, ...]):  # noqa: ANN202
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
            pair(msg.header.stamp.to_sec(), pixels)

        return callback

    def _on_info(self, msg) -> None:  # noqa: ANN001
        try:
            intrinsics = same_intrinsics(self.intrinsics, inputs.intrinsics(msg))
        except inputs.Refused as exc:
            self.refused(exc)
            return
        self.intrinsics = intrinsics

    def check(self) -> None:
        """:class:`StaleFrames` if the newest frame is stamped over ``stale_after`` s ago."""
        stamp_age(self, self._frames.frame.stamp, self.refused.note())

    def read(self) -> Frame:
        self.check()
        return self._frames.frame
