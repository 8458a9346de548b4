"""A camera's frame hand-off, the same for the ROS 1 and ROS 2 cameras: a paired colour and depth
image (:class:`~uvs.hardware.pairing.FramePairing`) becomes a :class:`~uvs.protocols.Frame`
(depth in metres), kept as the newest (for ``read``) and handed to each listener in order, in
the thread that completed it."""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np

from uvs.geometry import Intrinsics
from uvs.hardware.messages import depth_metres
from uvs.protocols import Frame

FrameListener = Callable[[Frame], None]


class FrameHandOff:
    """Call it with each completed ``(stamp, rgb, depth)``; ``intrinsics()`` gives the camera's
    (from its camera_info) at that moment."""

    def __init__(self, intrinsics: Callable[[], Intrinsics | None]) -> None:
        self.listeners: list[FrameListener] = []
        self.frame: Frame | None = None
        self._intrinsics = intrinsics
        self._new = threading.Condition()

    def __call__(self, stamp: float, rgb: np.ndarray, depth: np.ndarray | None) -> None:
        metres = None if depth is None else depth_metres(depth)
        frame = Frame(rgb=rgb, depth=metres, stamp=stamp, intrinsics=self._intrinsics())
        with self._new:
            self.frame = frame
            self._new.notify_all()
        for listener in tuple(self.listeners):  # one may leave meanwhile
            listener(frame)

    def after(self, stamp: float, timeout: float) -> Frame | None:
        """The newest frame once one is stamped after ``stamp`` (within ``timeout`` s), else
        None."""
        with self._new:
            fresh = self._new.wait_for(
                lambda: self.frame is not None and self.frame.stamp > stamp, timeout
            )
            return self.frame if fresh else None
