"""The run's annotated overlay as a stream of images, for any middleware to carry.

:class:`OverlayFrames` is a frame listener and servo observer like the run video
(:class:`~uvs.interface.run_video.VideoRecorder`, whose views it draws): every tracked frame of
camera 0, with the overlay, is handed to a ``publish(image, stamp)`` callable. Both ROS adapters
publish it as ``sensor_msgs/Image`` (rgb8) on :data:`OVERLAY_TOPIC`, stamped as the camera
frame (``uvs.ros.overlay_topic``, ``uvs.ros2.node``), for rqt_image_view / rviz on any machine.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from uvs.features.layout import FeatureLayout
from uvs.interface.run_video import VideoRecorder
from uvs.protocols import Frame

OVERLAY_TOPIC = "/uvs/overlay/image_raw"
FRAME_ID = "camera_color_optical_frame"  # realsense2_camera's colour frame

Publish = Callable[[np.ndarray, float], None]  # (RGB image, camera stamp in s)


class OverlayFrames(VideoRecorder):
    """Hands camera 0's tracked frames, with the overlay, to ``publish`` (no file is written);
    :meth:`close` calls ``on_close``."""

    def __init__(
        self,
        layout: FeatureLayout,
        publish: Publish,
        goal: np.ndarray | None = None,
        on_close: Callable[[], None] = lambda: None,
    ) -> None:
        super().__init__(path=".", layout=layout, goal=goal)
        self.publish, self.on_close, self.published = publish, on_close, 0

    def _emit(self, frame: Frame, image: np.ndarray, repeat: int) -> None:
        """Publish ``image`` once, stamped as its camera frame (a stream needs no hold)."""
        self.publish(image, frame.stamp)
        self.published += 1

    def close(self, gif: None = None) -> None:
        self.on_close()
