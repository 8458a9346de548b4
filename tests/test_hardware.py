"""Direct hardware backends: with no device attached they fail with a clear message."""

from __future__ import annotations

import importlib.util

import pytest

from uvs.hardware import HardwareUnavailable
from uvs.hardware.realsense import RealSense
from uvs.hardware.webcam import Webcam


def test_webcam_without_a_device_is_a_clear_error() -> None:
    with pytest.raises(HardwareUnavailable, match="no webcam at '/dev/video-none'"):
        Webcam("/dev/video-none")


def test_realsense_without_driver_or_device_is_a_clear_error() -> None:
    expected = "no RealSense device" if importlib.util.find_spec("pyrealsense2") else "pip install"
    with pytest.raises(HardwareUnavailable, match=expected):
        RealSense()
