"""Particle filter search: annealed sampling of warps around the current state (MTF's PF idea).

Each iteration perturbs the particles' corners with Gaussian noise (shrinking by ``anneal`` per
iteration), weighs them by the AM similarity, resamples, and keeps the best warp seen. The current
state is always a candidate, so the search never returns a worse patch than it started from.
The likelihood is evaluated on the model's (coarse) grid over the image shrunk to the grid's
spacing, so that sparse samples do not alias.
"""

from __future__ import annotations

import numpy as np

from uvs.tracking.images import Image
from uvs.tracking.problem import Model, corners
from uvs.tracking.search import TemplateSearch


class ParticleFilter(TemplateSearch):
    """Sample-and-weigh search over the SSM; robust to large motion, coarse in precision."""

    def __init__(
        self,
        model: Model,
        rng: np.random.Generator,
        particles: int = 200,
        iterations: int = 5,
        sigma: float = 6.0,
        anneal: float = 0.7,
        temperature: float = 0.01,
    ) -> None:
        super().__init__(model)
        self.rng, self.particles, self.iterations = rng, particles, iterations
        self.sigma, self.anneal, self.temperature = sigma, anneal, temperature
        # Least-squares map from corner displacements (unit-square units) to SSM parameters.
        self._from_corners = np.linalg.pinv(model.ssm.corner_jacobian())
        self.shrink = 1.0

    def setup(self, image: Image, H: np.ndarray) -> None:
        self.shrink = min(1.0, self.model.resolution / max(_side(H), 1.0))
        super().setup(image.downscaled(self.shrink), H)

    def similarity(self, image: Image, H: np.ndarray) -> float:
        return super().similarity(image.downscaled(self.shrink), H)

    def search(self, image: Image, H: np.ndarray) -> tuple[np.ndarray, int]:
        image = image.downscaled(self.shrink)
        sigma = self.sigma / max(_side(H), 1.0)
        cloud = np.broadcast_to(np.eye(3), (self.particles, 3, 3))
        best, best_score = np.eye(3), -np.inf
        for _ in range(self.iterations):
            noise = self.rng.normal(0.0, sigma, (self.particles, 8))
            noise[0] = 0.0  # one particle stays where the cloud's first member is
            candidates = cloud @ self.model.ssm.matrix(noise @ self._from_corners.T)
            z = self.model.normalized(self.model.sample(image, H @ candidates))
            scores = self.model.am.similarity(z, self.template)
            top = int(np.argmax(scores))
            if scores[top] > best_score:
                best, best_score = candidates[top], float(scores[top])
            cloud = candidates[self._resample(scores)]
            cloud[0] = best
            sigma *= self.anneal
        return H @ best, self.iterations

    def _resample(self, scores: np.ndarray) -> np.ndarray:
        """Systematic resampling by weights exp((score - max) / temperature)."""
        weights = np.exp((scores - scores.max()) / self.temperature)
        cumulative = np.cumsum(weights / weights.sum())
        positions = (self.rng.random() + np.arange(len(scores))) / len(scores)
        return np.minimum(np.searchsorted(cumulative, positions), len(scores) - 1)


def _side(H: np.ndarray) -> float:
    """Mean side length (px) of the region at state H."""
    quad = corners(H)
    return float(np.mean(np.linalg.norm(quad - np.roll(quad, 1, axis=0), axis=1)))
