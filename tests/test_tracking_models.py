"""State-space and appearance models: algebra and Jacobians against finite differences."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from uvs.geometry import PinholeCamera
from uvs.sim.scenes import REALSENSE_640
from uvs.tracking.am import SSD, ZNCC
from uvs.tracking.regions import CANONICAL, region_center
from uvs.tracking.ssm import SSMS, homography, project, quad_homography

RNG = np.random.default_rng(0)
POINTS = RNG.uniform(-0.5, 0.5, (30, 2))


@pytest.mark.parametrize("name", sorted(SSMS))
def test_warp_then_inverse_compose_is_identity(name):
    ssm = SSMS[name]
    p = RNG.normal(0, 0.05, ssm.n)
    M = ssm.matrix(p)
    inverse = ssm.matrix(ssm.params(np.linalg.inv(M)))
    np.testing.assert_allclose(M @ inverse / (M @ inverse)[2, 2], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(ssm.params(M), p, atol=1e-12)
    np.testing.assert_allclose(ssm.matrix(np.zeros(ssm.n)), np.eye(3), atol=1e-15)


@pytest.mark.parametrize("at_zero", [True, False])
@pytest.mark.parametrize("name", sorted(SSMS))
def test_jacobian_matches_finite_differences(name, at_zero):
    ssm = SSMS[name]
    p = np.zeros(ssm.n) if at_zero else RNG.normal(0, 0.05, ssm.n)
    J = ssm.jacobian(POINTS, None if at_zero else p)
    step = 1e-6
    for k in range(ssm.n):
        e = np.zeros(ssm.n)
        e[k] = step
        numeric = (project(ssm.matrix(p + e), POINTS) - project(ssm.matrix(p - e), POINTS)) / (
            2 * step
        )
        np.testing.assert_allclose(J[:, :, k], numeric, atol=1e-7)


def test_quad_homography_matches_opencv_and_batches():
    dst = CANONICAL * 100 + 250 + RNG.normal(0, 8, (3, 4, 2))
    batched = quad_homography(dst)
    for M, quad in zip(batched, dst, strict=True):
        reference = cv2.getPerspectiveTransform(
            CANONICAL.astype(np.float32), quad.astype(np.float32)
        )
        np.testing.assert_allclose(M / M[2, 2], reference / reference[2, 2], rtol=1e-4, atol=1e-4)
        np.testing.assert_allclose(project(M, CANONICAL), quad, atol=1e-9)
    src = dst[0]
    np.testing.assert_allclose(project(homography(src, dst[1]), src), dst[1], atol=1e-9)


@pytest.mark.parametrize("am", [SSD(), ZNCC()], ids=lambda a: a.name)
def test_am_jacobian_matches_finite_differences(am):
    values = RNG.uniform(0.2, 0.8, 64)
    J = RNG.normal(0, 1, (3, 64))  # d values / dp for 3 parameters
    z, scale = am.normalize(values)
    Jz = am.jacobian(z, scale, J)
    step = 1e-6
    for k in range(3):
        plus = am.normalize(values + step * J[k])[0]
        minus = am.normalize(values - step * J[k])[0]
        np.testing.assert_allclose(Jz[k], (plus - minus) / (2 * step), atol=1e-6)


def test_zncc_is_gain_bias_invariant_and_ssd_is_not():
    values = RNG.uniform(0.2, 0.8, 100)
    changed = 1.6 * values + 0.2
    zncc, ssd = ZNCC(), SSD()
    assert zncc.similarity(zncc.normalize(changed)[0], zncc.normalize(values)[0]) == pytest.approx(
        1.0
    )
    assert ssd.similarity(changed, values) < ssd.min_score


def test_region_center_is_where_a_planar_squares_centre_projects():
    """Seen in perspective, a square's centre lands on its image's diagonals, not on the image's
    area centroid (the servo's point feature must be the former)."""
    camera = PinholeCamera.look_at([0.6, -0.5, 0.3], [0.0, 0.0, 0.0], REALSENSE_640)
    square = np.array([[-0.1, -0.1, 0.0], [0.1, -0.1, 0.0], [0.1, 0.1, 0.0], [-0.1, 0.1, 0.0]])
    corners, _ = camera.project(square)
    centre, _ = camera.project(np.zeros((1, 3)))
    np.testing.assert_allclose(region_center(corners), centre[0], atol=1e-9)
    assert np.linalg.norm(centroid_of_area(corners) - centre[0]) > 0.3
    np.testing.assert_allclose(region_center(corners[:1]), corners[0])


def centroid_of_area(corners: np.ndarray) -> np.ndarray:
    """The polygon's centre of mass (shoelace), computed independently."""
    x, y = corners.T
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (3.0 * cross.sum())
