"""The depth feature of a tracked region (seed eq. 3.4): the median valid depth over it."""

from __future__ import annotations

import cv2
import numpy as np

OCCLUDER_GAP = 0.02  # m: a pixel this much nearer than where the target is seen is an occluder


def region_depth(
    depth: np.ndarray, corners: np.ndarray, radius: int = 3, seen: np.ndarray | None = None
) -> float:
    """Median valid depth (m) over the tracked region: inside the quadrilateral ``corners``
    (4, 2), or a (2 radius + 1)^2 window around a point (1, 2); NaN if no pixel is valid.

    ``seen`` (K, 2) are the pixels where the tracker saw the target itself
    (:attr:`~uvs.protocols.TrackState.seen`): pixels of the region nearer than the nearest of
    them by more than ``OCCLUDER_GAP`` plus the depth span they cover (a slanted target reaches
    nearer where it is hidden) belong to something in front of the target and do not count. A
    seen pixel far off the others' depth (a matching cell's centre on an occluder's edge) does not
    count as the target's."""
    h, w = depth.shape
    if len(corners) == 1:
        u, v = np.round(corners[0]).astype(int)
        corners = np.array([[u - radius, v - radius], [u + radius, v + radius]])
    low = np.clip(np.floor(corners.min(axis=0)).astype(int), 0, [w - 1, h - 1])
    high = np.clip(np.ceil(corners.max(axis=0)).astype(int) + 1, 1, [w, h])
    window = depth[low[1] : high[1], low[0] : high[0]]
    if len(corners) == 4:
        mask = np.zeros(window.shape, np.uint8)
        cv2.fillConvexPoly(mask, np.round(corners - low).astype(np.int32), 1)
        window = window[mask.astype(bool)]
    valid = window[np.isfinite(window)]
    if seen is not None and len(seen):
        u, v = np.clip(np.round(seen).astype(int), 0, [w - 1, h - 1]).T
        target = _consistent(depth[v, u])
        if target.size:  # the target may reach as much nearer again as it spans where seen
            span = float(target.max() - target.min())
            valid = valid[valid >= target.min() - span - OCCLUDER_GAP]
    return float(np.median(valid)) if valid.size else float("nan")


def _consistent(depths: np.ndarray) -> np.ndarray:
    """The valid ``depths`` within 3 robust sigmas (at least ``OCCLUDER_GAP``) of their median."""
    depths = depths[np.isfinite(depths)]
    if not depths.size:
        return depths
    median = np.median(depths)
    sigma = 1.4826 * np.median(np.abs(depths - median))
    return depths[np.abs(depths - median) <= max(3.0 * sigma, OCCLUDER_GAP)]
