"""A registration tracker: a search method behind the :class:`~uvs.protocols.Tracker` protocol,
with frame handling and failure detection."""

from __future__ import annotations

import logging

import numpy as np

from uvs.protocols import Frame, TrackState
from uvs.tracking.images import frame_array, region_image
from uvs.tracking.parts import SearchMethod
from uvs.tracking.problem import corners
from uvs.tracking.regions import parse_region, quad_problem, region_center, square_around
from uvs.tracking.ssm import quad_homography

log = logging.getLogger(__name__)


class RegistrationTracker:
    """Tracks a planar region by registering the template to each frame with ``search``.

    ``update`` reports ``ok = False`` when the result is degenerate, leaves the image, or its AM
    similarity falls below ``min_score``; the tracker then falls back to its last good state for
    the next frame. ``reinitialize`` moves it onto a new region keeping the template it has.
    """

    def __init__(
        self,
        search: SearchMethod,
        min_score: float,
        blur_sigma: float = 1.0,
        point_size: float = 40.0,
        margin: float = 0.5,
    ):
        self.search, self.min_score = search, min_score
        self.blur_sigma, self.point_size, self.margin = blur_sigma, point_size, margin
        self.iterations = 0  # of the last update
        self._H: np.ndarray | None = None

    def _corners(self, arr: np.ndarray, region: np.ndarray) -> np.ndarray:
        h, w = arr.shape[:2]
        parsed = parse_region(region, w, h)
        return square_around(parsed, self.point_size, w, h) if len(parsed) == 1 else parsed

    def initialize(self, frame: Frame | np.ndarray, region: np.ndarray) -> None:
        """Take a new template from ``frame`` at ``region`` (a point or 4 corners)."""
        arr = frame_array(frame)
        quad = self._corners(arr, region)
        self._H = quad_homography(quad)
        self.search.setup(region_image(arr, quad, self.margin, self.blur_sigma), self._H)

    def reinitialize(self, frame: Frame | np.ndarray, region: np.ndarray) -> None:
        """Restart at ``region`` with the current (last good) template, e.g. after a detection."""
        if self._H is None:
            self.initialize(frame, region)
            return
        quad = self._corners(frame_array(frame), region)
        self._H = quad_homography(quad)

    def update(self, frame: Frame | np.ndarray) -> TrackState:
        if self._H is None:
            raise RuntimeError("update() before initialize()")
        arr = frame_array(frame)
        image = region_image(arr, corners(self._H), self.margin, self.blur_sigma)
        H, self.iterations = self.search.search(image, self._H)
        quad = corners(H)
        problem = quad_problem(quad, arr.shape[1], arr.shape[0])
        score = float(self.search.similarity(image, H)) if problem is None else -np.inf
        ok = problem is None and score >= self.min_score
        if ok:
            self._H = H
        else:
            log.debug("lost: %s", problem or f"score {score:.3f} < {self.min_score}")
        return TrackState(quad, region_center(quad), ok, score)
