"""Running a tracker over a stream of frames, and the recorded sources ``uvs track`` reads.

:func:`track_frames` takes any iterator of :class:`~uvs.protocols.Frame` (a video, an image
folder, a webcam's :meth:`uvs.hardware.webcam.Webcam.frames`, or a simulated camera), so every
source shares one loop.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from pathlib import Path

import cv2
import numpy as np

from uvs.errors import ParameterError
from uvs.geometry.camera import Intrinsics
from uvs.protocols import Frame, Tracker, TrackState

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


def _frame(bgr: np.ndarray, stamp: float) -> Frame:
    """A Frame from an OpenCV BGR image; intrinsics are nominal (focal = width, centred)."""
    h, w = bgr.shape[:2]
    rgb = cv2.cvtColor(bgr, cv2.COLOR_GRAY2RGB if bgr.ndim == 2 else cv2.COLOR_BGR2RGB)
    return Frame(rgb, None, stamp, Intrinsics.from_focal(float(w), w, h))


def _capture_frames(capture: cv2.VideoCapture, rate: float) -> Iterator[Frame]:
    index = 0
    try:
        while True:
            ok, bgr = capture.read()
            if not ok:
                return
            yield _frame(bgr, index / rate)
            index += 1
    finally:
        capture.release()


def video_frames(path: str | Path) -> Iterator[Frame]:
    """Frames of a video file."""
    capture = cv2.VideoCapture(str(path))
    if not Path(path).is_file() or not capture.isOpened():
        raise ParameterError("source", str(path), "a readable video file")
    return _capture_frames(capture, capture.get(cv2.CAP_PROP_FPS) or 30.0)


def folder_frames(path: str | Path, rate: float = 30.0) -> Iterator[Frame]:
    """Frames of the images in a folder, in name order."""
    files = sorted(p for p in Path(path).iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise ParameterError(
            "source", str(path), f"a folder with {'/'.join(IMAGE_SUFFIXES)} images"
        )
    for index, file in enumerate(files):
        bgr = cv2.imread(str(file), cv2.IMREAD_COLOR)
        if bgr is None:
            raise ParameterError("source", str(file), "a readable image")
        yield _frame(bgr, index / rate)


def track_frames(
    frames: Iterable[Frame], tracker: Tracker, region: np.ndarray
) -> Iterator[tuple[Frame, TrackState]]:
    """Initialise ``tracker`` on the first frame at ``region``; yield (frame, state) per frame.

    The first frame's state is the region itself (ok, score 1).
    """
    iterator = iter(frames)
    first = next(iterator, None)
    if first is None:
        raise ParameterError("source", "empty", "at least one frame")
    tracker.initialize(first, region)
    corners = np.asarray(region, dtype=float).reshape(-1, 2)
    yield first, TrackState(corners, corners.mean(axis=0), True, 1.0)
    for frame in iterator:
        yield frame, tracker.update(frame)
