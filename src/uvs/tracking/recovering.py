"""A tracker that knows when it has lost its target and finds it again.

:class:`Recovering` wraps any :class:`~uvs.protocols.Tracker`. Every frame the wrapped tracker
proposes a pose and the :class:`~.guard.FailureDetector` judges it against the template taken at
``initialize``; a rejected pose is never reported: the frame is lost, the state carries the last
good corners with ``ok`` False and the reason, and the wrapped tracker is put back on the last good
pose. A rejected pose gets one more fit, from the last good corners moved on by the last frame's
motion (a fast target may be beyond the search's reach from where it was). While lost, each frame
first retries from the last good pose, then runs the :mod:`~.redetect` detector over the whole
frame; a candidate is refined by the wrapped tracker on the same frame and must pass the detector's
stricter ``verify`` before it is handed back (status "redetected"). Re-detection runs only while
lost.
"""

from __future__ import annotations

import logging
from dataclasses import replace

import numpy as np

from uvs.errors import ParameterError
from uvs.protocols import Frame, Tracker, TrackState
from uvs.tracking.guard import FailureDetector
from uvs.tracking.images import frame_array
from uvs.tracking.redetect import KeypointDetector, MatchDetector
from uvs.tracking.regions import CANONICAL, parse_region, region_center

log = logging.getLogger(__name__)


class Recovering:
    """``tracker`` with failure detection (``detector``) and, unless ``redetector`` is None,
    re-detection while lost. Point regions are judged on a ``point_size`` square around them."""

    def __init__(
        self,
        tracker: Tracker,
        detector: FailureDetector | None = None,
        redetector: MatchDetector | KeypointDetector | None = None,
        point_size: float = 40.0,
    ):
        self.tracker = tracker
        self.detector = detector or FailureDetector()
        self.redetector, self.point_size = redetector, point_size
        self.lost: str | None = None  # why the target is lost (None while tracking)
        self._good: TrackState | None = None
        self._before: np.ndarray | None = None  # the good corners a frame before ``_good``

    @property
    def iterations(self) -> int:
        """The wrapped tracker's iterations on its last update (0 if it does not count them)."""
        return int(getattr(self.tracker, "iterations", 0))

    def _quad(self, corners: np.ndarray) -> np.ndarray:
        return corners if len(corners) == 4 else corners.reshape(2) + self.point_size * CANONICAL

    def _start(self, arr: np.ndarray, region: np.ndarray) -> None:
        points = parse_region(region, arr.shape[1], arr.shape[0])
        self._good = TrackState(points, region_center(points), True, 1.0)
        self._before = None
        self.lost = None

    def initialize(self, frame: Frame | np.ndarray, region: np.ndarray) -> None:
        """Start on ``region`` in ``frame``: a new template for the tracker and the detectors."""
        arr = frame_array(frame)
        self.tracker.initialize(arr, region)
        self._start(arr, region)
        quad = self._quad(self._good.corners)
        self.detector.remember(arr, quad)
        if self.redetector is not None:
            self.redetector.remember(arr, quad)

    def reinitialize(self, frame: Frame | np.ndarray, region: np.ndarray) -> None:
        """Continue from ``region`` in ``frame``, keeping every template (see the protocol)."""
        arr = frame_array(frame)
        self.tracker.reinitialize(arr, region)
        self._start(arr, region)

    def update(self, frame: Frame | np.ndarray) -> TrackState:
        if self._good is None:
            raise RuntimeError("update() before initialize()")
        arr = frame_array(frame)
        if self.lost is not None:
            return self._reacquire(arr)
        state = self.tracker.update(arr)
        reason = self._judge(arr, state)
        if reason is not None and self._before is not None:
            state, reason = self._predicted(arr, state, reason)
        if reason is None:
            self._before, self._good = self._good.corners, state
            return state
        self.lost = reason
        log.debug("lost: %s", reason)
        self.tracker.reinitialize(arr, self._good.corners)
        return self._lost_state(state.score)

    def _predicted(
        self, arr: np.ndarray, state: TrackState, reason: str
    ) -> tuple[TrackState, str | None]:
        """(state, reason) of a second fit from the last good corners moved on by the last
        frame's motion (a fast target's first guess may be too far off), or the first ones."""
        start = 2.0 * self._good.corners - self._before
        if len(start) != 4 or np.allclose(start, self._good.corners, atol=0.5):
            return state, reason
        try:
            self.tracker.reinitialize(arr, start)
        except ParameterError:
            return state, reason
        retry = self.tracker.update(arr)
        again = self._judge(arr, retry)
        return (retry, None) if again is None else (state, reason)

    def _judge(self, arr: np.ndarray, state: TrackState) -> str | None:
        if not state.ok:
            return state.reason or "the tracker reported a loss"
        return self.detector.check(arr, self._quad(state.corners), self._quad(self._good.corners))

    def _lost_state(self, score: float) -> TrackState:
        good = self._good
        return TrackState(good.corners, good.center, False, float(score), reason=self.lost)

    def _reacquire(self, arr: np.ndarray) -> TrackState:
        """Retry from the last good pose, then from a global detection; verified or lost."""
        state = self._attempt(arr, self._good.corners)
        if state is None and self.redetector is not None:
            detected = self.redetector.detect(arr, self._quad(self._good.corners))
            if detected is not None:
                state = self._attempt(arr, detected)
        if state is None:
            self.tracker.reinitialize(arr, self._good.corners)
            return self._lost_state(self.detector.last_vote)
        self._good, self._before, self.lost = state, None, None
        return replace(state, status="redetected")

    def _attempt(self, arr: np.ndarray, corners: np.ndarray) -> TrackState | None:
        """The wrapped tracker's pose refined from ``corners`` on this frame, or ``corners``
        themselves, if one passes the detector's ``verify``."""
        try:
            self.tracker.reinitialize(arr, corners)
        except ParameterError:  # e.g. a detection partly outside the image for a box tracker
            return None
        refined = self.tracker.update(arr)
        if refined.ok and self.detector.verify(arr, self._quad(refined.corners)) is None:
            return refined
        if len(corners) == 4 and self.detector.verify(arr, corners) is None:
            self.tracker.reinitialize(arr, corners)
            return TrackState(corners, region_center(corners), True, self.detector.last_vote)
        return None
