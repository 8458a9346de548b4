"""The annotated video of a run: every tracked frame of one camera with the overlay drawn, each
captioned with what the run is doing, and at the end its last frame held with how it ended."""

from __future__ import annotations

import threading
from pathlib import Path

import cv2
import numpy as np
from PIL import Image

from uvs.control.records import ExploreRecord, ServoResult, StepRecord
from uvs.features.layout import FeatureLayout
from uvs.interface.captions import caption
from uvs.interface.media import VideoWriter
from uvs.interface.overlay import OverlayView, draw_overlay, tracker_warnings, view_from
from uvs.protocols import Frame, TrackState

END_HOLD = 1.0  # s: the video holds its last frame this long, captioned with how the run ended


class VideoRecorder:
    """Writes ``camera``'s tracked frames, with the overlay, to an H.264 MP4 at ``path``.

    A frame listener (``TrackedFeatures.subscribe``): call it with ``(camera, frame, state)``
    after every tracked frame; other cameras are ignored. It is also a servo observer: the
    latest exploratory motion (:meth:`on_explore`), the waypoints (:meth:`on_plan`), the latest
    step (:meth:`on_step`) and the result (:meth:`on_end`, which draws the last frame again with
    the final step and error, for :data:`END_HOLD` s) make each frame's caption. Every
    ``gif_every``-th frame, halved, is kept for a GIF. With a ``gui`` (TaskGUI) each frame is also
    shown live, and its keys work. With ``goal`` the target is drawn while exploring too. The
    file is created at the first frame, so ``path`` may be set until then. A tracking thread may
    call it while another closes it: a frame that comes after :meth:`close` is dropped.
    """

    def __init__(
        self,
        path: Path,
        layout: FeatureLayout,
        camera: int = 0,
        fps: float = 30.0,
        gif_every: int = 3,
        gui=None,  # noqa: ANN001 (a TaskGUI)
        goal: np.ndarray | None = None,
    ) -> None:
        self.path, self.layout, self.camera = Path(path), layout, camera
        self.goal = None if goal is None else layout.uv(np.asarray(goal, float), camera)[0]
        self.fps, self.gif_every, self.gui = fps, gif_every, gui
        self.explore: ExploreRecord | None = None
        self.record: StepRecord | None = None
        self.waypoints: np.ndarray | None = None
        self.result: ServoResult | None = None
        self._last: tuple[Frame, TrackState] | None = None  # the latest frame, for the end
        self.gif_frames: list[np.ndarray] = []
        self._writer: VideoWriter | None = None
        self._lock = threading.Lock()  # one frame or the close at a time
        self._closed = False
        self.frames_written = 0

    def on_explore(self, record: ExploreRecord) -> None:
        self.explore = record

    def on_plan(self, waypoints: np.ndarray, goal: np.ndarray) -> None:
        self.waypoints = waypoints

    def on_step(self, record: StepRecord) -> None:
        self.record = record

    def on_end(self, result: ServoResult) -> None:
        self.result = result
        if self._last is not None:
            self._show(*self._last, max(1, round(self.fps * END_HOLD)))

    def view(self, state: TrackState) -> OverlayView:
        """The view of the next frame (its tracked ``state``), from the latest records."""
        if self.waypoints is None:  # exploring: the tracked region (and the target)
            text = caption(None, None, self.result, self.explore)
            warnings = tracker_warnings(state)
            return OverlayView(
                state.corners, state.center, self.goal, warnings=warnings, caption=text
            )
        return view_from(
            self.record, self.layout, self.camera, state, self.waypoints, result=self.result
        )

    def __call__(self, camera: int, frame: Frame, state: TrackState) -> None:
        if camera != self.camera:
            return
        self._last = (frame, state)
        self._show(frame, state, 1)

    def _show(self, frame: Frame, state: TrackState, repeat: int) -> None:
        view = self.view(state)
        self._emit(frame, draw_overlay(frame.rgb, view), repeat)
        if self.gui is not None:
            self.gui.on_frame(frame, view)

    def _emit(self, frame: Frame, image: np.ndarray, repeat: int) -> None:
        """Write ``image`` ``repeat`` times (dropped after :meth:`close`)."""
        with self._lock:
            if self._closed:
                return
            if self._writer is None:
                self._writer = VideoWriter(self.path, self.fps)
            for _ in range(repeat):
                self._writer.write(image)
                if self.frames_written % self.gif_every == 0:
                    self.gif_frames.append(cv2.resize(image, None, fx=0.5, fy=0.5))
                self.frames_written += 1

    def close(self, gif: Path | None = None) -> None:
        """Finish the MP4 (and write the GIF, if asked and any frame was kept)."""
        with self._lock:
            self._closed = True
            if self._writer is not None:
                self._writer.close()
                self._writer = None
        if gif is not None and self.gif_frames:
            images = [Image.fromarray(f) for f in self.gif_frames]
            duration = int(1000 * self.gif_every / self.fps)
            images[0].save(gif, save_all=True, append_images=images[1:], duration=duration, loop=0)
