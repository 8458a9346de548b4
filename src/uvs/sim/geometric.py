"""The geometric simulator: a kinematic arm integrated at 500 Hz and the projected-point sensor
(:class:`~uvs.sim.base.PointSensor`).

No rendering: the tracked point is the true marker position projected through the cameras, with
configurable pixel noise, depth noise and latency. The servo loop runs on it unchanged.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvs.clock import SimClock
from uvs.errors import ParameterError, finite_vector, positive
from uvs.geometry import Intrinsics
from uvs.protocols import JointLimits
from uvs.robots.description import ActiveSubset
from uvs.sim.base import PointSensor, SimWorld, Trapezoid
from uvs.sim.scenes import ServoScene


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
        self._move = None  # a path being followed: Trapezoid, or follow's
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
        self.follow(Trapezoid(self._q, goal, speed, self.move_accel))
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
        intrinsics: Sequence[Intrinsics] | None = None,
    ) -> GeometricWorld:
        """``perfect_3d``: the scene's :meth:`~uvs.sim.scenes.ServoScene.perfect_3d_views`
        instead of its ``cameras``; ``intrinsics``: each camera's, left first (None: the
        scene's)."""
        clock = SimClock()
        arm = SimArm(scene.subset(), scene.start_active(), clock)
        views = scene.cameras(cameras) if intrinsics is None else scene.cameras(cameras, intrinsics)
        sensor = PointSensor(
            arm,
            scene.perfect_3d_views() if perfect_3d else views,
            depth=depth,
            pixel_noise=pixel_noise,
            depth_noise=depth_noise,
            latency=latency,
            rng=rng,
        )
        return cls(scene, clock, arm, sensor)
