"""The seams between packages: small typed protocols every backend implements.

Joint vectors at the ``Arm`` seam are in *active-joint space*: one entry per active joint, in the
order of ``Arm.active_joints``; the other joints stay locked where the backend holds them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class JointLimits:
    """Position limits (rad) and speed limits (rad/s) of the active joints."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray

    def contains(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))


@runtime_checkable
class Clock(Protocol):
    """Simulation time or wall time; everything that waits or stamps takes one."""

    def now(self) -> float: ...

    def sleep(self, seconds: float) -> None: ...


@runtime_checkable
class Arm(Protocol):
    """A robot arm with position and velocity control of its active joints."""

    dof: int
    active_joints: tuple[int, ...]
    joint_names: tuple[str, ...]
    limits: JointLimits
    clock: Clock

    def joint_positions(self) -> np.ndarray: ...

    def move_to(self, q: np.ndarray, blocking: bool = True) -> None: ...

    def command_velocity(self, qdot: np.ndarray) -> None: ...

    def stop(self) -> None: ...


@runtime_checkable
class FeatureSource(Protocol):
    """Produces the feature vector ``y`` (stacked image coordinates, optionally depths)."""

    size: int

    def measure(self) -> np.ndarray: ...
