"""Colour and depth images into frames, in order, for both ROS cameras (their images come on
two topics, possibly on two threads).

A frame is a colour image and the depth image stamped within :data:`PAIRING` s of it;
whichever comes second completes it. Frames complete in stamp order: a colour image whose depth
never comes (a newer depth image being here) is dropped and counted.
"""

from __future__ import annotations

import logging
import threading
from collections import deque
from collections.abc import Callable

import numpy as np

log = logging.getLogger(__name__)

PAIRING = 0.02  # s: colour and depth images with stamps this close are one frame
KEEP = 60  # images of each kind waiting for their pair (2 s at 30 Hz)

# (stamp s, colour pixels, depth pixels or None)
Completed = Callable[[float, np.ndarray, np.ndarray | None], None]


class FramePairing:
    """Pairs colour and depth images; ``on_frame(stamp, rgb, depth)`` gets each frame, in
    order, in the thread of the image that completed it (one at a time)."""

    def __init__(self, on_frame: Completed, *, depth: bool = True, keep: int = KEEP) -> None:
        self.on_frame, self.want_depth = on_frame, depth
        self.unpaired = 0  # colour images dropped without a depth image
        self._colors: deque[tuple[float, np.ndarray]] = deque(maxlen=keep)
        self._depths: deque[tuple[float, np.ndarray]] = deque(maxlen=keep)
        self._lock = threading.Lock()  # one image at a time: frames complete in order

    def color(self, stamp: float, rgb: np.ndarray) -> None:
        with self._lock:
            self._colors.append((stamp, rgb))
            self._complete()

    def depth(self, stamp: float, pixels: np.ndarray) -> None:
        with self._lock:
            self._depths.append((stamp, pixels))
            self._complete()

    def _complete(self) -> None:
        while self._colors:
            stamp, rgb = self._colors[0]
            pixels = None
            if self.want_depth:
                pixels = next((d[1] for d in self._depths if abs(d[0] - stamp) <= PAIRING), None)
                if pixels is None:
                    if self._depths and self._depths[-1][0] > stamp + PAIRING:
                        self._colors.popleft()
                        self._unpaired(stamp)
                        continue
                    return
                while self._depths[0][1] is not pixels:
                    self._depths.popleft()
            self._colors.popleft()
            self.on_frame(stamp, rgb, pixels)

    def _unpaired(self, stamp: float) -> None:
        self.unpaired += 1
        if self.unpaired in (1, 10, 100) or self.unpaired % 1000 == 0:
            log.warning(
                "%d colour images dropped without a depth image (the last stamped %.3f s)",
                self.unpaired,
                stamp,
            )
