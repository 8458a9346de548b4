"""Visual error features: image points, optional depths, stacked across cameras (seed 3.2).

A feature vector ``y`` holds, camera by camera and point by point, ``u, v`` in pixels and, when
depth is a feature, ``z`` in metres (eq. 3.4). :class:`FeatureLayout` says which entry is which.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvs.errors import ParameterError, finite_vector


@dataclass(frozen=True)
class PointSlot:
    """Where one tracked point of one camera sits in ``y``."""

    camera: int
    u: int
    v: int
    z: int | None = None


@dataclass(frozen=True)
class FeatureLayout:
    """The meaning of each entry of the feature vector."""

    slots: tuple[PointSlot, ...]
    image_sizes: tuple[tuple[int, int], ...]  # (width, height) per camera

    @classmethod
    def points(
        cls, image_sizes: list[tuple[int, int]], n_points: int = 1, depth: bool = False
    ) -> FeatureLayout:
        """``n_points`` points seen by every camera, each as (u, v) or (u, v, z)."""
        per_point = 3 if depth else 2
        slots, i = [], 0
        for cam in range(len(image_sizes)):
            for _ in range(n_points):
                slots.append(PointSlot(cam, i, i + 1, i + 2 if depth else None))
                i += per_point
        return cls(tuple(slots), tuple(tuple(s) for s in image_sizes))

    @property
    def size(self) -> int:
        return sum(3 if s.z is not None else 2 for s in self.slots)

    @property
    def has_depth(self) -> bool:
        return any(s.z is not None for s in self.slots)

    def image_error(self, e: np.ndarray) -> float:
        """Largest pixel distance over all tracked points (px)."""
        return max(float(np.hypot(e[s.u], e[s.v])) for s in self.slots)

    def depth_error(self, e: np.ndarray) -> float | None:
        """Largest absolute depth error (m), or None when depth is not a feature."""
        depths = [abs(float(e[s.z])) for s in self.slots if s.z is not None]
        return max(depths) if depths else None

    def uv(self, y: np.ndarray, camera: int) -> np.ndarray:
        """The (n, 2) image points of one camera in ``y`` (or in each row of a 2-D array)."""
        y = np.asarray(y)
        idx = [(s.u, s.v) for s in self.slots if s.camera == camera]
        return np.stack([y[..., [u, v]] for u, v in idx], axis=-2)

    def depths(self, y: np.ndarray, camera: int) -> np.ndarray | None:
        """The depths of one camera's points in ``y``, or None without depth features."""
        idx = [s.z for s in self.slots if s.camera == camera and s.z is not None]
        return np.asarray(y)[..., idx] if idx else None

    def check_target(self, target: np.ndarray, name: str = "target") -> np.ndarray:
        """Validate a goal feature vector: right size, finite, pixels inside each image."""
        target = finite_vector(name, target, self.size)
        for s in self.slots:
            width, height = self.image_sizes[s.camera]
            u, v = target[s.u], target[s.v]
            if not (0 <= u <= width - 1 and 0 <= v <= height - 1):
                raise ParameterError(
                    name, (u, v), f"pixels inside camera {s.camera}'s {width}x{height} image"
                )
            if s.z is not None and target[s.z] <= 0:
                raise ParameterError(name, target[s.z], "a positive depth (m)")
        return target

    def stack(self, uv: list[np.ndarray], depth: list[np.ndarray] | None = None) -> np.ndarray:
        """Build ``y`` from per-camera (n, 2) points and (n,) depths."""
        y = np.empty(self.size)
        seen = [0] * len(self.image_sizes)
        for s in self.slots:
            k = seen[s.camera]
            y[s.u], y[s.v] = uv[s.camera][k]
            if s.z is not None:
                if depth is None:
                    raise ParameterError("depth", None, "per-camera depths for a depth layout")
                y[s.z] = depth[s.camera][k]
            seen[s.camera] += 1
        return y
