"""Features from vision: frames -> trackers -> stacked (u, v[, z]) per camera (DESIGN data flow).

Frames are pushed: whoever has a new frame (a simulated camera on the clock through
:class:`CameraFeed`, a ROS subscriber thread) calls :meth:`TrackedFeatures.push`; ``measure``
returns the latest tracked centres and the depth of the tracked regions. Listeners
(``subscribe``) see every tracked frame with its state, e.g. the run video.

A tracker that loses its target keeps tracking every frame (it re-detects the target when it is
visible again); ``measure`` raises :class:`~uvs.protocols.FeatureLost` while it is lost, and for
good once a camera failed (:meth:`TrackedFeatures.fail`).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence

import numpy as np

from uvs.features.depth import region_depth
from uvs.features.layout import FeatureLayout
from uvs.geometry.camera import Intrinsics
from uvs.protocols import Camera, Clock, FeatureLost, Frame, Tracker, TrackState

log = logging.getLogger(__name__)

FrameListener = Callable[[int, Frame, TrackState], None]


class TrackedFeatures:
    """A :class:`~uvs.protocols.FeatureSource` made of one tracker per camera (point features)."""

    def __init__(
        self,
        intrinsics: Sequence[Intrinsics],
        trackers: Sequence[Tracker],
        *,
        depth: bool = False,
        clock: Clock | None = None,
        stale_after: float | None = None,
    ) -> None:
        """With ``clock`` and ``stale_after``, frames older than that (on the cameras' clock)
        are :class:`~uvs.protocols.FeatureLost`."""
        if len(intrinsics) != len(trackers) or not trackers:
            raise ValueError("one tracker per camera, at least one camera")
        self.trackers = list(trackers)
        self.layout = FeatureLayout.points([(k.width, k.height) for k in intrinsics], 1, depth)
        self.size = self.layout.size
        self._states: list[TrackState | None] = [None] * len(trackers)
        self._frames: list[Frame | None] = [None] * len(trackers)
        self._listeners: list[FrameListener] = []
        self.lost: str | None = None  # why the features failed for good (a camera stopped)
        self.clock, self.stale_after = clock, stale_after

    def subscribe(self, listener: FrameListener) -> None:
        """Call ``listener(camera, frame, state)`` after every tracked frame."""
        self._listeners.append(listener)

    def initialize(self, frames: Sequence[Frame], regions: Sequence[np.ndarray]) -> None:
        """Start each camera's tracker on its region (a point or 4 corners) in its frame."""
        for i, (tracker, frame, region) in enumerate(
            zip(self.trackers, frames, regions, strict=True)
        ):
            tracker.initialize(frame, np.asarray(region, float))
            self._frames[i] = frame
            self._states[i] = tracker.update(frame)
        self.lost = None

    def push(self, camera: int, frame: Frame) -> None:
        """Track ``camera``'s new ``frame`` (a frame already tracked is ignored)."""
        last = self._frames[camera]
        if self.lost is not None or last is None or frame.stamp == last.stamp:
            return
        was_ok = self._states[camera].ok
        state = self.trackers[camera].update(frame)
        self._frames[camera], self._states[camera] = frame, state
        for listener in self._listeners:
            listener(camera, frame, state)
        if state.ok != was_ok:
            log.info("camera %d: %s", camera, "target found again" if state.ok else _why(state))

    def fail(self, reason: str) -> None:
        """Mark the features failed for good (e.g. the camera stopped): ``measure`` raises."""
        if self.lost is None:
            self.lost = reason
            log.warning(reason)

    def latest(self, camera: int = 0) -> tuple[Frame, TrackState] | None:
        """The newest tracked frame of ``camera`` and its state (None before ``initialize``)."""
        frame, state = self._frames[camera], self._states[camera]
        return None if frame is None or state is None else (frame, state)

    def measure(self) -> np.ndarray:
        if self.lost is not None:
            raise FeatureLost(self.lost)
        if self._states[0] is None:
            raise FeatureLost("the trackers are not initialised")
        for i, (frame, state) in enumerate(zip(self._frames, self._states, strict=True)):
            if not state.ok:
                raise FeatureLost(f"camera {i}: {_why(state)}")
            if self.stale_after is not None and self.clock is not None:
                age = self.clock.now() - frame.stamp
                if age > self.stale_after:
                    raise FeatureLost(
                        f"camera {i}'s newest frame is {age:.2f} s old (limit {self.stale_after} s)"
                    )
        uv = [state.center[None, :] for state in self._states]
        depths = None
        if self.layout.has_depth:
            depths = []
            for i, (frame, state) in enumerate(zip(self._frames, self._states, strict=True)):
                if frame.depth is None:
                    raise FeatureLost(f"camera {i} has no depth stream")
                z = region_depth(frame.depth, state.corners, seen=state.seen)
                if not np.isfinite(z):
                    raise FeatureLost(f"no valid depth at the tracked point in camera {i}")
                depths.append(np.array([z]))
        return self.layout.stack(uv, depths)


def _why(state: TrackState) -> str:
    return f"the tracker lost its target ({state.reason or f'score {state.score:.3g}'})"


class CameraFeed:
    """Pulled cameras pushing into tracked features: call it on every clock tick (it reads each
    camera and pushes the frames it has not seen); a camera that fails marks the features lost."""

    def __init__(self, cameras: Sequence[Camera], features: Sequence[TrackedFeatures]) -> None:
        self.cameras, self.features = list(cameras), list(features)

    def read(self) -> list[Frame]:
        """The current frame of every camera (:class:`FeatureLost` if one fails)."""
        return [self._read(i, camera) for i, camera in enumerate(self.cameras)]

    def _read(self, i: int, camera: Camera) -> Frame:
        try:
            return camera.read()
        except Exception as exc:  # any camera failure ends the run cleanly
            raise FeatureLost(f"camera {i} stopped delivering frames: {exc}") from exc

    def __call__(self, _dt: float = 0.0) -> None:
        try:
            frames = self.read()
        except FeatureLost as exc:
            for features in self.features:
                features.fail(str(exc))
            return
        for features in self.features:
            for i, frame in enumerate(frames):
                features.push(i, frame)
