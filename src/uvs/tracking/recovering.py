"""A tracker that knows when it has lost its target and finds it again.

:class:`Recovering` wraps any :class:`~uvs.protocols.Tracker`. Every frame the wrapped tracker
proposes a pose and the :class:`~.guard.FailureDetector` judges it against the template taken at
``initialize``; a rejected pose is never reported: the frame is lost, the state carries the last
good corners with ``ok`` False and the reason, and the wrapped tracker is put back on the last good
pose. A rejected pose gets one more fit, from the last good corners moved on by the last frame's
motion (a fast target may be beyond the search's reach from where it was), and then, with a
``partial`` tracker, a low-DOF fit (e.g. a translation) from the last good corners that keeps the
rest of their warp: a target mostly hidden may leave too few pixels to fit a homography on but
enough to move the last good pose by. Its pose passes the same checks except that less of the
target may show (``FailureDetector.partial_visible``); in full view (``guard.FULL_VIEW``) a kept
shape may be a wrong one, so there it must match as strongly as a re-detected pose. Once
the target is partly hidden it is tried beside an accepted full fit too, and the better-matching
pose is kept (the low-DOF one on a tie). While lost, each frame first retries from the last good
pose, then runs the :mod:`~.redetect` detector over the whole frame; a candidate is refined by the
wrapped tracker on the same frame and must pass the detector's stricter ``verify`` before it is
handed back (status "redetected"). Re-detection runs only while lost. An accepted region's state
carries where the vote saw the target (``TrackState.seen``: the matching cells), which keeps the
depth feature off an occluder.
"""

from __future__ import annotations

import logging
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from uvs.errors import ParameterError
from uvs.protocols import Frame, Tracker, TrackState
from uvs.tracking.guard import FULL_VIEW, FailureDetector
from uvs.tracking.images import frame_array
from uvs.tracking.redetect import KeypointDetector, MatchDetector
from uvs.tracking.regions import CANONICAL, parse_region, region_center

log = logging.getLogger(__name__)


class Fit(NamedTuple):
    """An accepted pose, the detector's vote on it and the share of the target in view."""

    state: TrackState
    vote: float
    visible: float
    partial: bool  # from the low-DOF fit


class Recovering:
    """``tracker`` with failure detection (``detector``), re-detection while lost unless
    ``redetector`` is None, and a low-DOF fallback fit for 4-corner regions unless ``partial`` is
    None. Point regions are judged on a ``point_size`` square around them."""

    def __init__(
        self,
        tracker: Tracker,
        detector: FailureDetector | None = None,
        redetector: MatchDetector | KeypointDetector | None = None,
        point_size: float = 40.0,
        partial: Tracker | None = None,
    ) -> None:
        self.tracker, self.partial = tracker, partial
        self.detector = detector or FailureDetector()
        self.redetector, self.point_size = redetector, point_size
        self.lost: str | None = None  # why the target is lost (None while tracking)
        self._good: TrackState | None = None
        self._before: np.ndarray | None = None  # the good corners a frame before ``_good``
        self._visible = 1.0  # the share of the target's cells in view at ``_good``

    @property
    def iterations(self) -> int:
        """The wrapped tracker's iterations on its last update (0 if it does not count them)."""
        return int(getattr(self.tracker, "iterations", 0))

    def _quad(self, corners: np.ndarray) -> np.ndarray:
        return corners if len(corners) == 4 else corners.reshape(2) + self.point_size * CANONICAL

    def _start(self, arr: np.ndarray, region: np.ndarray) -> None:
        points = parse_region(region, arr.shape[1], arr.shape[0])
        self._good = TrackState(points, region_center(points), True, 1.0)
        self._before, self._visible = None, 1.0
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
        if self.partial is not None:
            self.partial.initialize(arr, quad)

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
        fits = [] if reason is not None else [self._fit(state)]
        # rejected, or partly hidden: a homography is free to drift (it shrinks onto what shows)
        fallback = reason is not None or self._visible < FULL_VIEW
        if self.partial is not None and len(self._good.corners) == 4 and fallback:
            fits += self._partial(arr)
        if fits:  # the best-matching fit; on a tie the low-DOF one
            best = max(reversed(fits), key=lambda fit: fit.vote)
            if best.partial:
                self.tracker.reinitialize(arr, best.state.corners)
            self._before, self._good, self._visible = self._good.corners, best.state, best.visible
            return best.state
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

    def _partial(self, arr: np.ndarray) -> list[Fit]:
        """The low-DOF fit from the last good corners, if the detector accepts it."""
        self.partial.reinitialize(arr, self._good.corners)
        state = self.partial.update(arr)
        if self._judge(arr, state, partial=True) is not None:
            return []
        fit = self._fit(state, partial=True)
        # in full view a kept shape may be a wrong one: it must match as a re-detected pose does
        strong = fit.visible < FULL_VIEW or fit.vote >= self.detector.reacquire_vote
        return [fit] if strong else []

    def _fit(self, state: TrackState, partial: bool = False) -> Fit:
        """``state``, just accepted, with the detector's vote on it and where it saw the target
        (``seen``: the matching cells; regions only)."""
        detector = self.detector
        if len(state.corners) == 4:
            state = replace(state, seen=detector.matched_points(state.corners))
        return Fit(state, detector.last_vote, detector.last_visible, partial)

    def _judge(self, arr: np.ndarray, state: TrackState, partial: bool = False) -> str | None:
        if not state.ok:
            return state.reason or "the tracker reported a loss"
        good = self._quad(self._good.corners)
        return self.detector.check(arr, self._quad(state.corners), good, partial)

    def _lost_state(self, score: float) -> TrackState:
        good = self._good
        return TrackState(good.corners, good.center, False, float(score), reason=self.lost)

    def _reacquire(self, arr: np.ndarray) -> TrackState:
        """Retry from the last good pose, then from a global detection; verified or lost."""
        fit = self._attempt(arr, self._good.corners)
        if fit is None and self.redetector is not None:
            detected = self.redetector.detect(arr, self._quad(self._good.corners))
            if detected is not None:
                fit = self._attempt(arr, detected)
        if fit is None:
            self.tracker.reinitialize(arr, self._good.corners)
            return self._lost_state(self.detector.last_vote)
        self._good, self._visible, self._before, self.lost = fit.state, fit.visible, None, None
        return replace(fit.state, status="redetected")

    def _attempt(self, arr: np.ndarray, corners: np.ndarray) -> Fit | None:
        """The wrapped tracker's pose refined from ``corners`` on this frame, or ``corners``
        themselves, if one passes the detector's ``verify``."""
        try:
            self.tracker.reinitialize(arr, corners)
        except ParameterError:  # e.g. a detection partly outside the image for a box tracker
            return None
        refined = self.tracker.update(arr)
        if refined.ok and self.detector.verify(arr, self._quad(refined.corners)) is None:
            return self._fit(refined)
        if len(corners) == 4 and self.detector.verify(arr, corners) is None:
            self.tracker.reinitialize(arr, corners)
            return self._fit(
                TrackState(corners, region_center(corners), True, self.detector.last_vote)
            )
        return None
