"""Shared fixtures for the tracking tests: real scikit-image pictures and known warps."""

from __future__ import annotations

import cv2
import numpy as np
from skimage import data

from uvs.tracking.ssm import homography, project

SQUARE = np.array([[200.0, 150.0], [300.0, 150.0], [300.0, 250.0], [200.0, 250.0]])


def picture(name: str = "camera") -> np.ndarray:
    """A scikit-image picture (uint8, grey or RGB) cropped to 480 x 640 at most."""
    return getattr(data, name)()[:480, :640]


def moved(
    image: np.ndarray, corners: np.ndarray, shift: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``image`` warped so that ``corners`` move by ``shift`` (4, 2): (new image, new corners)."""
    K = homography(corners, corners + shift)
    h, w = image.shape[:2]
    warped = cv2.warpPerspective(image, K, (w, h), flags=cv2.INTER_CUBIC)
    return warped, project(K, corners)


def corner_error(a: np.ndarray, b: np.ndarray) -> float:
    """RMS corner distance (px)."""
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))
