"""Search methods: Lucas-Kanade in its forward-additive, forward-compositional and
inverse-compositional forms, and ESM (Benhimane & Malis), all Gauss-Newton on the AM's residual.

A search method owns a template (``setup``) and refines a state H on a new image (``search``).

Robust iterations (``robust=True``) weight out the parts of the patch an occluder covers, so they
stop dragging the warp. They run only when a plain fit's residual shows outliers (most frames
need none, and a plain iteration costs about half as much). Each robust iteration scores the
grid's ``cells`` x ``cells`` blocks by their own NCC with the template's (about 1 aligned, about 0
for unrelated content) and drops the blocks well below the rest (iteratively reweighted least
squares with 0/1 block weights); the AM then normalises, compares and scores over the kept blocks
only.
"""

from __future__ import annotations

import numpy as np

from uvs.tracking.images import Image
from uvs.tracking.parts import SearchMethod
from uvs.tracking.problem import Model, corners
from uvs.tracking.ssm import project, projection_jacobian


def gauss_newton(J: np.ndarray, r: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """The step dp minimising ||r + J.T dp||^2 (weighted per point) for J (n, N) (damped so flat
    patches stay finite)."""
    weighted = J if weights is None else J * weights
    return -np.linalg.solve(normal_matrix(J, weighted), (weighted @ r).astype(np.float64))


def normal_matrix(J: np.ndarray, weighted: np.ndarray | None = None) -> np.ndarray:
    """``weighted`` J^T (default J J^T) in float64, with a tiny ridge."""
    A = ((J if weighted is None else weighted) @ J.T).astype(np.float64)
    A.flat[:: len(A) + 1] += 1e-9 * np.trace(A) + 1e-12
    return A


def block_mask(
    model: Model,
    z: np.ndarray,
    zt: np.ndarray,
    aligned: float = 0.6,
    min_ncc: float = 0.5,
    below: float = 0.3,
    min_kept: float = 0.3,
) -> np.ndarray | None:
    """The grid blocks to keep (bool (cells^2,)), or None while the patch is not aligned yet.

    A block's score is 2 cov / (var_z + var_t) between ``z`` and ``zt`` (its zero-mean NCC times
    a contrast term, so a smooth occluder's faint shading does not pass for the template); the
    reference is the score that ``min_kept`` of the blocks reach, so more than half of the patch
    may be covered. Not aligned: the reference under ``aligned``. A block goes when its score is
    under ``min_ncc`` and ``below`` under the reference (blocks flat in the template stay); all
    stay when fewer than ``min_kept`` of the blocks would."""
    sum_z, sum_t, sum_zt, sum_zz, sum_tt = model.block_sums(
        np.stack([z, zt, z * zt, z * z, zt * zt])
    ).astype(np.float64)
    size = model.block_sizes
    cov = sum_zt - sum_z * sum_t / size
    var_z = sum_zz - sum_z * sum_z / size
    var_t = sum_tt - sum_t * sum_t / size
    score = 2.0 * cov / np.maximum(var_z + var_t, 1e-12)
    reference = float(np.sort(score)[int((1.0 - min_kept) * (len(score) - 1))])
    if reference < aligned:
        return None
    keep = (score >= min(min_ncc, reference - below)) | (var_t < 1e-2 * size)
    return keep if keep.mean() >= min_kept else np.ones_like(keep)


PIXEL_CUT = 3.0  # robust sigmas (1.4826 x median absolute residual) beyond which a point goes
OUTLIERS = 0.05  # weights apply when a block goes or more than this share of the points
# the robust sigma's floor (normalised units): on a frame equal to the template the residuals are
# all zero, and a zero sigma would cut every point
SIGMA_FLOOR = 1e-2
MIN_KEPT = 0.3  # a cut that keeps fewer of the blocks or points than this is not applied
HOLD = 3e-3  # px^2: once a step moves the corners less than this, the weights are held


class TemplateSearch(SearchMethod):
    """A search with its own template on one :class:`Model`; ``weights`` (per grid point, or
    None) restrict the comparison to part of the patch."""

    def __init__(self, model: Model) -> None:
        self.model = model
        self.template = np.empty(0)
        self.template_values = np.empty(0)
        self.weights: np.ndarray | None = None

    def setup(self, image: Image, H: np.ndarray) -> None:
        self.template_values = self.model.sample(image, H)
        self.template = self.model.normalized(self.template_values)

    def template_at(self, weights: np.ndarray | None) -> np.ndarray:
        """The template normalised over ``weights``."""
        if weights is None:
            return self.template
        return self.model.am.normalize(self.template_values, weights)[0]

    def similarity(self, image: Image, H: np.ndarray) -> float:
        am, w = self.model.am, self.weights
        z = am.normalize(self.model.sample(image, H), w)[0]
        return float(am.similarity(z, self.template_at(w), w))


class IterativeSearch(TemplateSearch):
    """Gauss-Newton iterations until the corners move less than ``epsilon`` (squared, summed).

    ``robust``: a plain fit first; only when its residual shows outliers (a block unlike the
    template, more than ``OUTLIERS`` of the points cut, or the patch not aligned) the search runs
    again from the same start, reweighted against occlusion (see the module), on as few as
    ``min_kept`` of the blocks.
    """

    def __init__(
        self,
        model: Model,
        max_iterations: int = 30,
        epsilon: float = 1e-4,
        robust: bool = True,
        min_kept: float = MIN_KEPT,
    ) -> None:
        super().__init__(model)
        self.max_iterations, self.epsilon, self.robust = max_iterations, epsilon, robust
        self.min_kept = min_kept
        self.kept: np.ndarray | None = None  # the blocks kept by the last iteration (None: all)
        self.held = False  # the weights stay for the rest of the current search
        self._reweighting = False  # this pass reweights
        self._last: tuple[np.ndarray, np.ndarray] | None = None  # the last plain (z, template)

    def step(self, image: Image, H: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def setup(self, image: Image, H: np.ndarray) -> None:
        super().setup(image, H)
        self.kept, self.weights = None, None

    def search(self, image: Image, H: np.ndarray) -> tuple[np.ndarray, int]:
        found, iterations = self._iterate(image, H, False)
        if not self.robust or not self._outliers():
            return found, iterations
        found, more = self._iterate(image, H, True)
        return found, iterations + more

    def _iterate(self, image: Image, H: np.ndarray, reweighting: bool) -> tuple[np.ndarray, int]:
        self.kept, self.weights, self.held = None, None, False
        self._reweighting, self._last = reweighting, None
        quad = corners(H)
        for iteration in range(1, self.max_iterations + 1):  # noqa: B007 (returned)
            H_next = self.step(image, H)
            quad_next = corners(H_next)
            if not np.isfinite(quad_next).all():
                self._last = None
                break
            difference = quad_next - quad
            H, quad = H_next, quad_next
            moved = float(np.vdot(difference, difference))  # summed squared corner motion
            if moved < self.epsilon:
                break
            self.held = moved < HOLD
        return H, iteration

    def _outliers(self) -> bool:
        """Whether the plain fit's last residual calls for reweighting."""
        if self._last is None:
            return True
        kept, weights = self._cut(*self._last)
        return kept is None or weights is not None

    def _cut(self, z: np.ndarray, zt: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(kept blocks, or None while not aligned; point weights, or None for all points) for
        the residual z - zt: the kept blocks' points within PIXEL_CUT robust sigmas."""
        kept = block_mask(self.model, z, zt, min_kept=self.min_kept)
        if kept is None:
            return None, None
        blocks = kept[self.model.cell_of]
        r = np.abs(z - zt)
        sigma = max(1.4826 * float(np.median(r[blocks])), SIGMA_FLOOR)
        keep = blocks & (r < PIXEL_CUT * sigma)
        share = keep.mean()
        if share < self.min_kept or (kept.all() and share >= 1.0 - OUTLIERS):  # too few, or noise
            return kept, None
        return kept, keep.astype(z.dtype)

    def _residual(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(z, scale, z - template) over the points this iteration keeps (updates ``weights``)."""
        am = self.model.am
        z, scale = am.normalize(values, self.weights)
        zt = self.template_at(self.weights)
        if not self._reweighting:
            self._last = z, zt
            return z, scale, z - zt
        if self.held:
            return z, scale, z - zt
        before = self.weights
        self.kept, self.weights = self._cut(z, zt)
        if before is None and self.weights is None:
            return z, scale, z - zt
        z, scale = am.normalize(values, self.weights)
        zt = self.template_at(self.weights)
        return z, scale, z - zt


class ForwardAdditive(IterativeSearch):
    """FALK: p <- p + dp on the total parameters, H = H0 @ M(p), Jacobian at the current p."""

    def setup(self, image: Image, H: np.ndarray) -> None:
        super().setup(image, H)
        self.H0, self.H0_inv = H, np.linalg.inv(H)

    def step(self, image: Image, H: np.ndarray) -> np.ndarray:
        model, ssm = self.model, self.model.ssm
        p = ssm.params(self.H0_inv @ H)
        values, gx, gy = image.sample_gradient(model.points(H))
        moved = project(ssm.matrix(p), model.grid)
        dwarp = np.einsum(
            "nij,njk->nik", projection_jacobian(self.H0, moved), ssm.jacobian(model.grid, p)
        )
        z, scale, r = self._residual(values)
        sd = (gx[:, None] * dwarp[:, 0] + gy[:, None] * dwarp[:, 1]).T
        J = model.am.jacobian(z, scale, sd, self.weights)
        return self.H0 @ ssm.matrix(p + gauss_newton(J, r, self.weights))


class ForwardCompositional(IterativeSearch):
    """FCLK: H <- H @ M(dp), Jacobian of the current warped image."""

    def step(self, image: Image, H: np.ndarray) -> np.ndarray:
        values, sd = self.model.steepest_descent(image, H)
        z, scale, r = self._residual(values)
        J = self.model.am.jacobian(z, scale, sd, self.weights)
        return H @ self.model.ssm.matrix(gauss_newton(J, r, self.weights))


class _TemplateJacobian(IterativeSearch):
    """Precomputes the template's steepest-descent images (normalised by the AM) at setup, and
    again for other weights (the last weights' are kept)."""

    def setup(self, image: Image, H: np.ndarray) -> None:
        self.template_values, self.template_sd = self.model.steepest_descent(image, H)
        z, scale = self.model.am.normalize(self.template_values)
        self.template = z
        self.template_jacobian = self.model.am.jacobian(z, scale, self.template_sd)
        self.kept, self.weights = None, None
        self._weighted: tuple[np.ndarray | None, np.ndarray] = (None, self.template_jacobian)

    def jacobian_at(self, weights: np.ndarray | None) -> np.ndarray:
        """The template's normalised Jacobian over ``weights``."""
        if weights is None:
            return self.template_jacobian
        if self._weighted[0] is not weights:
            z, scale = self.model.am.normalize(self.template_values, weights)
            J = self.model.am.jacobian(z, scale, self.template_sd, weights)
            self._weighted = (weights, J)
        return self._weighted[1]


class InverseCompositional(_TemplateJacobian):
    """ICLK: H <- H @ M(dp)^-1 with the template's constant Jacobian; one remap per iteration."""

    def setup(self, image: Image, H: np.ndarray) -> None:
        super().setup(image, H)
        self.solver = _solver(self.template_jacobian, None)
        self._solver: tuple[np.ndarray | None, np.ndarray] = (None, self.solver)

    def step(self, image: Image, H: np.ndarray) -> np.ndarray:
        z, _, r = self._residual(self.model.sample(image, H))
        w = self.weights
        if self._solver[0] is not w:
            self._solver = (w, self.solver if w is None else _solver(self.jacobian_at(w), w))
        dp = self._solver[1] @ r  # minimises ||z_T + J dp - z||^2
        return H @ np.linalg.inv(self.model.ssm.matrix(dp))


def _solver(J: np.ndarray, weights: np.ndarray | None) -> np.ndarray:
    """(J W J^T)^-1 J W: the weighted least-squares solution map for the steps."""
    weighted = J if weights is None else J * weights
    return np.linalg.solve(normal_matrix(J, weighted), weighted.astype(np.float64))


class ESM(_TemplateJacobian):
    """ESM: H <- H @ M(dp), Jacobian = mean of the template's and the current image's."""

    def step(self, image: Image, H: np.ndarray) -> np.ndarray:
        values, sd = self.model.steepest_descent(image, H)
        z, scale, r = self._residual(values)
        w = self.weights
        J = self.model.am.jacobian(z, scale, sd, w)
        J += self.jacobian_at(w)
        J *= np.float32(0.5)
        return H @ self.model.ssm.matrix(gauss_newton(J, r, w))
