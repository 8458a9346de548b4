"""The annotated video of a run: every tracked frame of one camera with the overlay drawn."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from PIL import Image

from uvs.control.records import StepRecord
from uvs.features.layout import FeatureLayout
from uvs.interface.overlay import OverlayView, draw_overlay, view_from
from uvs.protocols import Frame, TrackState


class VideoRecorder:
    """An observer and clock callback writing ``camera``'s tracked frames to an MP4.

    ``features`` is anything with ``frames`` and ``states`` lists (e.g. TrackedFeatures); call the
    recorder after ``features.poll`` on the same clock. Every ``gif_every``-th frame, halved,
    is kept for a GIF. With a ``gui`` (TaskGUI) each frame is also shown live, and its keys work.
    """

    def __init__(
        self,
        path: Path,
        features,  # noqa: ANN001 (anything with frames and states)
        layout: FeatureLayout,
        camera: int = 0,
        fps: float = 30.0,
        gif_every: int = 3,
        gui=None,  # noqa: ANN001 (a TaskGUI)
    ):
        self.path, self.features, self.layout, self.camera = Path(path), features, layout, camera
        self.fps, self.gif_every, self.gui = fps, gif_every, gui
        self.record: StepRecord | None = None
        self.waypoints: np.ndarray | None = None
        self.gif_frames: list[np.ndarray] = []
        self._writer: cv2.VideoWriter | None = None
        self._last_stamp: float | None = None
        self.frames_written = 0

    def on_plan(self, waypoints: np.ndarray, goal: np.ndarray) -> None:
        self.waypoints = waypoints

    def on_step(self, record: StepRecord) -> None:
        self.record = record

    def _view(self, state: TrackState) -> OverlayView:
        if self.waypoints is None:  # exploring: only the tracked region
            return OverlayView(corners=state.corners, center=state.center, phase="exploring")
        return view_from(self.record, self.layout, self.camera, state, self.waypoints)

    def __call__(self, _dt: float = 0.0) -> None:
        frame: Frame | None = self.features.frames[self.camera]
        state: TrackState | None = self.features.states[self.camera]
        if frame is None or state is None or frame.stamp == self._last_stamp:
            return
        self._last_stamp = frame.stamp
        view = self._view(state)
        image = draw_overlay(frame.rgb, view)
        if self._writer is None:
            h, w = image.shape[:2]
            fourcc = cv2.VideoWriter_fourcc(*"mp4v")
            self._writer = cv2.VideoWriter(str(self.path), fourcc, self.fps, (w, h))
        self._writer.write(cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        if self.frames_written % self.gif_every == 0:
            self.gif_frames.append(cv2.resize(image, None, fx=0.5, fy=0.5))
        self.frames_written += 1
        if self.gui is not None:
            self.gui.on_frame(frame, view)  # may raise StopRequested (stop / quit keys)

    def close(self, gif: Path | None = None) -> None:
        """Finish the MP4 (and write the GIF, if asked and any frame was kept)."""
        if self._writer is not None:
            self._writer.release()
            self._writer = None
        if gif is not None and self.gif_frames:
            images = [Image.fromarray(f) for f in self.gif_frames]
            duration = int(1000 * self.gif_every / self.fps)
            images[0].save(gif, save_all=True, append_images=images[1:], duration=duration, loop=0)
