"""Excitation trajectories for identifying a WAM's inverse dynamics.

- :func:`gaussian_setpoints`: the seed's excitation, normally distributed joint set-points
  (zero mean around a centre, standard deviation a fraction of each joint's half range, clipped
  inside the limits); all joints move, or a single one while the others stay at the centre.
- :class:`FourierTrajectory`: a finite Fourier series per joint (Swevers et al. 1997), smooth
  and periodic, for testing on motion the models never saw.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvs.errors import ParameterError, finite_vector, in_range, positive
from uvs.robots import RobotDescription


def _centre(robot: RobotDescription, centre: Sequence[float] | None, margin: float) -> np.ndarray:
    lower, upper = np.asarray(robot.lower) + margin, np.asarray(robot.upper) - margin
    c = np.zeros(robot.dof) if centre is None else finite_vector("centre", centre, robot.dof)
    if np.any(c < lower) or np.any(c > upper):
        raise ParameterError("centre", c, f"joint positions within {lower} .. {upper}")
    return c


def gaussian_setpoints(
    robot: RobotDescription,
    rng: np.random.Generator,
    count: int = 1000,
    *,
    centre: Sequence[float] | None = None,
    spread: float = 0.25,
    joint: int | None = None,
    margin: float = 0.05,
) -> np.ndarray:
    """``count`` joint set-points, shape (count, dof).

    Joint ``i`` is ``centre[i] + N(0, (spread * (upper[i] - lower[i]) / 2)^2)``, clipped to
    ``margin`` inside its limits. With ``joint`` (0-based) only that joint moves.
    """
    if not isinstance(count, int | np.integer) or count < 1:
        raise ParameterError("count", count, "an integer >= 1")
    in_range("spread", spread, 0.0, 1.0, low_open=True)
    in_range("margin", margin, 0.0, 0.5)
    if joint is not None and not (isinstance(joint, int | np.integer) and 0 <= joint < robot.dof):
        raise ParameterError("joint", joint, f"a joint index in 0..{robot.dof - 1}")
    c = _centre(robot, centre, margin)
    lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)
    std = spread * (upper - lower) / 2.0
    if joint is not None:
        std = np.where(np.arange(robot.dof) == joint, std, 0.0)
    points = c + rng.standard_normal((int(count), robot.dof)) * std
    return np.clip(points, lower + margin, upper - margin)


@dataclass(frozen=True)
class FourierTrajectory:
    """``q_i(t) = q0_i + sum_k a_ik/(w k) sin(w k t) - b_ik/(w k) cos(w k t)``, ``w = 2 pi f``.

    The velocity is ``sum_k a_ik cos(w k t) + b_ik sin(w k t)``; the constant ``q0`` is chosen
    so that the mean position is ``centre``.
    """

    centre: np.ndarray  # (dof,)
    a: np.ndarray  # (dof, harmonics)
    b: np.ndarray  # (dof, harmonics)
    frequency: float  # fundamental (Hz)

    @property
    def period(self) -> float:
        return 1.0 / self.frequency

    @property
    def dof(self) -> int:
        return self.centre.size

    def _harmonics(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w = 2.0 * np.pi * self.frequency * np.arange(1, self.a.shape[1] + 1)
        phase = np.multiply.outer(np.atleast_1d(np.asarray(t, float)), w)  # (n, harmonics)
        return w, np.sin(phase), np.cos(phase)

    def position(self, t: np.ndarray | float) -> np.ndarray:
        w, s, c = self._harmonics(t)
        return self.centre + s @ (self.a / w).T - c @ (self.b / w).T

    def velocity(self, t: np.ndarray | float) -> np.ndarray:
        _, s, c = self._harmonics(t)
        return c @ self.a.T + s @ self.b.T

    def acceleration(self, t: np.ndarray | float) -> np.ndarray:
        w, s, c = self._harmonics(t)
        return -s @ (self.a * w).T + c @ (self.b * w).T


def fourier_trajectory(
    robot: RobotDescription,
    rng: np.random.Generator,
    *,
    harmonics: int = 5,
    frequency: float = 0.1,
    centre: Sequence[float] | None = None,
    speed: float = 0.8,
    margin: float = 0.1,
) -> FourierTrajectory:
    """A random Fourier trajectory inside the limits with peak joint speeds about ``speed``.

    Coefficients are drawn N(0, 1/k) for harmonic k (smoother high harmonics), then each joint is
    scaled so its peak speed is ``speed`` times its velocity limit and its excursion stays
    ``margin`` inside its limits.
    """
    if not isinstance(harmonics, int | np.integer) or not 1 <= harmonics <= 20:
        raise ParameterError("harmonics", harmonics, "an integer in 1..20")
    positive("frequency", frequency)
    in_range("speed", speed, 0.0, 1.0, low_open=True)
    c = _centre(robot, centre, margin)
    k = np.arange(1, harmonics + 1)
    a = rng.standard_normal((robot.dof, harmonics)) / k
    b = rng.standard_normal((robot.dof, harmonics)) / k
    raw = FourierTrajectory(c, a, b, frequency)
    t = np.linspace(0.0, raw.period, 2000, endpoint=False)
    excursion = np.abs(raw.position(t) - c).max(axis=0)
    room = np.minimum(np.asarray(robot.upper) - margin - c, c - np.asarray(robot.lower) - margin)
    peak = np.abs(raw.velocity(t)).max(axis=0)
    scale = np.minimum(speed * np.asarray(robot.velocity_limits) / peak, room / excursion)
    return FourierTrajectory(c, a * scale[:, None], b * scale[:, None], frequency)
