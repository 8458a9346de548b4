"""The one video writer: H.264 (yuv420p) through FFmpeg's libx264 in PyAV.

That is what browsers, GitHub and every desktop player decode, unlike OpenCV's ``mp4v``.
Every video the package writes (``uvs demo``'s run video, ``uvs sim``, ``uvs track``) uses it.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import av
import numpy as np

from uvs.errors import ParameterError, positive

CODEC, PIXEL_FORMAT = "libx264", "yuv420p"
# x264 constant rate factor (0 lossless ... 51 worst; ~18-23 looks clean); "veryfast" encodes
# about 3x faster than the default preset at a similar size, so a run is recorded as it goes
X264_OPTIONS = {"crf": "20", "preset": "veryfast"}
_WEB_CONTAINERS = {".mp4", ".m4v", ".mov"}  # moov atom first, so a browser plays while loading


class VideoWriter:
    """Writes RGB ``uint8`` frames to ``path``; the container follows the suffix (``.mp4``).

    The file is created at once, so an unwritable path fails here with a
    :class:`~uvs.errors.ParameterError` naming ``name`` and the path. The first frame fixes the
    size (an odd size gets one replicated row or column: yuv420p needs even ones). Use it as a
    context manager or call :meth:`close`; a writer closed before any frame leaves no file.
    """

    def __init__(self, path: str | Path, fps: float = 30.0, name: str = "video") -> None:
        self.path, self.name = Path(path), name
        self.fps = Fraction(positive("fps", fps)).limit_denominator(1001)
        self.frames = 0
        self._size: tuple[int, int] | None = None  # (height, width) of the frames given
        self._stream = None
        options = {"movflags": "+faststart"} if self.path.suffix.lower() in _WEB_CONTAINERS else {}
        try:
            self.path.open("wb").close()  # PyAV opens the file at the first frame: check now
        except OSError as exc:  # a missing or read-only folder, a folder given as the file
            raise self._error(exc) from exc
        try:
            self._container = av.open(str(self.path), mode="w", options=options)
        except ValueError as exc:  # no container for this suffix
            self.path.unlink()
            raise self._error(exc) from exc

    def _error(self, exc: Exception) -> ParameterError:
        reason = getattr(exc, "strerror", None) or str(exc)
        # the whole path at the end: ParameterError shortens a long value
        return ParameterError(
            self.name, str(self.path), f"a writable video file ({reason}: {self.path})"
        )

    def write(self, rgb: np.ndarray) -> None:
        """Append one (H, W, 3) RGB ``uint8`` frame of the same size as the first."""
        rgb = np.asarray(rgb)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ParameterError("frame", f"{rgb.shape} {rgb.dtype}", "an (H, W, 3) uint8 image")
        if self._stream is None:
            self._open_stream(rgb.shape[:2])
        if rgb.shape[:2] != self._size:
            raise ParameterError("frame", rgb.shape, f"the first frame's size {self._size}")
        pad = ((0, self._stream.height - rgb.shape[0]), (0, self._stream.width - rgb.shape[1]))
        image = np.pad(rgb, (*pad, (0, 0)), mode="edge") if any(p for _, p in pad) else rgb
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(image), format="rgb24")
        self._encode(frame)
        self.frames += 1

    def _open_stream(self, size: tuple[int, int]) -> None:
        self._size = size
        stream = self._container.add_stream(CODEC, rate=self.fps, options=X264_OPTIONS)
        stream.height, stream.width = (n + n % 2 for n in size)
        stream.pix_fmt = PIXEL_FORMAT
        self._stream = stream

    def _encode(self, frame: av.VideoFrame | None) -> None:
        try:
            self._container.mux(self._stream.encode(frame))
        except OSError as exc:  # e.g. the disk is full
            raise self._error(exc) from exc

    def close(self) -> None:
        """Flush the encoder and finish the file; without any frame, remove it (safe to call
        twice)."""
        if self._container is None:
            return
        try:
            if self._stream is not None:
                self._encode(None)
        finally:
            self._container.close()
            self._container = None
            if self._stream is None:
                self.path.unlink(missing_ok=True)

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()
