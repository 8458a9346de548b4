"""Direct hardware backends: with no device attached they fail with a clear message; the webcam
reader streams what OpenCV gives it (here a recorded clip)."""

from __future__ import annotations

import importlib.util

import cv2
import numpy as np
import pytest

from uvs.hardware import HardwareUnavailable
from uvs.hardware.realsense import RealSense
from uvs.hardware.webcam import Webcam


def test_webcam_without_a_device_is_a_clear_error() -> None:
    with pytest.raises(HardwareUnavailable, match="no webcam at '/dev/video-none'"):
        Webcam("/dev/video-none")


def test_webcam_frames_stream_until_the_source_ends(tmp_path) -> None:
    path = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30, (64, 48))
    shades = (30, 120, 210)
    for shade in shades:
        writer.write(np.full((48, 64, 3), shade, np.uint8))
    writer.release()
    camera = Webcam(str(path), width=64, height=48)
    frames = list(camera.frames())
    assert [round(float(f.rgb.mean())) for f in frames] == pytest.approx(shades, abs=3)
    assert all(f.depth is None and f.rgb.shape == (48, 64, 3) for f in frames)
    with pytest.raises(HardwareUnavailable, match="stopped delivering"):
        camera.read()  # closed at the end of the stream


def test_realsense_without_driver_or_device_is_a_clear_error() -> None:
    expected = "no RealSense device" if importlib.util.find_spec("pyrealsense2") else "pip install"
    with pytest.raises(HardwareUnavailable, match=expected):
        RealSense()
