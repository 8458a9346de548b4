"""OverlayFrames (uvs.interface.overlay_frames) with no middleware: what it hands to ``publish``."""

from __future__ import annotations

import numpy as np

from uvs.features.layout import FeatureLayout
from uvs.geometry import Intrinsics
from uvs.interface.overlay import OverlayView, draw_overlay
from uvs.interface.overlay_frames import OverlayFrames
from uvs.protocols import Frame, TrackState


def test_each_tracked_frame_of_camera_0_is_published_with_the_overlay():
    layout = FeatureLayout.points([(64, 48)], depth=True)
    sent, closed = [], []
    frames = OverlayFrames(
        layout, lambda image, stamp: sent.append((image, stamp)), np.array([40.0, 30.0, 1.0]),
        on_close=lambda: closed.append(True),
    )  # fmt: skip
    rgb = np.random.default_rng(0).integers(0, 255, (48, 64, 3), dtype=np.uint8)
    k = Intrinsics(fx=50.0, fy=50.0, cx=31.5, cy=23.5, width=64, height=48)
    corners = np.array([[10.0, 10], [20, 10], [20, 20], [10, 20]])
    state = TrackState(corners, corners.mean(axis=0), True, 0.9)
    frames(0, Frame(rgb, None, 2.5, k), state)
    frames(1, Frame(rgb, None, 2.6, k), state)  # another camera: not published
    assert len(sent) == 1 and sent[0][1] == 2.5
    view = OverlayView(corners, corners.mean(axis=0), np.array([40.0, 30.0]), caption="starting")
    np.testing.assert_array_equal(sent[0][0], draw_overlay(rgb, view))
    assert not np.array_equal(sent[0][0], rgb)  # something is drawn
    frames.close()
    assert closed == [True] and frames.published == 1
