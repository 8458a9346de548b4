"""The frame hand-off both ROS cameras share (uvs.hardware.handoff): a paired image becomes a
Frame with depth in metres, kept as the newest and handed to every listener in order."""

from __future__ import annotations

import threading

import numpy as np

from uvs.geometry import Intrinsics
from uvs.hardware.handoff import FrameHandOff

INTRINSICS = Intrinsics(fx=600.0, fy=600.0, cx=320.0, cy=240.0, width=640, height=480)


def test_a_completed_pair_is_a_frame_in_metres_handed_to_each_listener_in_order() -> None:
    frames = FrameHandOff(lambda: INTRINSICS)
    seen: list[tuple[str, float]] = []
    frames.listeners.append(lambda f: seen.append(("a", f.stamp)))
    frames.listeners.append(lambda f: seen.append(("b", f.stamp)))
    rgb = np.zeros((2, 3, 3), np.uint8)
    millimetres = np.array([[0, 1000, 2500], [65535, 1, 10]], np.uint16)
    frames(1.0, rgb, millimetres)
    frames(2.0, rgb, None)
    assert seen == [("a", 1.0), ("b", 1.0), ("a", 2.0), ("b", 2.0)]
    assert frames.frame.stamp == 2.0 and frames.frame.depth is None
    assert frames.frame.intrinsics is INTRINSICS


def test_depth_is_metres_with_nan_for_no_data() -> None:
    frames = FrameHandOff(lambda: INTRINSICS)
    frames(1.0, np.zeros((1, 3, 3), np.uint8), np.array([[0, 1000, 2500]], np.uint16))
    depth = frames.frame.depth
    assert np.isnan(depth[0, 0]) and depth[0, 1:].tolist() == [1.0, 2.5]


def test_after_waits_for_a_newer_stamp_and_gives_up_at_its_timeout() -> None:
    frames = FrameHandOff(lambda: None)
    assert frames.after(float("-inf"), 0.01) is None  # none yet
    rgb = np.zeros((1, 1, 3), np.uint8)
    frames(1.0, rgb, None)
    assert frames.after(float("-inf"), 0.0).stamp == 1.0
    assert frames.after(1.0, 0.01) is None  # not newer
    threading.Timer(0.05, frames, (1.5, rgb, None)).start()  # from a subscription's thread
    assert frames.after(1.0, 10.0).stamp == 1.5


def test_a_listener_that_leaves_while_a_frame_is_handed_on_does_not_break_it() -> None:
    frames = FrameHandOff(lambda: None)
    seen = []

    def once(frame: object) -> None:
        seen.append(frame)
        frames.listeners.remove(once)

    frames.listeners.append(once)
    frames.listeners.append(seen.append)
    frames(1.0, np.zeros((1, 1, 3), np.uint8), None)
    assert len(seen) == 2 and frames.listeners == [seen.append]
