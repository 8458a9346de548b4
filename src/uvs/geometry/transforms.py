"""Rotations and rigid homogeneous transforms (4x4 matrices, metres and radians)."""

from __future__ import annotations

import numpy as np

from uvs.errors import ParameterError, finite_vector


def _matrix(name: str, value: object, shape: tuple[int, int]) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise ParameterError(name, value, f"a {shape[0]}x{shape[1]} matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, value, "finite numbers (no NaN or inf)")
    return arr


def _points(name: str, value: object) -> tuple[np.ndarray, bool]:
    """Return ``value`` as an (N, 3) array and whether it was a single (3,) point."""
    arr = np.asarray(value, dtype=float)
    single = arr.ndim == 1
    if arr.shape[-1:] != (3,) or arr.ndim not in (1, 2):
        raise ParameterError(name, value, f"a (3,) point or (N, 3) points, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, value, "finite numbers (no NaN or inf)")
    return np.atleast_2d(arr), single


def rot_x(a: float) -> np.ndarray:
    """Rotation by ``a`` radians about the x axis."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    """Rotation by ``a`` radians about the y axis."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    """Rotation by ``a`` radians about the z axis."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def homogeneous(R: np.ndarray | None = None, t: np.ndarray | None = None) -> np.ndarray:
    """4x4 transform from rotation ``R`` (default identity) and translation ``t`` (default 0)."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = _matrix("R", R, (3, 3))
    if t is not None:
        T[:3, 3] = finite_vector("t", t, 3)
    return T


def translation(x: float, y: float, z: float) -> np.ndarray:
    """4x4 pure translation."""
    return homogeneous(t=[x, y, z])


def invert(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid transform: (R, t) -> (R^T, -R^T t)."""
    T = _matrix("T", T, (4, 4))
    R, t = T[:3, :3], T[:3, 3]
    return homogeneous(R.T, -R.T @ t)


def transform_points(T: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Apply ``T`` to points ``P`` of shape (N, 3) or (3,); the result has the same shape."""
    T = _matrix("T", T, (4, 4))
    pts, single = _points("P", P)
    out = pts @ T[:3, :3].T + T[:3, 3]
    return out[0] if single else out
