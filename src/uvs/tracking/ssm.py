"""State-space models (SSMs): the families of warps a registration tracker searches.

A tracker's state is a 3x3 matrix ``H`` mapping the canonical unit square (where the sampling grid
lives) to frame pixels. An SSM parameterises warps ``M(p)`` of that square, ``M(0) = I``; search
methods compose them on the right (``H @ M(p)``), so the state always stays in the SSM's family
relative to the initial region. Working in the unit square keeps every parameter O(1): the
homography's parameters are the displacements of the square's 4 corners (MTF's normalised,
corner-based parameterisation), which is far better conditioned than the 3x3 matrix entries.
"""

from __future__ import annotations

import math

import numpy as np

from uvs.errors import choice
from uvs.tracking.parts import StateSpaceModel
from uvs.tracking.regions import CANONICAL


def homogeneous(points: np.ndarray) -> np.ndarray:
    """(..., N, 2) points as (..., 3, N) homogeneous columns."""
    ones = np.ones(points.shape[:-1] + (1,))
    return np.swapaxes(np.concatenate([points, ones], axis=-1), -1, -2)


def project(H: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply homographies H (..., 3, 3) to points (N, 2): (..., N, 2)."""
    return project_homogeneous(H, homogeneous(points))[0]


def project_homogeneous(H: np.ndarray, columns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Apply H (..., 3, 3) to homogeneous columns (3, N): points (..., N, 2) and depths (..., N)."""
    z = H @ columns
    return np.swapaxes(z[..., :2, :] / z[..., 2:, :], -1, -2), z[..., 2, :]


def projection_jacobian(H: np.ndarray, points: np.ndarray) -> np.ndarray:
    """d project(H, y) / dy at points y (N, 2): (N, 2, 2)."""
    uv, w = project_homogeneous(H, homogeneous(points))
    return (H[None, :2, :2] - uv[:, :, None] * H[None, 2:3, :2]) / w[:, None, None]


_TO_UNIT_SQUARE = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, 0.5], [0.0, 0.0, 1.0]])


def quad_homography(dst: np.ndarray) -> np.ndarray:
    """The homographies taking :data:`CANONICAL` to quadrilaterals dst (..., 4, 2), batched.

    Closed form (Heckbert's square-to-quad mapping), no linear solve.
    """
    if dst.shape == (4, 2):  # one quadrilateral: plain floats are several times faster
        return _one_quad_homography(dst.tolist())
    x, y = dst[..., 0], dst[..., 1]
    sx, sy = (
        x[..., 0] - x[..., 1] + x[..., 2] - x[..., 3],
        y[..., 0] - y[..., 1] + y[..., 2] - y[..., 3],
    )
    dx1, dx2 = x[..., 1] - x[..., 2], x[..., 3] - x[..., 2]
    dy1, dy2 = y[..., 1] - y[..., 2], y[..., 3] - y[..., 2]
    den = dx1 * dy2 - dx2 * dy1
    g, h = (sx * dy2 - dx2 * sy) / den, (dx1 * sy - sx * dy1) / den
    M = np.empty(dst.shape[:-2] + (3, 3))
    M[..., 0, 0] = x[..., 1] - x[..., 0] + g * x[..., 1]
    M[..., 0, 1] = x[..., 3] - x[..., 0] + h * x[..., 3]
    M[..., 0, 2] = x[..., 0]
    M[..., 1, 0] = y[..., 1] - y[..., 0] + g * y[..., 1]
    M[..., 1, 1] = y[..., 3] - y[..., 0] + h * y[..., 3]
    M[..., 1, 2] = y[..., 0]
    M[..., 2, 0], M[..., 2, 1], M[..., 2, 2] = g, h, 1.0
    return M @ _TO_UNIT_SQUARE


def _one_quad_homography(dst: list[list[float]]) -> np.ndarray:
    (x0, y0), (x1, y1), (x2, y2), (x3, y3) = dst
    sx, sy = x0 - x1 + x2 - x3, y0 - y1 + y2 - y3
    dx1, dx2, dy1, dy2 = x1 - x2, x3 - x2, y1 - y2, y3 - y2
    den = dx1 * dy2 - dx2 * dy1
    if den == 0.0 or not math.isfinite(den):  # degenerate, as the batched form's inf / nan
        return np.full((3, 3), np.nan)
    g, h = (sx * dy2 - dx2 * sy) / den, (dx1 * sy - sx * dy1) / den
    a, b, d, e = x1 - x0 + g * x1, x3 - x0 + h * x3, y1 - y0 + g * y1, y3 - y0 + h * y3
    # M @ _TO_UNIT_SQUARE, written out
    return np.array(
        [
            [a, b, 0.5 * (a + b) + x0],
            [d, e, 0.5 * (d + e) + y0],
            [g, h, 0.5 * (g + h) + 1.0],
        ]
    )


