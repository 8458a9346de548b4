"""The run's annotated overlay on a ROS 1 image topic (:class:`OverlayFrames` draws it), for
rqt_image_view / rviz on any machine; no OpenCV window is needed on the robot PC. ROS 2's is
:mod:`uvs.ros2.overlay_topic`, the same shape."""

from __future__ import annotations

import numpy as np

from uvs.features.layout import FeatureLayout
from uvs.hardware.frame_topics import GuardedPublisher
from uvs.interface.overlay_frames import FRAME_ID, OVERLAY_TOPIC, OverlayFrames
from uvs.ros.camera_topics import image_message
from uvs.ros.env import import_ros


def ros1_overlay(
    layout: FeatureLayout, goal: np.ndarray | None = None, topic: str = OVERLAY_TOPIC
) -> OverlayFrames:
    """:class:`OverlayFrames` published on the ROS 1 ``topic`` (sensor_msgs/Image, rgb8),
    stamped as the camera frame; a frame handed over after the close is dropped."""
    rospy = import_ros("rospy")
    from sensor_msgs.msg import Image

    pub = rospy.Publisher(topic, Image, queue_size=2)
    guarded = GuardedPublisher(pub.publish, pub.unregister)

    def publish(image: np.ndarray, stamp: float) -> None:
        guarded.publish(image_message(image, "rgb8", rospy.Time.from_sec(stamp), FRAME_ID))

    return OverlayFrames(layout, publish, goal, guarded.close)
