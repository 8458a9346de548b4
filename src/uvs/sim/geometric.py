"""The geometric simulator: a kinematic arm integrated at 500 Hz and a projected-point sensor.

No rendering: the tracked point is the true marker position projected through the cameras, with
configurable pixel noise, depth noise and latency. The servo loop runs on it unchanged.

Long because the arm, the sensor and the world built from them are one simulator, used and
tested together.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from uvs.clock import SimClock
from uvs.errors import ParameterError, finite_vector, positive
from uvs.features.layout import FeatureLayout
from uvs.geometry import PinholeCamera
from uvs.protocols import Arm, JointLimits
from uvs.robots.description import ActiveSubset
from uvs.sim.scenes import ServoScene


class _Trapezoid:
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


class SimArm:
    """A kinematic arm with position (``move_to``) and velocity control of its active joints.

    Velocity commands are followed with an acceleration limit and held until the next command.
    The arm never leaves its joint limits: it stops at them and counts a violation, as it does
    for a velocity command above a joint's speed limit (which it clips).
    """

    def __init__(
        self,
        subset: ActiveSubset,
        q0: np.ndarray,
        clock: SimClock,
        *,
        acceleration: float = 10.0,
        move_speed: float = 0.5,
        move_accel: float = 0.5,
    ) -> None:
        self.subset = subset
        self.dof = subset.robot.dof
        self.active_joints = subset.active
        self.joint_names = subset.names
        self.limits = JointLimits(subset.lower, subset.upper, subset.velocity_limits)
        self.clock = clock
        self.acceleration = positive("acceleration", acceleration)
        self.move_speed = positive("move_speed", move_speed)
        self.move_accel = positive("move_accel", move_accel)
        self._q = self._checked("q0", q0)
        self._qdot = np.zeros(subset.dof)
        self._command = np.zeros(subset.dof)
        self._move = None  # a path being followed: _Trapezoid, or follow's
        self._move_t = 0.0
        self.violations = 0
        self._history: deque[tuple[float, np.ndarray]] = deque(maxlen=int(2.0 / clock.period) + 2)
        self._history.append((clock.now(), self._q.copy()))
        clock.subscribe(self._step)

    def _checked(self, name: str, q: np.ndarray) -> np.ndarray:
        q = finite_vector(name, q, self.subset.dof)
        if not self.limits.contains(q):
            raise ParameterError(
                name, q, f"joint positions within {self.limits.lower} .. {self.limits.upper}"
            )
        return q

    def joint_positions(self) -> np.ndarray:
        return self._q.copy()

    def joint_velocities(self) -> np.ndarray:
        return self._qdot.copy()

    def position_at(self, t: float) -> np.ndarray:
        """Joint positions at an earlier time ``t`` (for sensor latency), interpolated."""
        times = [h[0] for h in self._history]
        if t <= times[0]:
            return self._history[0][1].copy()
        if t >= times[-1]:
            return self._q.copy()
        i = int(np.searchsorted(times, t))
        (t0, q0), (t1, q1) = self._history[i - 1], self._history[i]
        return q0 + (q1 - q0) * (t - t0) / (t1 - t0)

    def move_to(self, q: np.ndarray, blocking: bool = True) -> None:
        """Trapezoidal move along the joint-space line to ``q`` (refused outside the limits)."""
        goal = self._checked("q", q)
        delta = np.abs(goal - self._q)
        speed = self.move_speed
        if np.any(delta > 0):  # keep every joint under its speed limit
            ratio = np.linalg.norm(goal - self._q) / np.maximum(delta, 1e-12)
            speed = min(speed, float(np.min(self.limits.velocity * ratio)))
        self._qdot[:] = 0.0
        self.follow(_Trapezoid(self._q, goal, speed, self.move_accel))
        while blocking and self._move is not None:
            self.clock.tick()

    def follow(self, path) -> None:  # noqa: ANN001 (at(t) -> (q, qdot), duration)
        """Follow ``path``'s positions from now (``path.at(t)``, ``t`` s from now, up to
        ``path.duration``), then hold its end (a trajectory controller's setpoints)."""
        self._move, self._move_t = path, 0.0
        self._command = np.zeros(self.subset.dof)  # the end is held after the move

    def command_velocity(self, qdot: np.ndarray) -> None:
        """Follow joint velocity ``qdot`` (rad/s) until the next command or ``stop``."""
        qdot = finite_vector("qdot", qdot, self.subset.dof)
        too_fast = np.abs(qdot) > self.limits.velocity + 1e-9
        if np.any(too_fast):
            self.violations += 1
            qdot = np.clip(qdot, -self.limits.velocity, self.limits.velocity)
        self._move = None
        self._command = qdot

    def stop(self) -> None:
        """Stop now: cancel any move and hold the current position."""
        self._move = None
        self._command = np.zeros(self.subset.dof)
        self._qdot[:] = 0.0

    def _step(self, dt: float) -> None:
        if self._move is not None:
            self._move_t += dt
            self._q, self._qdot = self._move.at(self._move_t)
            if self._move_t >= self._move.duration:
                self._move = None
        else:
            dv = np.clip(
                self._command - self._qdot, -self.acceleration * dt, self.acceleration * dt
            )
            self._qdot = self._qdot + dv
            self._q = self._q + self._qdot * dt
        clipped = np.clip(self._q, self.limits.lower, self.limits.upper)
        hit = clipped != self._q
        if np.any(hit):
            self.violations += 1
            self._qdot[hit] = 0.0
            self._command = np.where(hit, 0.0, self._command)
            self._q = clipped
        self._history.append((self.clock.now() + dt, self._q.copy()))


class PointSensor:
    """Projects the arm's marker through every camera: ``y`` = stacked (u, v[, z])."""

    def __init__(
        self,
        arm: SimArm,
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


@dataclass
class GeometricWorld(SimWorld):
    """A scene's arm, cameras and point sensor on one simulation clock."""

    scene: ServoScene
    clock: SimClock
    arm: SimArm
    sensor: PointSensor

    @classmethod
    def build(
        cls,
        scene: ServoScene,
        *,
        cameras: int = 2,
        depth: bool = False,
        pixel_noise: float = 0.5,
        depth_noise: float = 0.001,
        latency: float = 0.0,
        rng: np.random.Generator | None = None,
        perfect_3d: bool = False,
    ) -> GeometricWorld:
        """``perfect_3d``: the scene's :meth:`~uvs.sim.scenes.ServoScene.perfect_3d_views`
        instead of its ``cameras``."""
        clock = SimClock()
        arm = SimArm(scene.subset(), scene.start_active(), clock)
        sensor = PointSensor(
            arm,
            scene.perfect_3d_views() if perfect_3d else scene.cameras(cameras),
            depth=depth,
            pixel_noise=pixel_noise,
            depth_noise=depth_noise,
            latency=latency,
            rng=rng,
        )
        return cls(scene, clock, arm, sensor)
