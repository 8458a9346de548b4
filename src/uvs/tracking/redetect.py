"""Global re-detection: where is the template in a whole frame? The caller verifies the pose
(:meth:`.guard.FailureDetector.verify`) and refines it.

- :class:`MatchDetector` (the default): the template, drawn in the last good pose's shape and in
  its own (the last pose may be distorted) at several scales, matched by normalised
  cross-correlation (``cv2.matchTemplate``) over the frame shrunk so the target is ~``target``
  px wide: a few milliseconds per 640x480 frame per shape.
- :class:`KeypointDetector`: SIFT or ORB keypoints of the template matched anywhere (Lowe's ratio
  test) and a MAGSAC++ homography; handles any rotation and perspective but costs 0.2-0.45 s per
  640x480 frame (SIFT, loaded 2-core machine), and ORB finds too few features on smooth targets
  over busy backgrounds.

Both take ``remember(arr, corners)`` and ``detect(arr, last) -> corners | None``.
"""

from __future__ import annotations

import itertools

import cv2
import numpy as np

from uvs.errors import choice
from uvs.tracking.images import grey_uint8
from uvs.tracking.problem import corners as state_corners
from uvs.tracking.ssm import project, quad_homography

KEYPOINTS = ("orb", "sift")


class KeypointDetector:
    """Finds the region taken at ``remember`` in a new frame: its 4 corners, or None."""

    def __init__(
        self,
        keypoints: str = "orb",
        ratio: float = 0.8,
        min_inliers: int = 10,
        threshold: float = 3.0,
        features: int = 2000,
    ) -> None:
        self.ratio, self.min_inliers, self.threshold = ratio, min_inliers, threshold
        if choice("keypoints", keypoints, KEYPOINTS) == "orb":
            self.features = cv2.ORB_create(nfeatures=features)
            self.matcher = cv2.BFMatcher(cv2.NORM_HAMMING)
        else:
            self.features = cv2.SIFT_create(nfeatures=features)
            self.matcher = cv2.BFMatcher(cv2.NORM_L2)
        self.points = np.empty((0, 2))  # template keypoints in unit-square coordinates
        self.descriptors: np.ndarray | None = None
        self.inliers = 0  # of the last detection

    def remember(self, arr: np.ndarray, corners: np.ndarray) -> None:
        """Take the template's keypoints inside ``corners`` (4, 2) of ``arr``."""
        grey = grey_uint8(arr)
        mask = np.zeros(grey.shape, np.uint8)
        cv2.fillConvexPoly(mask, np.round(corners).astype(np.int32), 255)
        keypoints, descriptors = self.features.detectAndCompute(grey, mask)
        pixels = np.array([k.pt for k in keypoints], dtype=float).reshape(-1, 2)
        self.points = project(np.linalg.inv(quad_homography(corners)), pixels)
        self.descriptors = descriptors

    def detect(self, arr: np.ndarray, last: np.ndarray) -> np.ndarray | None:
        """The template's corners in ``arr``, or None when too few matches agree (``last``, the
        last good corners, is not used)."""
        self.inliers = 0
        if self.descriptors is None or len(self.points) < self.min_inliers:
            return None
        keypoints, descriptors = self.features.detectAndCompute(grey_uint8(arr), None)
        if descriptors is None or len(keypoints) < self.min_inliers:
            return None
        pairs = self.matcher.knnMatch(self.descriptors, descriptors, k=2)
        good = [p[0] for p in pairs if len(p) == 2 and p[0].distance < self.ratio * p[1].distance]
        if len(good) < self.min_inliers:
            return None
        src = self.points[[m.queryIdx for m in good]].astype(np.float32)
        dst = np.array([keypoints[m.trainIdx].pt for m in good], np.float32)
        H, mask = cv2.findHomography(src, dst, cv2.USAC_MAGSAC, self.threshold)
        if H is None:
            return None
        self.inliers = int(mask.sum())
        return state_corners(H) if self.inliers >= self.min_inliers else None


class MatchDetector:
    """Multi-scale NCC template matching over the whole frame (translation and scale)."""

    def __init__(
        self,
        scales: tuple[float, ...] = (0.6, 0.75, 0.9, 1.0, 1.1, 1.25, 1.45, 1.7),
        target: float = 32.0,
        min_score: float = 0.5,
        size: int = 96,
    ) -> None:
        self.scales, self.target, self.min_score, self.size = scales, target, min_score, size
        self.patch = np.empty((0, 0), np.float32)
        self.shape = np.zeros((4, 2))  # the template's own corners about their mean
        self.score = 0.0  # of the last detection

    def remember(self, arr: np.ndarray, corners: np.ndarray) -> None:
        """Take the template: the region at ``corners`` rectified to ``size`` x ``size``."""
        unit = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
        pixels = (unit + 0.5) * self.size - 0.5
        K = cv2.getPerspectiveTransform(corners.astype(np.float32), pixels.astype(np.float32))
        grey = grey_uint8(arr).astype(np.float32)
        self.patch = cv2.warpPerspective(grey, K, (self.size, self.size), flags=cv2.INTER_AREA)
        self.shape = corners - corners.mean(axis=0)

    def detect(self, arr: np.ndarray, last: np.ndarray) -> np.ndarray | None:
        """The best match of the template in the last good pose's shape (``last``) or in the
        template's own, at any place and scale, or None below ``min_score``."""
        self.score = 0.0
        shape = last - last.mean(axis=0)
        side = float(np.mean(np.linalg.norm(shape - np.roll(shape, 1, axis=0), axis=1)))
        shrink = min(1.0, self.target / max(side, 1.0))
        grey = grey_uint8(arr).astype(np.float32)
        small = cv2.resize(grey, None, fx=shrink, fy=shrink, interpolation=cv2.INTER_AREA)
        unit = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]) * self.size
        shapes = [shape] if np.allclose(shape, self.shape, atol=1.0) else [shape, self.shape]
        best = None
        for shape, scale in itertools.product(shapes, self.scales):
            quad = shape * scale * shrink
            low = quad.min(axis=0)
            extent = np.ceil(quad.max(axis=0) - low).astype(int) + 1
            if extent.min() < 6 or np.any(extent >= small.shape[::-1]):
                continue
            K = cv2.getPerspectiveTransform(
                unit.astype(np.float32), (quad - low).astype(np.float32)
            )
            drawn = cv2.warpPerspective(self.patch, K, tuple(extent), flags=cv2.INTER_AREA)
            mask = cv2.warpPerspective(
                np.ones_like(self.patch), K, tuple(extent), flags=cv2.INTER_NEAREST
            )
            scores = cv2.matchTemplate(small, drawn, cv2.TM_CCOEFF_NORMED, mask=mask)
            scores[~np.isfinite(scores)] = -1.0
            _, top, _, (x, y) = cv2.minMaxLoc(scores)
            if best is None or top > best[0]:
                best = (top, (quad - low + [x, y]) / shrink)
        if best is None or best[0] < self.min_score:
            return None
        self.score = float(best[0])
        return best[1] + 0.5 * (1.0 / shrink - 1.0)  # shrunk pixel centres back to frame pixels
