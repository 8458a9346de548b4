"""A webcam through OpenCV: colour only (``Frame.depth`` is None). The package's one webcam
reader: the GUI, the servo and ``uvs track webcam:N`` all read it."""

from __future__ import annotations

import time
from collections.abc import Iterator

import cv2

from uvs.errors import positive
from uvs.geometry import Intrinsics
from uvs.hardware import HardwareUnavailable
from uvs.protocols import Frame


class Webcam:
    """``cv2.VideoCapture`` as a :class:`uvs.protocols.Camera`.

    Servoing needs no calibration; ``intrinsics`` defaults to a nominal pinhole (fx = fy = image
    width, principal point at the centre) unless the caller passes calibrated ones.
    """

    def __init__(
        self,
        device: int | str = 0,
        width: int = 640,
        height: int = 480,
        fps: float = 30.0,
        intrinsics: Intrinsics | None = None,
    ) -> None:
        for name, value in (("width", width), ("height", height), ("fps", fps)):
            positive(name, value)
        self._cap = cv2.VideoCapture(device)
        if not self._cap.isOpened():
            raise HardwareUnavailable(
                f"no webcam at {device!r}: check that it is plugged in and that this user may "
                "open it (/dev/video*)"
            )
        self._cap.set(cv2.CAP_PROP_FRAME_WIDTH, width)
        self._cap.set(cv2.CAP_PROP_FRAME_HEIGHT, height)
        self._cap.set(cv2.CAP_PROP_FPS, fps)
        w = int(self._cap.get(cv2.CAP_PROP_FRAME_WIDTH)) or width
        h = int(self._cap.get(cv2.CAP_PROP_FRAME_HEIGHT)) or height
        self.intrinsics = intrinsics or Intrinsics(
            float(w), float(w), (w - 1) / 2, (h - 1) / 2, w, h
        )

    def read(self) -> Frame:
        frame = self._grab()
        if frame is None:
            raise HardwareUnavailable("the webcam stopped delivering frames")
        return frame

    def frames(self) -> Iterator[Frame]:
        """Frames until the device (or a video file) stops delivering; then the webcam closes."""
        try:
            while (frame := self._grab()) is not None:
                yield frame
        finally:
            self.close()

    def _grab(self) -> Frame | None:
        ok, bgr = self._cap.read()
        if not ok:
            return None
        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        return Frame(rgb=rgb, depth=None, stamp=time.monotonic(), intrinsics=self.intrinsics)

    def close(self) -> None:
        self._cap.release()
