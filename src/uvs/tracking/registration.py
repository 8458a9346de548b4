"""A registration tracker: a search method behind the :class:`~uvs.protocols.Tracker` protocol,
with frame handling and failure detection."""

from __future__ import annotations

import logging

import numpy as np

from uvs.errors import ParameterError
from uvs.protocols import Frame, TrackState
from uvs.tracking.images import frame_array, region_image
from uvs.tracking.parts import SearchMethod
from uvs.tracking.problem import corners
from uvs.tracking.regions import parse_region, region_center, shape_problem, square_around
from uvs.tracking.ssm import quad_homography

log = logging.getLogger(__name__)


class RegistrationTracker:
    """Tracks a planar region by registering the template to each frame with ``search``.

    ``update`` reports ``ok = False`` when the result is degenerate, its centre leaves the image,
    or its AM similarity falls below ``min_score``; the state then carries the last good corners
    and the tracker starts the next frame from there. ``reinitialize`` moves it onto a new region
    (which may reach beyond the image) keeping the template taken by ``initialize``.
    """

    def __init__(
        self,
        search: SearchMethod,
        min_score: float,
        blur_sigma: float = 1.0,
        point_size: float = 40.0,
        margin: float = 0.3,
    ) -> None:
        self.search, self.min_score = search, min_score
        self.blur_sigma, self.point_size, self.margin = blur_sigma, point_size, margin
        self.iterations = 0  # of the last update
        self._H: np.ndarray | None = None

    def _corners(self, arr: np.ndarray, region: np.ndarray) -> np.ndarray:
        h, w = arr.shape[:2]
        parsed = parse_region(region, w, h)
        return square_around(parsed, self.point_size, w, h) if len(parsed) == 1 else parsed

    def _placed(self, arr: np.ndarray, region: np.ndarray) -> np.ndarray:
        """``region`` as corners for ``reinitialize``: a convex quadrilateral anywhere, or a point
        in the image."""
        quad = np.asarray(region, dtype=float)
        if quad.shape != (4, 2):
            return self._corners(arr, region)
        problem = shape_problem(quad)
        if problem is not None:
            raise ParameterError("region", region, problem)
        return quad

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
        self._H = quad_homography(self._placed(frame_array(frame), region))

    def update(self, frame: Frame | np.ndarray) -> TrackState:
        if self._H is None:
            raise RuntimeError("update() before initialize()")
        arr = frame_array(frame)
        image = region_image(arr, corners(self._H), self.margin, self.blur_sigma)
        H, self.iterations = self.search.search(image, self._H)
        quad = corners(H)
        problem = shape_problem(quad)
        if problem is None and not _inside(region_center(quad), arr):
            problem = "the centre left the image"
        score = float(self.search.similarity(image, H)) if problem is None else -np.inf
        if problem is None and score >= self.min_score:
            self._H = H
            return TrackState(quad, region_center(quad), True, score)
        reason = f"not {problem}" if problem else f"score {score:.3f} < {self.min_score}"
        log.debug("lost: %s", reason)
        good = corners(self._H)
        return TrackState(good, region_center(good), False, score, reason=reason)


def _inside(point: np.ndarray, arr: np.ndarray) -> bool:
    h, w = arr.shape[:2]
    return bool(0 <= point[0] <= w - 1 and 0 <= point[1] <= h - 1)
