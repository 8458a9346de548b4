"""Image topics the same way on ROS 1 and ROS 2.

realsense2_camera's topics (``align_depth``) have the same names on both, and a frame goes out on
them one way (:class:`FramePublisher`): depth first (on the receiving side a colour image
completes a frame), each image after its camera_info (the receiving cameras take images from the
first camera_info on), depth as 16UC1 millimetres (0 = no data). An image stream published from
one thread and closed from another (the run's overlay) goes through a :class:`GuardedPublisher`.
"""

from __future__ import annotations

import threading
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

import numpy as np

from uvs.geometry import Intrinsics
from uvs.hardware.messages import millimetres
from uvs.protocols import Frame

COLOR, COLOR_INFO = "color/image_raw", "color/camera_info"
DEPTH, DEPTH_INFO = "aligned_depth_to_color/image_raw", "aligned_depth_to_color/camera_info"


class FramePublisher(ABC):
    """Publishes frames on ``namespace``/{color,aligned_depth_to_color}/{image_raw,camera_info}
    in ``frame_id``; a transport (ROS 1, ROS 2) gives the publishers and the messages."""

    def __init__(self, namespace: str, frame_id: str) -> None:
        ns = namespace.rstrip("/")
        self.frame_id = frame_id
        self._topics = {
            name: self._advertise(f"{ns}/{name}", image=name in (COLOR, DEPTH))
            for name in (COLOR, COLOR_INFO, DEPTH, DEPTH_INFO)
        }

    @abstractmethod
    def _advertise(self, topic: str, image: bool) -> Any:
        """A publisher of sensor_msgs/Image (``image``) or sensor_msgs/CameraInfo on ``topic``."""

    @abstractmethod
    def _header(self, stamp: float | None) -> tuple[Any, float]:
        """The messages' stamp (or header) for ``stamp`` s of ROS time (None: now), and its s."""

    @abstractmethod
    def _image(self, array: np.ndarray, encoding: str, header: Any) -> Any:
        """A sensor_msgs/Image of ``array``."""

    @abstractmethod
    def _info(self, intrinsics: Intrinsics, header: Any) -> Any:
        """A sensor_msgs/CameraInfo of ``intrinsics``."""

    def publish(self, frame: Frame, stamp: float | None = None) -> float:
        """Publish ``frame`` stamped ``stamp`` s of ROS time (None: now; e.g. the simulated
        instant it shows); returns the stamp (s)."""
        header, seconds = self._header(stamp)
        info = self._info(frame.intrinsics, header)
        if frame.depth is not None:
            self._topics[DEPTH_INFO].publish(info)
            self._topics[DEPTH].publish(self._image(millimetres(frame.depth), "16UC1", header))
        self._topics[COLOR_INFO].publish(info)
        self._topics[COLOR].publish(self._image(frame.rgb, "rgb8", header))
        return seconds


class GuardedPublisher:
    """``publish`` and ``close`` of one publisher, one at a time: a message handed over after
    the close is dropped (publishing on an unregistered or destroyed publisher raises, e.g.
    rclpy's ``InvalidHandle`` when the tracking thread hands over a frame at shutdown)."""

    def __init__(self, publish: Callable[[Any], None], close: Callable[[], None]) -> None:
        self._publish, self._close = publish, close
        self._lock = threading.Lock()
        self._open = True

    def publish(self, message: Any) -> None:
        with self._lock:
            if self._open:
                self._publish(message)

    def close(self) -> None:
        with self._lock:
            if self._open:
                self._open = False
                self._close()
