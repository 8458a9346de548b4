"""Failure detection that does not trust a tracker's own score: a patch-grid NCC vote against the
template, the warp's plausibility against the last good pose, and a drop of the similarity below
its running level.

The template and every candidate pose are sampled into the same small canonical patch (the region
warped to ``size`` x ``size`` pixels, anti-aliased first when the region is larger); the patch is
cut into ``cells`` x ``cells`` cells, each scored by zero-mean NCC against the template's cell. An
occluder or a wrong pose fails cells; a correct pose under partial occlusion keeps the visible
cells. Cells outside the image and textureless template cells do not vote, nor do cells a smooth
occluder hides (contrast under ``contrast`` times the template cell's), so a target half behind a
pipe or a ball still passes. The similarity
is the mean cell NCC over the voting cells an occluder does not hide (NCC above ``occluded_ncc``),
so partial occlusion does not lower it; a misregistration does.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from uvs.tracking.images import grey_float
from uvs.tracking.regions import region_center, shape_problem
from uvs.tracking.ssm import quad_homography

FULL_VIEW = 0.9  # this share of the template's cells voting: the target is in full view


@dataclass(frozen=True)
class Appearance:
    """A region's canonical patch: per-cell normalised pixels and which cells vote."""

    cells: np.ndarray  # (cells^2, pixels per cell) zero-mean, unit-variance (0 where flat)
    valid: np.ndarray  # (cells^2,) bool: the cell is inside the image and textured
    spread: np.ndarray  # (cells^2,) the cell's standard deviation (contrast)


