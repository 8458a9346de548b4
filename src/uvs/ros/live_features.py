"""A ROS camera's frames tracked as they arrive (:class:`uvs.features.live.LiveFeatures`), each
tracked point out on ``/uvs/tracked_point`` (geometry_msgs/PointStamped: x = u, y = v in pixels,
z = depth in metres, NaN without), as the seed's tracker publishes it.
"""

from __future__ import annotations

import numpy as np

from uvs.features import live
from uvs.features.depth import region_depth
from uvs.protocols import Frame, Tracker, TrackState
from uvs.ros.camera_topics import RosCamera
from uvs.ros.env import import_ros

POINT_TOPIC = "/uvs/tracked_point"


class LiveFeatures(live.LiveFeatures):
    """:class:`uvs.features.live.LiveFeatures` of a :class:`RosCamera` that publishes every
    tracked point on ``topic`` (from the tracking thread)."""

    def __init__(
        self,
        camera: RosCamera,
        tracker: Tracker,
        *,
        depth: bool,
        topic: str = POINT_TOPIC,
        max_backlog: float = live.MAX_BACKLOG,
    ) -> None:
        rospy = self._rospy = import_ros("rospy")
        from geometry_msgs.msg import PointStamped

        super().__init__(camera, tracker, depth=depth, max_backlog=max_backlog)
        self._msg = PointStamped()
        self._pub = rospy.Publisher(topic, PointStamped, queue_size=1)
        self.tracked.subscribe(self._publish)

    def _publish(self, _camera: int, frame: Frame, state: TrackState) -> None:
        msg = self._msg
        msg.header.stamp = self._rospy.Time.from_sec(frame.stamp)
        msg.point.x, msg.point.y = (float(c) for c in state.center)
        msg.point.z = (
            np.nan
            if frame.depth is None
            else region_depth(frame.depth, state.corners, seen=state.seen)
        )
        self._pub.publish(msg)
