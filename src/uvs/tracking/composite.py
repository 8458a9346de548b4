"""Search methods made of other search methods: cascade, parallel, pyramid, and the patch grid
that LMES uses (small trackers whose motions a robust fit turns into one warp)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import cv2
import numpy as np

from uvs.errors import choice
from uvs.tracking.images import Image
from uvs.tracking.parts import SearchMethod
from uvs.tracking.problem import Model, corners
from uvs.tracking.ssm import project, quad_homography


class Cascade(SearchMethod):
    """Each stage refines the previous stage's result (e.g. PF then FCLK: "PFFC")."""

    def __init__(self, stages: Sequence[SearchMethod]) -> None:
        self.stages = list(stages)

    def setup(self, image: Image, H: np.ndarray) -> None:
        for stage in self.stages:
            stage.setup(image, H)

    def search(self, image: Image, H: np.ndarray) -> tuple[np.ndarray, int]:
        total = 0
        for stage in self.stages:
            H, iterations = stage.search(image, H)
            total += iterations
        return H, total

    def similarity(self, image: Image, H: np.ndarray) -> float:
        return self.stages[-1].similarity(image, H)


class Parallel(SearchMethod):
    """Every member searches from the same start; the most similar result wins."""

    def __init__(self, members: Sequence[SearchMethod]) -> None:
        self.members = list(members)

    def setup(self, image: Image, H: np.ndarray) -> None:
        for member in self.members:
            member.setup(image, H)

    def search(self, image: Image, H: np.ndarray) -> tuple[np.ndarray, int]:
        results = [member.search(image, H) for member in self.members]
        scores = [m.similarity(image, h) for m, (h, _) in zip(self.members, results, strict=True)]
        best = int(np.argmax(scores))
        return results[best][0], sum(iterations for _, iterations in results)

    def similarity(self, image: Image, H: np.ndarray) -> float:
        return max(member.similarity(image, H) for member in self.members)


class Pyramid(SearchMethod):
    """Coarse-to-fine: level ``l`` searches the image shrunk by ``scale ** l``, coarsest first."""

    def __init__(self, levels: Sequence[SearchMethod], scale: float = 0.5) -> None:
        self.levels, self.scale = list(levels), scale

    def _images(self, image: Image) -> list[Image]:
        images = [image]
        for _ in self.levels[1:]:
            images.append(images[-1].downscaled(self.scale))
        return images

    def setup(self, image: Image, H: np.ndarray) -> None:
        for level, level_image in zip(self.levels, self._images(image), strict=True):
            level.setup(level_image, H)

    def search(self, image: Image, H: np.ndarray) -> tuple[np.ndarray, int]:
        total = 0
        pairs = zip(self.levels, self._images(image), strict=True)
        for level, level_image in reversed(list(pairs)):
            H, iterations = level.search(level_image, H)
            total += iterations
        return H, total

    def similarity(self, image: Image, H: np.ndarray) -> float:
        return self.levels[0].similarity(image, H)


FITS = ("lmeds", "ransac")


class PatchGrid(SearchMethod):
    """A ``grid`` x ``grid`` array of small patch trackers (any SSM, usually translation) inside
    the region; the patches' new centres are fitted by a robust (LMedS or RANSAC) estimate of the
    region's SSM, in unit-square coordinates so the state stays in the SSM's family."""

    def __init__(
        self,
        model: Model,
        make_patch: Callable[[], SearchMethod],
        grid: int = 5,
        fit: str = "lmeds",
        ransac_threshold: float = 2.0,
    ) -> None:
        self.model, self.grid = model, grid
        self.fit, self.ransac_threshold = choice("fit", fit, FITS), ransac_threshold
        cell = 1.0 / grid
        axis = (np.arange(grid) + 0.5) * cell - 0.5
        gx, gy = np.meshgrid(axis, axis)
        self.centres = np.stack([gx.ravel(), gy.ravel()], axis=1)
        unit = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]) * cell
        self.placements = quad_homography(self.centres[:, None] + unit)  # patch square -> cell
        self.patches = [make_patch() for _ in self.centres]

    def setup(self, image: Image, H: np.ndarray) -> None:
        for patch, placement in zip(self.patches, self.placements, strict=True):
            patch.setup(image, H @ placement)

    def search(self, image: Image, H: np.ndarray) -> tuple[np.ndarray, int]:
        moved, total = np.empty_like(self.centres), 0
        for k, (patch, placement) in enumerate(zip(self.patches, self.placements, strict=True)):
            H_patch, iterations = patch.search(image, H @ placement)
            moved[k] = project(H_patch, np.zeros((1, 2)))[0]
            total += iterations
        M = self._robust_fit(self.centres, project(np.linalg.inv(H), moved), H)
        return (H if M is None else H @ M), total

    def _robust_fit(self, src: np.ndarray, dst: np.ndarray, H: np.ndarray) -> np.ndarray | None:
        if not np.all(np.isfinite(dst)):
            return None
        quad = corners(H)
        side = float(np.mean(np.linalg.norm(quad - np.roll(quad, 1, axis=0), axis=1)))
        method = cv2.LMEDS if self.fit == "lmeds" else cv2.RANSAC
        threshold = self.ransac_threshold / max(side, 1.0)
        src32, dst32 = src.astype(np.float32), dst.astype(np.float32)
        name = self.model.ssm.name
        if name == "homography":
            M, _ = cv2.findHomography(src32, dst32, method, threshold)
        elif name in ("affine", "similarity"):
            estimate = cv2.estimateAffine2D if name == "affine" else cv2.estimateAffinePartial2D
            A, _ = estimate(src32, dst32, method=method, ransacReprojThreshold=threshold)
            M = None if A is None else np.vstack([A, [0.0, 0.0, 1.0]])
        else:  # translation: the median displacement is its least-median-of-squares estimate
            M = self.model.ssm.matrix(np.median(dst - src, axis=0))
        return None if M is None else self.model.ssm.matrix(self.model.ssm.params(M))

    def similarity(self, image: Image, H: np.ndarray) -> float:
        scores = [
            p.similarity(image, H @ q) for p, q in zip(self.patches, self.placements, strict=True)
        ]
        return float(np.median(scores))
