"""The one depth colour map: viridis reversed, so nearer is lighter (the seed's Figure 3.1).

Waypoints on the live overlay and in the plots, their legend and colour bar, and ``uvs sim``'s
depth images all take their colours from :data:`DEPTH_CMAP`.
"""

from __future__ import annotations

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import Normalize

DEPTH_CMAP = colormaps["viridis_r"]  # reversed: the nearest depth gets the lightest colour


def depth_norm(depths: np.ndarray) -> Normalize:
    """Maps the smallest of ``depths`` to 0 and the largest to 1."""
    return Normalize(float(np.min(depths)), float(np.max(depths)))


def depth_colors(depths: np.ndarray) -> np.ndarray:
    """(N, 4) RGBA colours for N depths (m), spread over their own range; nearer is lighter."""
    depths = np.asarray(depths, dtype=float).ravel()
    return DEPTH_CMAP(depth_norm(depths)(depths))


def depth_image(depth: np.ndarray, max_depth: float = 4.0) -> np.ndarray:
    """A depth image (m, NaN invalid) as (H, W, 3) RGB ``uint8`` over [0, max_depth] m;
    invalid pixels black."""
    valid = np.isfinite(depth)
    rgb = DEPTH_CMAP(Normalize(0.0, max_depth, clip=True)(np.where(valid, depth, 0.0)), bytes=True)
    rgb = np.ascontiguousarray(rgb[..., :3])
    rgb[~valid] = 0
    return rgb
