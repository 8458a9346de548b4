"""Intel RealSense through pyrealsense2: colour plus depth aligned to it, in metres."""

from __future__ import annotations

import numpy as np

from uvs.errors import positive
from uvs.geometry import Intrinsics
from uvs.hardware import HardwareUnavailable
from uvs.protocols import Frame


def _pyrealsense():  # noqa: ANN202 (module)
    try:
        import pyrealsense2 as rs
    except ImportError:
        raise HardwareUnavailable(
            "pyrealsense2 is not installed: pip install 'uvs-servo[realsense]' "
            "(and Debian's libusb-1.0-0)"
        ) from None
    return rs


class RealSense:
    """A RealSense camera as a :class:`uvs.protocols.Camera` (640 x 480 at 30 FPS by default).

    Depth is aligned to the colour stream, scaled by the device's depth scale (D400: 1 mm per
    unit, L515: 0.25 mm) and NaN where the sensor has no data; intrinsics come from the stream.
    """

    def __init__(
        self,
        width: int = 640,
        height: int = 480,
        fps: int = 30,
        serial: str | None = None,
        timeout_ms: int = 5000,
    ) -> None:
        for name, value in (("width", width), ("height", height), ("fps", fps)):
            positive(name, value)
        rs = _pyrealsense()
        devices = rs.context().query_devices()
        if len(devices) == 0:
            raise HardwareUnavailable("no RealSense device found: plug one in (USB 3)")
        config = rs.config()
        if serial is not None:
            config.enable_device(serial)
        config.enable_stream(rs.stream.depth, width, height, rs.format.z16, fps)
        config.enable_stream(rs.stream.color, width, height, rs.format.rgb8, fps)
        self._pipeline = rs.pipeline()
        try:
            profile = self._pipeline.start(config)
        except RuntimeError as exc:
            msg = f"RealSense could not start {width}x{height}@{fps}: {exc}"
            raise HardwareUnavailable(msg) from None
        self.depth_scale = profile.get_device().first_depth_sensor().get_depth_scale()
        self._align = rs.align(rs.stream.color)
        self._timeout_ms = timeout_ms
        i = profile.get_stream(rs.stream.color).as_video_stream_profile().get_intrinsics()
        self.intrinsics = Intrinsics(i.fx, i.fy, i.ppx, i.ppy, i.width, i.height)

    def read(self) -> Frame:
        try:
            frames = self._align.process(self._pipeline.wait_for_frames(self._timeout_ms))
        except RuntimeError as exc:
            raise HardwareUnavailable(f"RealSense delivered no frames: {exc}") from None
        color, depth = frames.get_color_frame(), frames.get_depth_frame()
        raw = np.asanyarray(depth.get_data())
        metres = raw.astype(np.float32) * np.float32(self.depth_scale)
        metres[raw == 0] = np.nan
        rgb = np.asanyarray(color.get_data()).copy()
        return Frame(
            rgb=rgb, depth=metres, stamp=color.get_timestamp() / 1000.0, intrinsics=self.intrinsics
        )

    def close(self) -> None:
        self._pipeline.stop()
