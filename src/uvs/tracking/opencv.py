"""OpenCV's trackers behind the :class:`~uvs.protocols.Tracker` protocol.

- :class:`LKTracker`: pyramidal Lucas-Kanade (``calcOpticalFlowPyrLK``) on a point, or on a grid of
  points inside a 4-corner region whose motion a RANSAC homography fit turns into new corners;
  points failing the forward-backward check are dropped.
- :class:`BoxTracker`: CSRT, KCF, MIL and the legacy MOSSE, which track an axis-aligned box; the
  region's corners follow the box's translation and scale.
- :class:`ECCTracker`: ``findTransformECC`` with a homography, an external registration baseline.

CSRT, KCF and MOSSE ship in opencv-contrib (``opencv-contrib-python-headless``); the plain
``opencv-python`` wheels of OpenCV 5 have only MIL and the DNN trackers (which need model files).
"""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np

from uvs.errors import ParameterError, choice
from uvs.protocols import Frame, TrackState
from uvs.tracking.images import bgr_uint8, frame_array, grey_float, grey_uint8
from uvs.tracking.regions import (
    CANONICAL,
    parse_region,
    region_center,
    shape_problem,
    square_around,
)
from uvs.tracking.ssm import homography, project, quad_homography


def _box_factories() -> dict[str, Callable[[], object]]:
    factories: dict[str, Callable[[], object]] = {}
    for name, attr in (("csrt", "TrackerCSRT"), ("kcf", "TrackerKCF"), ("mil", "TrackerMIL")):
        if hasattr(cv2, attr):
            factories[name] = getattr(cv2, attr).create
    legacy = getattr(cv2, "legacy", None)
    if legacy is not None and hasattr(legacy, "TrackerMOSSE"):
        factories["mosse"] = legacy.TrackerMOSSE.create
    return factories


BOX_TRACKERS = _box_factories()


def _state(
    arr: np.ndarray, points: np.ndarray, good: np.ndarray, ok: bool, score: float
) -> TrackState:
    """The state of a new estimate ``points`` in ``arr``; if it is not ok, of the last ``good``."""
    reason = "" if ok else "OpenCV's tracker reported a loss"
    if not reason and len(points) == 4 and shape_problem(points) is not None:
        reason = f"not {shape_problem(points)}"
    centre = region_center(points)
    h, w = arr.shape[:2]
    if not reason and not (0 <= centre[0] <= w - 1 and 0 <= centre[1] <= h - 1):
        reason = "the centre left the image"  # also catches non-finite points
    if reason:
        return TrackState(good, region_center(good), False, float(score), reason=reason)
    return TrackState(points, centre, True, float(score))


def _placed(
    arr: np.ndarray, region: np.ndarray, template: np.ndarray, quad: np.ndarray
) -> np.ndarray:
    """``arr`` with ``template`` (its region at ``quad``) warped onto ``region`` (4, 2): how
    trackers that learn from a frame restart at a new place keeping their first template."""
    h, w = arr.shape[:2]
    K = homography(quad, region)
    warped = cv2.warpPerspective(template, K, (w, h), flags=cv2.INTER_LINEAR)
    inside = np.zeros(template.shape[:2], np.uint8)
    cv2.fillConvexPoly(inside, np.round(quad).astype(np.int32), 1)
    mask = cv2.warpPerspective(inside, K, (w, h), flags=cv2.INTER_NEAREST) > 0
    out = arr.copy()
    out[mask] = warped[mask]
    return out


def _square(points: np.ndarray, side: float) -> np.ndarray:
    """4 corners: ``points`` itself, or the square of ``side`` px around a point (1, 2)."""
    return points if len(points) == 4 else points.reshape(2) + side * CANONICAL


