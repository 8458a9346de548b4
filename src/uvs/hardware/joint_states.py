"""What the ROS 1 and ROS 2 arm clients mean the same way by an arm's joints and its joint states.

:class:`ActiveJoints`: a run drives some of an arm's joints; its vectors (positions, velocities)
are in active-joint space, the driver's in full length. :class:`LatestJointState`: the newest
accepted joint state and its age on the wall clock since it arrived (a simulation's ROS time
stands still while it waits for a camera frame; a dead driver's states only age); older than
``stale_after`` it is :class:`~uvs.errors.StaleData` naming the topic and the last refusal.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from uvs.errors import ParameterError, StaleData, finite_vector, positive
from uvs.hardware.messages import Refusals
from uvs.protocols import JointLimits
from uvs.robots import RobotDescription

log = logging.getLogger(__name__)


class ActiveJoints:
    """``robot``'s joints ``indices`` (0-based): their names, limits, and the full-length vectors
    a driver takes."""

    def __init__(
        self, robot: RobotDescription, indices: Sequence[int], names: Sequence[str] | None = None
    ) -> None:
        self.dof = robot.dof
        self.indices = tuple(int(j) for j in indices)
        if not self.indices or any(not 0 <= j < self.dof for j in self.indices):
            raise ParameterError("active_joints", indices, f"indices in 0..{self.dof - 1}")
        self._idx = list(self.indices)
        names = robot.names if names is None else names
        self.names = tuple(names[j] for j in self.indices)
        self.limits = JointLimits(
            np.asarray(robot.lower)[self._idx],
            np.asarray(robot.upper)[self._idx],
            np.asarray(robot.velocity_limits)[self._idx],
        )

    def of(self, full: np.ndarray) -> np.ndarray:
        """The active joints' entries of the full-length ``full``."""
        return full[self._idx]

    def expand(self, name: str, values: np.ndarray, base: np.ndarray) -> np.ndarray:
        """``base`` (full length) with the active joints set to ``values`` (checked finite)."""
        full = np.array(base, float)
        full[self._idx] = finite_vector(name, values, len(self._idx))
        return full

    def target(self, q: np.ndarray, locked: np.ndarray) -> np.ndarray:
        """The full-length move target: ``q`` on the active joints (refused outside the limits),
        ``locked`` on the others."""
        full = self.expand("q", q, locked)
        if not self.limits.contains(self.of(full)):
            raise ParameterError("q", q, f"within {self.limits.lower} .. {self.limits.upper}")
        return full

    def velocity(self, qdot: np.ndarray) -> np.ndarray:
        """The full-length velocity command: ``qdot`` on the active joints, clipped to their
        limits (with a warning), 0 on the others."""
        qdot = finite_vector("qdot", qdot, len(self._idx))
        if np.any(np.abs(qdot) > self.limits.velocity):
            log.warning("velocity %s clipped to the joint limits %s", qdot, self.limits.velocity)
            qdot = np.clip(qdot, -self.limits.velocity, self.limits.velocity)
        return self.expand("qdot", qdot, np.zeros(self.dof))


class JointReading(NamedTuple):
    """One accepted joint state: when it arrived (``time.monotonic``), the positions, the
    velocities (None when the message had none) and its header stamp (s, the driver's clock)."""

    arrived: float
    q: np.ndarray
    qdot: np.ndarray | None
    stamp: float


class LatestJointState:
    """The newest :class:`JointReading` of ``topic``; ``take()`` (if given) first takes a newer
    one from where the messages wait (ROS 2's polled subscription). Reads take ``lock`` (the
    arm's, shared with its commands); call :meth:`age` and :meth:`stale` under it."""

    def __init__(
        self,
        topic: str,
        stale_after: float,
        refused: Refusals,
        lock: threading.Lock,
        take: Callable[[], None] = lambda: None,
    ) -> None:
        self.topic, self.refused, self.lock = topic, refused, lock
        self.stale_after = positive("stale_after", stale_after)
        self.reading: JointReading | None = None
        self._take = take

    def put(
        self,
        q: np.ndarray,
        qdot: np.ndarray | None,
        stamp: float = float("nan"),
        arrived: float | None = None,
    ) -> None:
        """Keep a new reading that arrived at ``arrived`` (``time.monotonic``; None: now), under
        the lock."""
        now = time.monotonic() if arrived is None else arrived
        self.reading = JointReading(now, q, qdot, stamp)

    def missing(self, within: str) -> StaleData | None:
        """:class:`StaleData` while no state was accepted yet (``within``: how long was waited)."""
        with self.lock:
            self._take()
            if self.reading is None:
                return StaleData(f"no usable {self.topic} {within}{self.refused.note()}")
        return None

    def age(self) -> float:
        """Seconds since the newest accepted state arrived (under the lock)."""
        self._take()
        return time.monotonic() - self.reading.arrived

    def stale(self) -> StaleData | None:
        """The error if the newest state is older than ``stale_after`` (under the lock)."""
        age = self.age()
        if age <= self.stale_after:
            return None
        return StaleData(
            f"{self.topic} are {age:.2f} s old (limit {self.stale_after} s){self.refused.note()}"
        )

    def positions(self) -> np.ndarray:
        """The newest positions (full length); :class:`StaleData` if they are stale."""
        with self.lock:
            error, q = self.stale(), self.reading.q
        if error is not None:
            raise error
        return q.copy()
