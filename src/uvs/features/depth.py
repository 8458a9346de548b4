"""The depth feature of a tracked region (seed eq. 3.4): the median valid depth over it.

An occluder in front of part of the region (a pipe, a hand) is a separate surface in depth. Given
the region's depth a frame before (``near``), the depths are split where they jump by more than
``GAP`` and the median is taken over the surface nearest that depth, so a target mostly hidden
keeps its own depth instead of the occluder's.
"""

from __future__ import annotations

import cv2
import numpy as np

GAP = 0.03  # m: a jump between neighbouring sorted depths that separates two surfaces
MIN_SHARE = 0.05  # of the valid pixels: a smaller surface is noise, not the target


def region_depth(
    depth: np.ndarray, corners: np.ndarray, radius: int = 3, near: float | None = None
) -> float:
    """Median valid depth (m) over the tracked region: inside the quadrilateral ``corners``
    (4, 2), or a (2 radius + 1)^2 window around a point (1, 2); with ``near`` (m), over the
    surface nearest it (see the module); NaN if no pixel is valid."""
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
    if not valid.size:
        return float("nan")
    if near is None or not np.isfinite(near):
        return float(np.median(valid))
    return float(np.median(_surface_near(np.sort(valid), near)))


def _surface_near(z: np.ndarray, near: float) -> np.ndarray:
    """The run of sorted depths ``z`` without a jump over :data:`GAP` whose median is nearest
    ``near``, among those holding at least :data:`MIN_SHARE` of them (all of ``z`` if none)."""
    cuts = np.flatnonzero(np.diff(z) > GAP) + 1
    surfaces = [s for s in np.split(z, cuts) if s.size >= MIN_SHARE * z.size]
    if not surfaces:
        return z
    return min(surfaces, key=lambda s: abs(float(np.median(s)) - near))
