"""The run's annotated overlay on a ROS 2 image topic (:class:`OverlayFrames` draws it), for
rqt_image_view / rviz2 on any machine: the shape of ROS 1's (:mod:`uvs.ros.overlay_topic`)."""

from __future__ import annotations

import numpy as np

from uvs.features.layout import FeatureLayout
from uvs.hardware.frame_topics import GuardedPublisher
from uvs.interface.overlay_frames import FRAME_ID, OVERLAY_TOPIC, OverlayFrames
from uvs.ros2.camera import image_message


def ros2_overlay(
    node,  # noqa: ANN001 (rclpy Node)
    layout: FeatureLayout,
    goal: np.ndarray | None = None,
    topic: str = OVERLAY_TOPIC,
) -> OverlayFrames:
    """:class:`OverlayFrames` published by ``node`` on ``topic`` (sensor_msgs/Image, rgb8),
    stamped as the camera frame; a frame handed over after the close is dropped."""
    from rclpy.time import Time
    from sensor_msgs.msg import Image
    from std_msgs.msg import Header

    pub = node.create_publisher(Image, topic, 2)
    guarded = GuardedPublisher(pub.publish, lambda: node.destroy_publisher(pub))

    def publish(image: np.ndarray, stamp: float) -> None:
        header = Header(stamp=Time(seconds=stamp).to_msg(), frame_id=FRAME_ID)
        guarded.publish(image_message(image, "rgb8", header))

    return OverlayFrames(layout, publish, goal, guarded.close)
