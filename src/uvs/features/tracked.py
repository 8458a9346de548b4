"""Features from vision: cameras -> trackers -> stacked (u, v[, z]) per camera (DESIGN data flow).

The trackers run on every frame a camera delivers (call :meth:`TrackedFeatures.poll` from the
clock, e.g. ``SimClock.subscribe``), as they would on a live stream; ``measure`` returns the
latest tracked centres and the depth of the tracked regions.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np

from uvs.features.depth import region_depth
from uvs.features.layout import FeatureLayout
from uvs.protocols import Camera, FeatureLost, Frame, Tracker, TrackState

log = logging.getLogger(__name__)


class TrackedFeatures:
    """A :class:`~uvs.protocols.FeatureSource` made of one tracker per camera (point features)."""

    def __init__(
        self, cameras: Sequence[Camera], trackers: Sequence[Tracker], *, depth: bool = False
    ):
        if len(cameras) != len(trackers) or not cameras:
            raise ValueError("one tracker per camera, at least one camera")
        self.cameras, self.trackers = list(cameras), list(trackers)
        sizes = [(c.intrinsics.width, c.intrinsics.height) for c in self.cameras]
        self.layout = FeatureLayout.points(sizes, 1, depth)
        self.size = self.layout.size
        self.states: list[TrackState | None] = [None] * len(self.cameras)
        self.frames: list[Frame | None] = [None] * len(self.cameras)
        self._lost: str | None = None

    def initialize(self, regions: Sequence[np.ndarray]) -> None:
        """Start each camera's tracker on its region (a point or 4 corners) in the current frame."""
        for i, (camera, tracker, region) in enumerate(
            zip(self.cameras, self.trackers, regions, strict=True)
        ):
            frame = self._read(i, camera)
            tracker.initialize(frame, np.asarray(region, float))
            self.frames[i] = frame
            self.states[i] = tracker.update(frame)
        self._lost = None

    def _read(self, i: int, camera: Camera) -> Frame:
        try:
            return camera.read()
        except Exception as exc:  # any camera failure ends the run cleanly
            raise FeatureLost(f"camera {i} stopped delivering frames: {exc}") from exc

    def poll(self, _dt: float = 0.0) -> None:
        """Track every camera's newest frame (once per frame; cheap to call every control tick)."""
        if self._lost is not None or self.states[0] is None:
            return
        for i, (camera, tracker) in enumerate(zip(self.cameras, self.trackers, strict=True)):
            try:
                frame = self._read(i, camera)
            except FeatureLost as exc:
                self._lost = str(exc)
                return
            if self.frames[i] is not None and frame.stamp == self.frames[i].stamp:
                continue
            state = tracker.update(frame)
            self.frames[i], self.states[i] = frame, state
            if not state.ok:
                self._lost = f"the tracker of camera {i} lost its target (score {state.score:.3g})"
                log.warning(self._lost)
                return

    def measure(self) -> np.ndarray:
        self.poll()
        if self._lost is not None:
            raise FeatureLost(self._lost)
        if self.states[0] is None:
            raise FeatureLost("the trackers are not initialised")
        uv = [state.center[None, :] for state in self.states]
        depths = None
        if self.layout.has_depth:
            depths = []
            for i, (frame, state) in enumerate(zip(self.frames, self.states, strict=True)):
                if frame.depth is None:
                    raise FeatureLost(f"camera {i} has no depth stream")
                z = region_depth(frame.depth, state.corners)
                if not np.isfinite(z):
                    raise FeatureLost(f"no valid depth at the tracked point in camera {i}")
                depths.append(np.array([z]))
        return self.layout.stack(uv, depths)