def _normalised(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    centred = values - values.mean(axis=-1, keepdims=True)
    spread = np.sqrt(np.mean(centred**2, axis=-1, keepdims=True))
    return centred / np.maximum(spread, 1e-6), spread[..., 0]


def side_length(corners: np.ndarray) -> float:
    """Mean side (px) of a quadrilateral (4, 2)."""
    return float(np.mean(np.linalg.norm(corners - np.roll(corners, 1, axis=0), axis=1)))


def distortion(before: np.ndarray, after: np.ndarray) -> float:
    """How far a quadrilateral (4, 2) changed shape: the largest corner distance left after the
    best similarity transform (scale, rotation, shift) from ``before`` onto ``after``, in mean
    sides of ``before``. A frame-to-frame motion of a tracked plane stays within a few per cent;
    a fit that runs off into perspective does not."""
    a = (before - before.mean(axis=0)) @ [1, 1j]
    b = (after - after.mean(axis=0)) @ [1, 1j]
    similarity = (np.conj(a) @ b) / max(float(np.real(np.conj(a) @ a)), 1e-12)
    return float(np.abs(similarity * a - b).max()) / max(side_length(before), 1e-9)


def area(corners: np.ndarray) -> float:
    x, y = corners[:, 0], corners[:, 1]
    return 0.5 * abs(float(x @ np.roll(y, -1) - y @ np.roll(x, -1)))


class FailureDetector:
    """Judges a pose (4 corners) in a frame against the template taken at ``remember``.

    ``check`` returns why a pose is not the target (or None): a broken shape, an implausible
    change from the last good pose (area ratio beyond ``max_area_change``, a centre jump beyond
    ``max_jump`` sides, a change of shape beyond ``max_distortion`` sides: see
    :func:`distortion`), too few matching cells (fewer than ``min_vote`` of the voting cells above
    ``cell_ncc``), fewer than ``min_visible`` of the cells voting, or a similarity below
    ``min_ncc`` or ``drop`` under its running level. A pose of a target that has turned since
    the template was taken (at least ``min_original`` of the cells but fewer than ``min_vote``
    match it) passes if ``reacquire_vote`` of them match the appearance last seen in full view
    with a strong match (``recent``). ``verify`` is the stricter test a re-detected pose must
    pass (``reacquire_vote``), with no last pose to compare with.
    """

    def __init__(
        self,
        size: int = 64,
        cells: int = 8,
        blur_sigma: float = 1.0,
        cell_ncc: float = 0.5,
        min_vote: float = 0.55,
        reacquire_vote: float = 0.65,
        min_visible: float = 0.3,
        partial_visible: float = 0.15,
        min_ncc: float = 0.5,
        drop: float = 0.2,
        max_area_change: float = 1.5,
        max_jump: float = 0.5,
        max_distortion: float = 0.1,
        flat: float = 0.01,
        occluded_ncc: float = 0.4,
        contrast: float = 0.35,
        min_original: float = 0.5,
    ) -> None:
        if size % cells:
            raise ValueError("size must be a multiple of cells")
        self.size, self.n, self.blur_sigma = size, cells, blur_sigma
        self.cell_ncc, self.min_vote, self.reacquire_vote = cell_ncc, min_vote, reacquire_vote
        self.min_visible, self.min_ncc, self.drop = min_visible, min_ncc, drop
        self.partial_visible = partial_visible
        self.max_area_change, self.max_jump, self.flat = max_area_change, max_jump, flat
        self.max_distortion = max_distortion
        self.occluded_ncc, self.contrast, self.min_original = occluded_ncc, contrast, min_original
        unit = (np.arange(cells) + 0.5) / cells - 0.5
        gx, gy = np.meshgrid(unit, unit)
        self._cell_centres = np.stack([gx.ravel(), gy.ravel(), np.ones(cells * cells)])
        pixel = 1.0 / size  # canonical patch pixel (i, j) -> unit-square point
        self._patch_to_unit = np.array(
            [[pixel, 0, 0.5 * pixel - 0.5], [0, pixel, 0.5 * pixel - 0.5], [0, 0, 1.0]]
        )
        self.template: Appearance | None = None
        self.recent: Appearance | None = None  # the last pose that matched it strongly
        self.template_area = 0.0
        self.level = 1.0  # running similarity of accepted poses
        self.last_vote = self.last_visible = 1.0
        self._matched = np.zeros(cells * cells, bool)  # the last vote's matching cells

    def appearance(self, arr: np.ndarray, corners: np.ndarray) -> Appearance:
        """The canonical patch of ``arr`` (H, W[, 3]) at ``corners`` (4, 2)."""
        h, w = arr.shape[:2]
        low = np.clip(np.floor(corners.min(axis=0)) - 2, 0, [w - 1, h - 1]).astype(int)
        high = np.clip(np.ceil(corners.max(axis=0)) + 3, low + 1, [w, h]).astype(int)
        crop = grey_float(arr[low[1] : high[1], low[0] : high[0]])
        shrink = min(1.0, self.size / max(side_length(corners), 1.0))
        if shrink < 1.0:  # anti-alias: bring the region to about the patch's size first
            crop = cv2.resize(crop, None, fx=shrink, fy=shrink, interpolation=cv2.INTER_AREA)
        offset = 0.5 - 0.5 / shrink  # pixel centres of the shrunk crop, in crop pixels
        to_crop = np.diag([shrink, shrink, 1.0]) @ np.array(
            [[1.0, 0, offset - low[0]], [0, 1.0, offset - low[1]], [0, 0, 1]]
        )
        M = to_crop @ quad_homography(corners) @ self._patch_to_unit
        patch = cv2.warpPerspective(
            crop,
            M,
            (self.size, self.size),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,
        )
        if self.blur_sigma > 0:
            patch = cv2.GaussianBlur(patch, (0, 0), self.blur_sigma)
        k = self.size // self.n
        blocks = patch.reshape(self.n, k, self.n, k).transpose(0, 2, 1, 3).reshape(self.n**2, -1)
        cells, spread = _normalised(blocks.astype(np.float64))
        centres = quad_homography(corners) @ self._cell_centres
        centres = centres[:2] / centres[2]
        inside = (centres[0] >= 0) & (centres[0] <= w - 1) & (centres[1] >= 0)
        inside &= centres[1] <= h - 1
        return Appearance(cells, inside & (spread > self.flat), spread)

    def remember(self, arr: np.ndarray, corners: np.ndarray) -> None:
        """Take the template at ``corners`` in ``arr``."""
        self.template = self.appearance(arr, corners)
        self.recent = None
        self.template_area = area(corners)
        self.level = self.last_vote = self.last_visible = 1.0

    def vote(self, arr: np.ndarray, corners: np.ndarray) -> tuple[float, float, float]:
        """(fraction of voting cells that match, fraction of template cells voting, similarity)."""
        if self.template is None:
            raise RuntimeError("vote() before remember()")
        *vote, self._matched = self._compare(self.appearance(arr, corners), self.template)
        return tuple(vote)

    def _compare(self, current: Appearance, template: Appearance) -> tuple:
        """:meth:`vote` of ``current`` against ``template``, and the matching cells."""
        ncc = np.mean(current.cells * template.cells, axis=1)
        # a cell whose contrast collapsed against the template's is hidden by a smooth occluder
        hidden = current.spread < self.contrast * template.spread
        voting = template.valid & current.valid & ~hidden
        count = int(voting.sum())
        matching = voting & (ncc > self.cell_ncc)
        matched = float(matching.sum() / count) if count else 0.0
        visible = count / max(int(template.valid.sum()), 1)
        # the similarity: the mean cell NCC over the voting cells an occluder does not hide
        # (NCC above ``occluded_ncc``), so a correct pose under partial occlusion keeps it
        seen = voting & (ncc > self.occluded_ncc)
        return matched, visible, float(np.mean(ncc[seen])) if seen.any() else 0.0, matching

    def matched_points(self, corners: np.ndarray) -> np.ndarray:
        """(K, 2) image centres, in the region ``corners``, of the cells that matched the
        template in the last vote: where the target itself is seen, not an occluder."""
        centres = quad_homography(corners) @ self._cell_centres[:, self._matched]
        return (centres[:2] / centres[2]).T

    def check(
        self, arr: np.ndarray, corners: np.ndarray, last: np.ndarray, partial: bool = False
    ) -> str | None:
        """Why ``corners`` is not the target that was at ``last`` on the previous frame, or None;
        a pose that passes updates the running similarity. A ``partial`` pose (a low-DOF fit that
        keeps the rest of the last good warp) may show as little as ``partial_visible``."""
        problem = self._shape(arr, corners)
        if problem is not None:
            return problem
        ratio = area(corners) / max(area(last), 1e-9)
        if not 1.0 / self.max_area_change <= ratio <= self.max_area_change:
            return f"implausible area change x{ratio:.2f} in one frame"
        jump = float(np.linalg.norm(region_center(corners) - region_center(last)))
        if jump > self.max_jump * side_length(last):
            return f"implausible jump of {jump:.0f} px in one frame"
        bent = distortion(last, corners)
        if bent > self.max_distortion:
            return f"implausible change of shape ({bent:.0%} of a side) in one frame"
        least = self.partial_visible if partial else self.min_visible
        return self._appearance(arr, corners, self.min_vote, least, adapt=True)

    def verify(self, arr: np.ndarray, corners: np.ndarray) -> str | None:
        """Why a re-detected pose is not the target, or None (the stricter vote, no history)."""
        problem = self._shape(arr, corners)
        if problem is None and self.template is not None:
            ratio = area(corners) / max(self.template_area, 1e-9)
            if not 0.1 <= ratio <= 10.0:
                return f"implausible size x{ratio:.2f} of the template"
        return problem or self._appearance(arr, corners, self.reacquire_vote, self.min_visible)

    def _shape(self, arr: np.ndarray, corners: np.ndarray) -> str | None:
        problem = shape_problem(corners)
        if problem is not None:
            return f"not {problem}"
        h, w = arr.shape[:2]
        x, y = region_center(corners)
        if not (0 <= x <= w - 1 and 0 <= y <= h - 1):
            return "the centre left the image"
        return None

    def _appearance(
        self,
        arr: np.ndarray,
        corners: np.ndarray,
        min_vote: float,
        min_visible: float,
        adapt: bool = False,
    ) -> str | None:
        current = self.appearance(arr, corners)
        vote = original = self._compare(current, self.template)
        if adapt and self.min_original <= vote[0] < min_vote and self.recent is not None:
            recent = self._compare(current, self.recent)  # the target turned since it was taken
            vote = recent if recent[0] >= self.reacquire_vote else vote  # a strong match
        matched, visible, similarity, self._matched = vote
        self.last_vote, self.last_visible = matched, visible
        if visible < min_visible:
            return f"only {visible:.0%} of the target's cells in view"
        if matched < min_vote:
            return f"{matched:.0%} of the cells match the template (< {min_vote:.0%})"
        floor = max(self.min_ncc, self.level - self.drop)
        if similarity < floor:
            return f"similarity {similarity:.2f} dropped below {floor:.2f}"
        self.level = 0.9 * self.level + 0.1 * similarity
        if original[0] >= self.reacquire_vote and original[1] >= FULL_VIEW:
            self.recent = current  # a strong match in full view: no occluder in it
        return None
