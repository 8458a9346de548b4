"""Appearance models (AMs): how a warped patch is compared with the template.

Each AM normalises sampled intensities into a vector ``z`` (and transforms pixel Jacobians the same
way), so every search method minimises ``||z(I(w(x, p))) - z(T)||^2`` by Gauss-Newton whatever the
AM. Similarity is on a common scale, higher is better, 1 = identical:

- SSD: ``z`` is the intensities (0..1); similarity = 1 - RMS difference.
- ZNCC (MTF's NCC): ``z`` is zero-mean, unit-variance; similarity = the zero-mean normalised
  cross-correlation, invariant to gain and bias changes.
"""

from __future__ import annotations

import numpy as np

from uvs.errors import choice
from uvs.tracking.parts import AppearanceModel


class SSD(AppearanceModel):
    """Sum of squared differences."""

    name = "ssd"
    min_score = 0.85  # RMS difference above 0.15 (38 grey levels): lost

    def normalize(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(z, scale) for sampled values (..., N)."""
        return values, np.ones(values.shape[:-1] + (1,))

    def jacobian(self, z: np.ndarray, scale: np.ndarray, J: np.ndarray) -> np.ndarray:
        """dz/dp from dvalues/dp ``J`` (n, N) at a patch normalised to ``z``."""
        return J

    def similarity(self, z: np.ndarray, zt: np.ndarray) -> np.ndarray:
        return 1.0 - np.sqrt(np.mean((z - zt) ** 2, axis=-1))


class ZNCC(AppearanceModel):
    """Zero-mean normalised cross-correlation."""

    name = "ncc"
    min_score = 0.5

    def normalize(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        centred = values - values.mean(axis=-1, keepdims=True)
        scale = np.sqrt(np.mean(centred**2, axis=-1, keepdims=True)) + 1e-9
        return centred / scale, scale

    def jacobian(self, z: np.ndarray, scale: np.ndarray, J: np.ndarray) -> np.ndarray:
        centred = J - J.mean(axis=1, keepdims=True)
        return (centred - np.outer(centred @ z, z) / len(z)) / scale

    def similarity(self, z: np.ndarray, zt: np.ndarray) -> np.ndarray:
        return np.mean(z * zt, axis=-1)


AMS: dict[str, type[AppearanceModel]] = {"ssd": SSD, "ncc": ZNCC, "zncc": ZNCC}


def make_am(name: str) -> AppearanceModel:
    """The AM called ``name`` (ssd, ncc = zncc)."""
    return AMS[choice("am", name, AMS)]()