class LKTracker:
    """Pyramidal LK with a forward-backward check (``fb_threshold`` px)."""

    def __init__(
        self, grid: int = 10, fb_threshold: float = 1.0, window: int = 21, levels: int = 3
    ) -> None:
        self.grid, self.fb_threshold = grid, fb_threshold
        self.params = dict(
            winSize=(window, window),
            maxLevel=levels,
            criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01),
        )
        axis = np.linspace(-0.4, 0.4, grid)
        gx, gy = np.meshgrid(axis, axis)
        self._unit_grid = np.stack([gx.ravel(), gy.ravel()], axis=1)

    def initialize(self, frame: Frame | np.ndarray, region: np.ndarray) -> None:
        arr = frame_array(frame)
        self.points = parse_region(region, arr.shape[1], arr.shape[0])
        self.previous = grey_uint8(arr)
        self.template, self.template_quad = self.previous, self._quad(self.points)

    def _quad(self, points: np.ndarray) -> np.ndarray:
        return _square(points, 2.0 * self.params["winSize"][0])

    def reinitialize(self, frame: Frame | np.ndarray, region: np.ndarray) -> None:
        """Continue from ``region`` in ``frame``: LK's reference becomes ``frame`` with the first
        template placed on ``region``."""
        arr = frame_array(frame)
        points = parse_region(region, arr.shape[1], arr.shape[0])
        grey = grey_uint8(arr)
        self.previous = _placed(grey, self._quad(points), self.template, self.template_quad)
        self.points = points

    def _track(
        self, before: np.ndarray, after: np.ndarray, pts: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        p0 = pts.astype(np.float32).reshape(-1, 1, 2)
        p1, st1, _ = cv2.calcOpticalFlowPyrLK(before, after, p0, None, **self.params)
        back, st2, _ = cv2.calcOpticalFlowPyrLK(after, before, p1, None, **self.params)
        fb = np.linalg.norm(back - p0, axis=2).ravel()
        good = (st1.ravel() == 1) & (st2.ravel() == 1) & (fb < self.fb_threshold)
        return p1.reshape(-1, 2).astype(float), good

    def update(self, frame: Frame | np.ndarray) -> TrackState:
        arr = frame_array(frame)
        grey = grey_uint8(arr)
        if len(self.points) == 1:
            moved, good = self._track(self.previous, grey, self.points)
            ok, score, new = bool(good[0]), float(good[0]), moved
        else:
            H = quad_homography(self.points)
            src = project(H, self._unit_grid)
            moved, good = self._track(self.previous, grey, src)
            score = float(good.mean())
            K = None
            if good.sum() >= 4:
                K, _ = cv2.findHomography(src[good], moved[good], cv2.RANSAC, 2.0)
            ok = K is not None
            new = project(K, self.points) if ok else self.points
        state = _state(arr, new, self.points, ok, score)
        if state.ok:
            self.points, self.previous = new, grey
        return state


class BoxTracker:
    """An OpenCV box tracker (csrt, kcf, mil, mosse) on the region's bounding box."""

    def __init__(self, name: str, point_size: float = 40.0) -> None:
        if name not in BOX_TRACKERS:
            available = ", ".join(sorted(BOX_TRACKERS)) or "none"
            raise ParameterError(
                "tracker",
                name,
                f"an OpenCV tracker this cv2 build provides ({available}); "
                "CSRT, KCF and MOSSE need opencv-contrib-python-headless",
            )
        self.name, self.point_size = name, point_size

    def initialize(self, frame: Frame | np.ndarray, region: np.ndarray) -> None:
        arr = frame_array(frame)
        self._start(bgr_uint8(arr), parse_region(region, arr.shape[1], arr.shape[0]))
        self.template, self.template_quad = bgr_uint8(arr), _square(self.points, self.point_size)

    def reinitialize(self, frame: Frame | np.ndarray, region: np.ndarray) -> None:
        """Continue from ``region`` in ``frame``: the box model is learned again from ``frame``
        with the first template placed on ``region``."""
        arr = frame_array(frame)
        points = parse_region(region, arr.shape[1], arr.shape[0])
        quad = _square(points, self.point_size)
        self._start(_placed(bgr_uint8(arr), quad, self.template, self.template_quad), points)

    def _start(self, bgr: np.ndarray, points: np.ndarray) -> None:
        h, w = bgr.shape[:2]
        self.points = points
        self.shape = points - points.mean(axis=0)  # a point region keeps a zero offset
        box = square_around(points, self.point_size, w, h) if len(points) == 1 else points
        lo = np.floor(box.min(axis=0))
        size = np.ceil(box.max(axis=0)) - lo
        self.box_size = size
        self.tracker = BOX_TRACKERS[self.name]()
        self.tracker.init(bgr, tuple(int(v) for v in (*lo, *size)))

    def update(self, frame: Frame | np.ndarray) -> TrackState:
        arr = frame_array(frame)
        found, box = self.tracker.update(bgr_uint8(arr))
        x, y, bw, bh = (float(v) for v in box)
        scale = np.array([bw, bh]) / self.box_size
        points = np.array([x + bw / 2, y + bh / 2]) + self.shape * scale
        state = _state(arr, points, self.points, bool(found), float(found))
        if state.ok:
            self.points = points
        return state


ECC_SSMS = {"homography": cv2.MOTION_HOMOGRAPHY, "affine": cv2.MOTION_AFFINE}


class ECCTracker:
    """``findTransformECC`` (``ssm`` homography or affine) against the first template."""

    def __init__(
        self,
        max_iterations: int = 30,
        epsilon: float = 1e-4,
        min_score: float = 0.5,
        ssm: str = "homography",
    ) -> None:
        self.criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, max_iterations, epsilon)
        self.min_score = min_score
        self.motion = ECC_SSMS[choice("ssm", ssm, ECC_SSMS)]
        self.rows = 3 if ssm == "homography" else 2

    def initialize(self, frame: Frame | np.ndarray, region: np.ndarray) -> None:
        arr = frame_array(frame)
        quad = parse_region(region, arr.shape[1], arr.shape[0])
        if len(quad) != 4:
            raise ParameterError("region", region, "4 corners (ECC registers a region)")
        lo = np.floor(quad.min(axis=0)).astype(int)
        hi = np.ceil(quad.max(axis=0)).astype(int) + 1
        self.template = grey_float(arr[lo[1] : hi[1], lo[0] : hi[0]])
        self.template_quad = quad - lo  # the region in template pixels
        self.warp = np.array([[1, 0, lo[0]], [0, 1, lo[1]], [0, 0, 1]], np.float32)[: self.rows]
        self.quad = quad

    def reinitialize(self, frame: Frame | np.ndarray, region: np.ndarray) -> None:
        """Continue from ``region`` in ``frame`` with the first template."""
        arr = frame_array(frame)
        quad = parse_region(region, arr.shape[1], arr.shape[0])
        if len(quad) != 4:
            raise ParameterError("region", region, "4 corners (ECC registers a region)")
        self.warp = homography(self.template_quad, quad).astype(np.float32)[: self.rows]
        self.quad = quad

    def update(self, frame: Frame | np.ndarray) -> TrackState:
        arr = frame_array(frame)
        grey = grey_float(arr)
        try:
            score, warp = cv2.findTransformECC(
                self.template, grey, self.warp.copy(), self.motion, self.criteria, None, 5
            )
        except cv2.error:  # raised when ECC diverges
            score, warp = -1.0, self.warp
        full = np.vstack([warp, [0.0, 0.0, 1.0]]) if self.rows == 2 else warp.astype(float)
        quad = project(full, self.template_quad)
        state = _state(arr, quad, self.quad, score >= self.min_score, score)
        if state.ok:
            self.warp, self.quad = warp, quad
        return state
