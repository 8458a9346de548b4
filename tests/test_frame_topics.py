"""How frames and overlay images go out on both ROS sides (uvs.hardware.frame_topics): one order
and encoding for every frame, a publisher closed from another thread dropping late images."""

from __future__ import annotations

from typing import Any

import numpy as np

from uvs.geometry import Intrinsics
from uvs.hardware.frame_topics import FramePublisher, GuardedPublisher
from uvs.protocols import Frame

INTRINSICS = Intrinsics(fx=500.0, fy=500.0, cx=2.0, cy=1.0, width=4, height=2)


class Recorded(FramePublisher):
    """A transport that records what goes out: (topic, kind, payload)."""

    def __init__(self, namespace: str) -> None:
        self.sent: list[tuple[str, str, Any]] = []
        super().__init__(namespace, "optical")

    def _advertise(self, topic: str, image: bool) -> Any:
        sent = self.sent

        class Topic:
            def publish(self, message: tuple[str, Any]) -> None:
                sent.append((topic, *message))

        return Topic()

    def _header(self, stamp: float | None) -> tuple[Any, float]:
        return ("header", 99.0 if stamp is None else stamp), 99.0 if stamp is None else stamp

    def _image(self, array: np.ndarray, encoding: str, header: Any) -> Any:
        return encoding, (array.copy(), header, self.frame_id)

    def _info(self, intrinsics: Intrinsics, header: Any) -> Any:
        return "info", (intrinsics, header)


def test_depth_goes_first_each_image_after_its_info_in_millimetres() -> None:
    publisher = Recorded("/cam/")
    depth = np.array([[0.5, np.nan, 1.0, 2.0], [0.0, 0.001, 3.0, 1.5]], np.float32)
    rgb = np.arange(24, dtype=np.uint8).reshape(2, 4, 3)
    assert publisher.publish(Frame(rgb=rgb, depth=depth, stamp=0.0, intrinsics=INTRINSICS), 4.5)
    topics = [(topic, kind) for topic, kind, _ in publisher.sent]
    assert topics == [
        ("/cam/aligned_depth_to_color/camera_info", "info"),
        ("/cam/aligned_depth_to_color/image_raw", "16UC1"),
        ("/cam/color/camera_info", "info"),
        ("/cam/color/image_raw", "rgb8"),
    ]
    mm = publisher.sent[1][2][0]
    assert mm.dtype == np.uint16
    assert mm.tolist() == [[500, 0, 1000, 2000], [0, 1, 3000, 1500]]  # 0: no data
    np.testing.assert_array_equal(publisher.sent[3][2][0], rgb)
    assert {payload[1] for _, _, payload in publisher.sent} == {("header", 4.5)}


def test_a_frame_without_depth_is_colour_only_stamped_now() -> None:
    publisher = Recorded("/cam")
    frame = Frame(rgb=np.zeros((2, 4, 3), np.uint8), depth=None, stamp=0.0, intrinsics=INTRINSICS)
    assert publisher.publish(frame) == 99.0
    assert [t for t, _, _ in publisher.sent] == ["/cam/color/camera_info", "/cam/color/image_raw"]


def test_a_guarded_publisher_drops_what_comes_after_its_close_and_closes_once() -> None:
    sent, closed = [], []
    guarded = GuardedPublisher(sent.append, lambda: closed.append(True))
    guarded.publish(1)
    guarded.close()
    guarded.publish(2)  # the tracking thread's last frame, after the run closed the topic
    guarded.close()
    assert sent == [1] and closed == [True]
