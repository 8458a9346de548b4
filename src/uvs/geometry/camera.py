"""Pinhole cameras (seed eqs. 3.1/3.2), CCD cameras (a pinhole whose intrinsics come from its
lens and sensor: seed 4.1), orthographic cameras and stereo rigs.

Camera frame: x right, y down, z forward (optical axis). Pixels: u right, v down, float; the
centre of the top-left pixel is (0, 0).

Long because the camera models are one family: the intrinsics (pinhole, CCD), the pinhole
camera's projections and Jacobians, the orthographic camera that overrides them, and the rig.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvs.errors import ParameterError, finite_vector, positive
from uvs.geometry.transforms import _matrix, _points, homogeneous


def _positive_int(name: str, value: int) -> int:
    if int(value) != value or value < 1:
        raise ParameterError(name, value, "an integer >= 1")
    return int(value)


@dataclass(frozen=True)
class Intrinsics:
    """Focal lengths and principal point in pixels, image size in pixels."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self) -> None:
        positive("fx", self.fx)
        positive("fy", self.fy)
        for name in ("cx", "cy"):
            if not np.isfinite(getattr(self, name)):
                raise ParameterError(name, getattr(self, name), "a finite number")
        _positive_int("width", self.width)
        _positive_int("height", self.height)

    @property
    def K(self) -> np.ndarray:
        """3x3 calibration matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @classmethod
    def from_ccd(
        cls,
        focal_length: float,
        pixel_pitch: Sequence[float],
        image_size: Sequence[int],
        principal_point: Sequence[float] | None = None,
    ) -> Intrinsics:
        """From a focal length (m), pixel pitch (sx, sy) in m/pixel and image size (w, h).

        The principal point defaults to the image centre ((w - 1) / 2, (h - 1) / 2).
        """
        f = positive("focal_length", focal_length)
        sx, sy = finite_vector("pixel_pitch", pixel_pitch, 2)
        positive("pixel_pitch[0]", sx)
        positive("pixel_pitch[1]", sy)
        size = np.asarray(image_size)
        if size.shape != (2,):
            raise ParameterError("image_size", image_size, "(width, height)")
        w = _positive_int("image_size[0]", size[0])
        h = _positive_int("image_size[1]", size[1])
        if principal_point is None:
            cx, cy = (w - 1) / 2.0, (h - 1) / 2.0
        else:
            cx, cy = finite_vector("principal_point", principal_point, 2)
        return cls(float(f / sx), float(f / sy), float(cx), float(cy), w, h)

    @classmethod
    def from_sensor(
        cls, focal_length: float, sensor_size: Sequence[float], pixel_pitch: Sequence[float]
    ) -> Intrinsics:
        """A CCD camera: a lens of ``focal_length`` on a sensor ``sensor_size`` (width, height)
        whose pixels are ``pixel_pitch`` (sx, sy) apart, all in one unit (e.g. mm).

        fx = f / sx and fy = f / sy; the image holds the whole pixels that fit on the sensor;
        the principal point is its centre.
        """
        width, height = finite_vector("sensor_size", sensor_size, 2)
        sx, sy = finite_vector("pixel_pitch", pixel_pitch, 2)
        positive("sensor_size[0]", width)
        positive("sensor_size[1]", height)
        positive("pixel_pitch[0]", sx)
        positive("pixel_pitch[1]", sy)
        # a sensor an exact number of pixels wide stays so despite rounding (4.8 / 0.0075)
        size = [math.floor(side / pitch + 1e-6) for side, pitch in ((width, sx), (height, sy))]
        if min(size) < 1:
            raise ParameterError("pixel_pitch", pixel_pitch, "pixels smaller than the sensor")
        return cls.from_ccd(focal_length, (sx, sy), size)

    @classmethod
    def from_focal(cls, f: float, width: int, height: int) -> Intrinsics:
        """Square pixels, focal length ``f`` in pixels (seed eq. 3.1), centred principal point."""
        f = positive("f", f)
        w, h = _positive_int("width", width), _positive_int("height", height)
        return cls(f, f, (w - 1) / 2.0, (h - 1) / 2.0, w, h)


def _rotation(name: str, value: object) -> np.ndarray:
    R = _matrix(name, value, (3, 3))
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise ParameterError(name, value, "a rotation matrix (orthonormal, det +1)")
    return R


def _unit(name: str, value: np.ndarray, what: str) -> np.ndarray:
    n = np.linalg.norm(value)
    if n < 1e-9:
        raise ParameterError(name, value, what)
    return value / n


class PinholeCamera:
    """Pinhole camera: ``X_cam = R (X - C)``, ``x = K R [I | -C] X`` (seed eq. 3.2)."""

    def __init__(
        self,
        intrinsics: Intrinsics,
        R: np.ndarray | None = None,
        C: Sequence[float] | np.ndarray | None = None,
    ) -> None:
        if not isinstance(intrinsics, Intrinsics):
            raise ParameterError("intrinsics", intrinsics, "an Intrinsics instance")
        self.intrinsics = intrinsics
        self._R = np.eye(3) if R is None else _rotation("R", R)
        self._C = np.zeros(3) if C is None else finite_vector("C", C, 3)

    @property
    def K(self) -> np.ndarray:
        """3x3 calibration matrix."""
        return self.intrinsics.K

    @property
    def R(self) -> np.ndarray:
        """World-to-camera rotation."""
        return self._R.copy()

    @property
    def C(self) -> np.ndarray:
        """Camera centre in world coordinates (m)."""
        return self._C.copy()

    @property
    def P(self) -> np.ndarray:
        """3x4 projection matrix ``K R [I | -C]``."""
        return self.K @ self._R @ np.hstack([np.eye(3), -self._C[:, None]])

    @property
    def width(self) -> int:
        """Image width (pixels)."""
        return self.intrinsics.width

    @property
    def height(self) -> int:
        """Image height (pixels)."""
        return self.intrinsics.height

    @property
    def world_to_camera(self) -> np.ndarray:
        """4x4 transform mapping world points into the camera frame."""
        return homogeneous(self._R, -self._R @ self._C)

    def _to_camera(self, X: np.ndarray) -> tuple[np.ndarray, bool]:
        pts, single = _points("X", X)
        return (pts - self._C) @ self._R.T, single

    def project(self, X: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixels ``uv`` (N, 2) and depths (N,) (camera z, m) of world points ``X`` (N, 3).

        A single (3,) point gives ``uv`` of shape (2,) and a 0-d depth. Points with depth <= 0
        are behind the camera; their pixels are meaningless (inf at depth 0).
        """
        Xc, single = self._to_camera(X)
        k = self.intrinsics
        z = Xc[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.column_stack([k.fx * Xc[:, 0] / z + k.cx, k.fy * Xc[:, 1] / z + k.cy])
        return (uv[0], z[0]) if single else (uv, z)

    def deproject(self, uv: Sequence[float] | np.ndarray, depth: float | np.ndarray) -> np.ndarray:
        """World points at pixels ``uv`` (N, 2) or (2,) and depths (camera z, m); undoes project."""
        pix = np.asarray(uv, dtype=float)
        if pix.shape[-1:] != (2,) or pix.ndim not in (1, 2) or not np.all(np.isfinite(pix)):
            raise ParameterError("uv", uv, "finite (2,) or (N, 2) pixel coordinates")
        single = pix.ndim == 1
        pix = np.atleast_2d(pix)
        z = np.asarray(depth, dtype=float)
        if z.ndim > 1 or (z.ndim == 1 and z.size != len(pix)) or not np.all(np.isfinite(z)):
            raise ParameterError("depth", depth, f"a finite number or {len(pix)} finite numbers")
        z = np.broadcast_to(z, (len(pix),))
        k = self.intrinsics
        Xc = np.column_stack([(pix[:, 0] - k.cx) / k.fx * z, (pix[:, 1] - k.cy) / k.fy * z, z])
        X = Xc @ self._R + self._C
        return X[0] if single else X

    def in_image(self, uv: Sequence[float] | np.ndarray) -> np.ndarray:
        """Whether pixels lie inside the image: 0 <= u <= width-1 and 0 <= v <= height-1."""
        pix = np.asarray(uv, dtype=float)
        if pix.shape[-1:] != (2,):
            raise ParameterError("uv", uv, "(2,) or (N, 2) pixel coordinates")
        u, v = pix[..., 0], pix[..., 1]
        return (u >= 0) & (u <= self.width - 1) & (v >= 0) & (v <= self.height - 1)

    def projection_jacobian(self, X: Sequence[float] | np.ndarray) -> np.ndarray:
        """d(u, v)/dX_world (2, 3) at one world point."""
        X = finite_vector("X", X, 3)
        x, y, z = self._R @ (X - self._C)
        if z == 0:
            raise ParameterError("X", X, "a point off the camera's focal plane (depth != 0)")
        k = self.intrinsics
        d_cam = np.array([[k.fx / z, 0.0, -k.fx * x / z**2], [0.0, k.fy / z, -k.fy * y / z**2]])
        return d_cam @ self._R

    def depth_jacobian(self, X: Sequence[float] | np.ndarray) -> np.ndarray:
        """d(depth)/dX_world (3,) (constant: the optical axis in world coordinates)."""
        finite_vector("X", X, 3)
        return self._R[2].copy()

    @classmethod
    def look_at(
        cls,
        eye: Sequence[float] | np.ndarray,
        target: Sequence[float] | np.ndarray,
        intrinsics: Intrinsics,
        up: Sequence[float] | np.ndarray = (0.0, 0.0, 1.0),
    ) -> PinholeCamera:
        """Camera at ``eye`` looking at ``target``, image up (-v) along world ``up`` projected."""
        eye = finite_vector("eye", eye, 3)
        target = finite_vector("target", target, 3)
        up = finite_vector("up", up, 3)
        z = _unit("target", target - eye, "a point different from eye")
        up_perp = up - (up @ z) * z
        y = -_unit("up", up_perp, "a direction not parallel to the viewing direction")
        x = np.cross(y, z)
        return cls(intrinsics, np.vstack([x, y, z]), eye)


class OrthographicCamera(PinholeCamera):
    """An orthographic (parallel-projection) camera: ``uv = s (R (X - C))[:2] + (cx, cy)`` with
    ``s`` = ``intrinsics.fx`` pixels per metre, whatever the depth. Two of them looking along
    orthogonal axes see a point's exact 3-D coordinates (the perfect-3-D sensor)."""

    def project(self, X: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        Xc, single = self._to_camera(X)
        k = self.intrinsics
        uv = np.column_stack([k.fx * Xc[:, 0] + k.cx, k.fy * Xc[:, 1] + k.cy])
        return (uv[0], Xc[0, 2]) if single else (uv, Xc[:, 2])

    def deproject(self, uv: Sequence[float] | np.ndarray, depth: float | np.ndarray) -> np.ndarray:
        pix = np.atleast_2d(np.asarray(uv, dtype=float))
        if pix.shape[1:] != (2,) or not np.all(np.isfinite(pix)):
            raise ParameterError("uv", uv, "finite (2,) or (N, 2) pixel coordinates")
        z = np.broadcast_to(np.asarray(depth, dtype=float), (len(pix),))
        k = self.intrinsics
        Xc = np.column_stack([(pix[:, 0] - k.cx) / k.fx, (pix[:, 1] - k.cy) / k.fy, z])
        X = Xc @ self._R + self._C
        return X[0] if np.ndim(uv) == 1 else X

    def projection_jacobian(self, X: Sequence[float] | np.ndarray) -> np.ndarray:
        finite_vector("X", X, 3)
        return np.diag([self.intrinsics.fx, self.intrinsics.fy]) @ self._R[:2]


class StereoRig:
    """A set of cameras observing the same scene."""

    def __init__(self, cameras: Sequence[PinholeCamera]) -> None:
        self.cameras = list(cameras)
        if not self.cameras or not all(isinstance(c, PinholeCamera) for c in self.cameras):
            raise ParameterError("cameras", cameras, "a non-empty sequence of PinholeCamera")

    @classmethod
    def side_by_side(
        cls,
        center: Sequence[float] | np.ndarray,
        target: Sequence[float] | np.ndarray,
        baseline: float,
        intrinsics: Intrinsics | Sequence[Intrinsics],
        up: Sequence[float] | np.ndarray = (0.0, 0.0, 1.0),
    ) -> StereoRig:
        """Left and right cameras at ``center -/+ baseline/2`` along the image-right axis of a
        camera at ``center`` looking at ``target``; both cameras look at ``target``.
        ``intrinsics``: both cameras', or the left's and the right's (e.g. a pinhole and a
        CCD camera, seed 4.1)."""
        center = finite_vector("center", center, 3)
        baseline = positive("baseline", baseline)
        pair = [intrinsics] * 2 if isinstance(intrinsics, Intrinsics) else list(intrinsics)
        if len(pair) != 2:
            raise ParameterError("intrinsics", intrinsics, "one Intrinsics, or two (left, right)")
        right = PinholeCamera.look_at(center, target, pair[0], up).R[0]
        offset = 0.5 * baseline * right
        return cls(
            [
                PinholeCamera.look_at(center + side * offset, target, camera, up)
                for side, camera in zip((-1.0, 1.0), pair, strict=True)
            ]
        )

    def project(self, X: Sequence[float] | np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Per-camera pixels and depths of world points ``X`` (as :meth:`PinholeCamera.project`)."""
        results = [camera.project(X) for camera in self.cameras]
        return [uv for uv, _ in results], [depth for _, depth in results]