def homography(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """The homography taking quadrilateral src (4, 2) to dst (..., 4, 2)."""
    return quad_homography(dst) @ np.linalg.inv(quad_homography(src))


def _standard_jacobian(points: np.ndarray) -> np.ndarray:
    """d project(I + E(h), y) / dh at h = 0 for the 8 matrix-entry parameters: (N, 2, 8)."""
    x, y = points[:, 0], points[:, 1]
    zero, one = np.zeros_like(x), np.ones_like(x)
    du = np.stack([x, y, one, zero, zero, zero, -x * x, -x * y], axis=1)
    dv = np.stack([zero, zero, zero, x, y, one, -x * y, -y * y], axis=1)
    return np.stack([du, dv], axis=1)


class LinearSSM(StateSpaceModel):
    """Affine-type warps ``M(p) = I + sum_k p_k E_k`` (last row 0 0 1): translation ... affine."""

    def __init__(self, name: str, basis: np.ndarray) -> None:
        self.name, self.basis, self.n = name, basis, len(basis)
        self._flat_pinv = np.linalg.pinv(basis.reshape(self.n, 9).T)

    def matrix(self, p: np.ndarray) -> np.ndarray:
        return np.eye(3) + np.tensordot(np.asarray(p, dtype=float), self.basis, axes=1)

    def params(self, M: np.ndarray) -> np.ndarray:
        return self._flat_pinv @ (M / M[2, 2] - np.eye(3)).ravel()

    def jacobian(self, points: np.ndarray, p: np.ndarray | None = None) -> np.ndarray:
        # project(M(p), x) = M(p)[:2] @ [x, 1] is linear in p: the Jacobian does not depend on p.
        return np.einsum("kij,jn->nik", self.basis[:, :2, :], homogeneous(points))


def _basis(*entries: tuple[tuple[int, int, float], ...]) -> np.ndarray:
    basis = np.zeros((len(entries), 3, 3))
    for k, cells in enumerate(entries):
        for i, j, value in cells:
            basis[k, i, j] = value
    return basis


TRANSLATION = LinearSSM("translation", _basis(((0, 2, 1.0),), ((1, 2, 1.0),)))
SIMILARITY = LinearSSM(
    "similarity",
    _basis(
        ((0, 0, 1.0), (1, 1, 1.0)),
        ((0, 1, -1.0), (1, 0, 1.0)),
        ((0, 2, 1.0),),
        ((1, 2, 1.0),),
    ),
)
AFFINE = LinearSSM(
    "affine",
    _basis(*(((i, j, 1.0),) for i in range(2) for j in range(3))),
)


class HomographySSM(StateSpaceModel):
    """8-DOF homography; ``p`` (8,) = displacements of the unit square's corners (x0 y0 x1 ...)."""

    name, n = "homography", 8

    def matrix(self, p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, dtype=float)
        return quad_homography(CANONICAL + p.reshape(p.shape[:-1] + (4, 2)))

    def params(self, M: np.ndarray) -> np.ndarray:
        return (project(M, CANONICAL) - CANONICAL).ravel()

    def jacobian(self, points: np.ndarray, p: np.ndarray | None = None) -> np.ndarray:
        # Moving the corners c = C + p by d is the homography K(d) taking c to c + d applied after
        # M(p); dK/dd at d = 0 is the standard Jacobian at c, inverted through the 4 corners.
        corners = CANONICAL if p is None else CANONICAL + np.reshape(p, (4, 2))
        warped = points if p is None else project(self.matrix(p), points)
        at_corners = _standard_jacobian(corners).reshape(8, 8)
        return _standard_jacobian(warped) @ np.linalg.inv(at_corners)


HOMOGRAPHY = HomographySSM()
SSMS: dict[str, StateSpaceModel] = {
    m.name: m for m in (TRANSLATION, SIMILARITY, AFFINE, HOMOGRAPHY)
}


def make_ssm(name: str) -> StateSpaceModel:
    """The SSM called ``name`` (translation, similarity, affine, homography)."""
    return SSMS[choice("ssm", name, SSMS)]
