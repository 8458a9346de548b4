"""What every simulated world shares: the trapezoidal move both simulated arms follow, the
projected-point sensor, and target sampling and visibility (:class:`SimWorld`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np

from uvs.errors import ParameterError
from uvs.features.layout import FeatureLayout
from uvs.geometry import PinholeCamera
from uvs.protocols import Arm, Clock
from uvs.robots.description import ActiveSubset
from uvs.sim.scenes import ServoScene


class Trapezoid:
    """Straight joint-space line, trapezoidal speed profile along its arc length."""

    def __init__(self, start: np.ndarray, goal: np.ndarray, speed: float, accel: float) -> None:
        self.start, self.goal, self.delta = start, goal.copy(), goal - start
        length = float(np.linalg.norm(self.delta))
        self.length = length
        if length < speed**2 / accel:  # never reaches full speed
            self.t_acc = np.sqrt(length / accel)
            self.speed = accel * self.t_acc
        else:
            self.t_acc = speed / accel
            self.speed = speed
        self.t_flat = (length - self.speed * self.t_acc) / self.speed if length > 0 else 0.0
        self.accel = accel
        self.duration = 2 * self.t_acc + self.t_flat

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity ``t`` seconds after the start."""
        if self.length == 0 or t >= self.duration:
            return self.goal.copy(), np.zeros_like(self.delta)  # exactly the goal
        a, ta, tf = self.accel, self.t_acc, self.t_flat
        if t < ta:
            s, v = 0.5 * a * t**2, a * t
        elif t < ta + tf:
            s, v = 0.5 * a * ta**2 + self.speed * (t - ta), self.speed
        else:
            r = self.duration - t
            s, v = self.length - 0.5 * a * r**2, a * r
        unit = self.delta / self.length
        return self.start + s * unit, v * unit


class SimulatedArm(Protocol):
    """What a :class:`PointSensor` reads of a simulated arm (``SimArm``, ``MujocoArm``)."""

    subset: ActiveSubset
    clock: Clock

    def position_at(self, t: float) -> np.ndarray: ...


class PointSensor:
    """Projects the arm's marker through every camera: ``y`` = stacked (u, v[, z])."""

    def __init__(
        self,
        arm: SimulatedArm,
        cameras: Sequence[PinholeCamera],
        *,
        depth: bool = False,
        pixel_noise: float = 0.0,
        depth_noise: float = 0.0,
        latency: float = 0.0,
        rng: np.random.Generator | None = None,
        point: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> None:
        for name, value in (
            ("pixel_noise", pixel_noise),
            ("depth_noise", depth_noise),
            ("latency", latency),
        ):
            if not (np.isfinite(value) and value >= 0):
                raise ParameterError(name, value, "a finite number >= 0")
        self.arm = arm
        self.cameras = list(cameras)
        self.layout = FeatureLayout.points([(c.width, c.height) for c in self.cameras], 1, depth)
        self.size = self.layout.size
        self.pixel_noise, self.depth_noise, self.latency = pixel_noise, depth_noise, latency
        self.rng = rng or np.random.default_rng(0)
        self.point = point or arm.subset.marker_position

    def true_features(self, q: np.ndarray) -> np.ndarray:
        """Noise-free features at joint positions ``q``."""
        return self.features_at(self.point(q))

    def features_at(self, X: np.ndarray) -> np.ndarray:
        """Noise-free features of the world point ``X``."""
        uv, depth = zip(*(cam.project(X) for cam in self.cameras), strict=True)
        return self.layout.stack([np.atleast_2d(p) for p in uv], [np.atleast_1d(d) for d in depth])

    def true_jacobian(self, q: np.ndarray) -> np.ndarray:
        """The analytic visual-motor Jacobian dy/dq (camera model x kinematics)."""
        X, Jx = self.point(q), self.arm.subset.marker_jacobian(q)
        rows = []
        for cam in self.cameras:
            rows.append(cam.projection_jacobian(X) @ Jx)
            if self.layout.has_depth:
                rows.append(cam.depth_jacobian(X)[None, :] @ Jx)
        return np.vstack(rows)

    def observed_point(self) -> np.ndarray:
        """Where the sensor sees the marker now (as it was ``latency`` seconds ago)."""
        return self.point(self.arm.position_at(self.arm.clock.now() - self.latency))

    def measure(self) -> np.ndarray:
        y = self.features_at(self.observed_point())
        noise = np.full(self.size, self.pixel_noise)
        for s in self.layout.slots:
            if s.z is not None:
                noise[s.z] = self.depth_noise
        return y + self.rng.normal(0.0, 1.0, self.size) * noise


class SimWorld:
    """What every simulated world shares: target sampling and visibility through its sensor.

    Subclasses provide ``scene``, ``arm``, ``clock`` and ``sensor`` (a :class:`PointSensor`).
    """

    scene: ServoScene
    arm: Arm
    sensor: PointSensor

    @property
    def layout(self) -> FeatureLayout:
        return self.sensor.layout

    def visible(self, q: np.ndarray, margin: float = 20.0) -> bool:
        """Whether the marker at ``q`` is in front of and inside every camera, ``margin`` px in."""
        X = self.sensor.point(q)
        for cam in self.sensor.cameras:
            (u, v), depth = cam.project(X)
            if depth <= 0.1 or not (
                margin <= u <= cam.width - 1 - margin and margin <= v <= cam.height - 1 - margin
            ):
                return False
        return True

    def sample_target(
        self, rng: np.random.Generator, min_distance: float = 30.0, tries: int = 1000
    ) -> tuple[np.ndarray, np.ndarray]:
        """A reachable goal: joints drawn in the scene ranges, projected, visible, off the start."""
        start = self.sensor.true_features(self.arm.joint_positions())
        for _ in range(tries):
            q = self.scene.sample_joints(rng)
            if not self.visible(q):
                continue
            y = self.sensor.true_features(q)
            if self.layout.image_error(y - start) >= min_distance:
                return q, y
        raise RuntimeError(f"no visible target found in {tries} tries for scene {self.scene.name}")
