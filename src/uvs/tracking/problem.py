"""The parts every registration search shares: SSM, AM and the sampling grid in the unit square."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from uvs.tracking.images import Image
from uvs.tracking.parts import AppearanceModel, StateSpaceModel
from uvs.tracking.regions import CANONICAL
from uvs.tracking.ssm import homogeneous, project_homogeneous


@dataclass(frozen=True)
class Model:
    """SSM x AM on a ``resolution`` x ``resolution`` grid spanning the unit square, or with
    ``inset`` > 0 the square shrunk by that fraction on every side (the grid then stays off the
    region's border, where clicked corners of an object put background)."""

    ssm: StateSpaceModel
    am: AppearanceModel
    resolution: int = 50
    inset: float = 0.0
    grid: np.ndarray = field(init=False, repr=False)  # (N, 2)
    columns: np.ndarray = field(init=False, repr=False)  # (3, N) homogeneous grid
    ssm_jacobian: np.ndarray = field(init=False, repr=False)  # at p = 0, (2, n, N)

    def __post_init__(self) -> None:
        axis = np.linspace(-0.5 + self.inset, 0.5 - self.inset, self.resolution)
        gx, gy = np.meshgrid(axis, axis)
        grid = np.stack([gx.ravel(), gy.ravel()], axis=1)
        object.__setattr__(self, "grid", grid)
        object.__setattr__(self, "columns", homogeneous(grid))
        jacobian = np.ascontiguousarray(self.ssm.jacobian(grid).transpose(1, 2, 0))
        object.__setattr__(self, "ssm_jacobian", jacobian)

    def points(self, H: np.ndarray) -> np.ndarray:
        """The grid warped by H (..., 3, 3): (..., N, 2) pixels."""
        return project_homogeneous(H, self.columns)[0]

    def sample(self, image: Image, H: np.ndarray) -> np.ndarray:
        """Intensities at the grid warped by H (..., 3, 3): (..., N)."""
        return image.sample(self.points(H))

    def steepest_descent(self, image: Image, H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Values (N,) and d I(project(H @ M(p), x)) / dp at p = 0 as (n, N): compositional form.

        Jacobians are kept parameter-major, (n, N), so every numpy pass runs along the grid.
        """
        points, w = project_homogeneous(H, self.columns)
        values, gx, gy = image.sample_gradient(points)
        # Chain rule through project(H, .) at the grid, written out per axis for speed.
        along = (gx * points[:, 0] + gy * points[:, 1]) / w
        gu = (gx * H[0, 0] + gy * H[1, 0]) / w - along * H[2, 0]
        gv = (gx * H[0, 1] + gy * H[1, 1]) / w - along * H[2, 1]
        return values, gu * self.ssm_jacobian[0] + gv * self.ssm_jacobian[1]

    def normalized(self, values: np.ndarray) -> np.ndarray:
        return self.am.normalize(values)[0]


_CORNER_COLUMNS = homogeneous(CANONICAL)


def corners(H: np.ndarray) -> np.ndarray:
    """The region's corners (4, 2) in pixels for state H (..., 3, 3)."""
    return project_homogeneous(H, _CORNER_COLUMNS)[0]


def corner_motion(H0: np.ndarray, H1: np.ndarray) -> float:
    """Sum of squared corner displacements between two states (MTF's convergence measure)."""
    return float(np.sum((corners(H0) - corners(H1)) ** 2))
