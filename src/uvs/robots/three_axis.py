"""The seed's 3-axis arm: a WAM moving joints 1, 2 and 4 only (joint 3 locked at 0).

Joints 2 and 4 swing the arm in a vertical plane, joint 1 turns that plane, so the tool point
reaches a spherical workspace. Forward and inverse kinematics are closed-form here; the tests
check them against the DH chain and its numerical IK.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvs.errors import finite_vector
from uvs.robots.description import ActiveSubset, RobotDescription
from uvs.robots.wam import wam4

UPPER_ARM = 0.55  # d3: shoulder to elbow along the arm (m)
ELBOW_OFFSET = 0.045  # |a3| = |a4| (m)


@dataclass(frozen=True)
class ThreeAxisIK:
    """All closed-form solutions inside the limits, nearest to the reference first."""

    solutions: tuple[np.ndarray, ...]
    message: str

    @property
    def success(self) -> bool:
        return bool(self.solutions)

    @property
    def q(self) -> np.ndarray | None:
        return self.solutions[0] if self.solutions else None


class ThreeAxisArm:
    """WAM joints (1, 2, 4) with a tool point ``forearm`` metres beyond the elbow."""

    def __init__(self, robot: RobotDescription | None = None) -> None:
        self.robot = robot or wam4()
        self.subset = ActiveSubset(self.robot, (0, 1, 3), locked=np.zeros(self.robot.dof))
        self.forearm = self.robot.tool_offset or float(sum(link.d for link in self.robot.links[4:]))
        self._l1 = np.hypot(UPPER_ARM, ELBOW_OFFSET)
        self._b1 = np.arctan2(ELBOW_OFFSET, UPPER_ARM)
        self._l2 = np.hypot(self.forearm, ELBOW_OFFSET)
        self._b2 = np.arctan2(ELBOW_OFFSET, self.forearm)

    @property
    def lower(self) -> np.ndarray:
        return self.subset.lower

    @property
    def upper(self) -> np.ndarray:
        return self.subset.upper

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Tool position for q = (q1, q2, q4), closed form.

        In the arm's plane (h horizontal, z up, angles from the vertical) the tool sits at
        l1 * u(q2 + b1) + l2 * u(q2 + q4 - b2) with u(t) = (sin t, cos t).
        """
        q1, q2, q4 = finite_vector("q", q, 3)
        t1, t2 = q2 + self._b1, q2 + q4 - self._b2
        h = self._l1 * np.sin(t1) + self._l2 * np.sin(t2)
        z = self._l1 * np.cos(t1) + self._l2 * np.cos(t2)
        return np.array([h * np.cos(q1), h * np.sin(q1), z])

    def ik(self, position: np.ndarray, reference: np.ndarray | None = None) -> ThreeAxisIK:
        """Every (q1, q2, q4) placing the tool at ``position``, within limits, nearest first."""
        x, y, z = finite_vector("position", position, 3)
        ref = np.zeros(3) if reference is None else finite_vector("reference", reference, 3)
        reach = np.hypot(np.hypot(x, y), z)
        cos_g = (reach**2 - self._l1**2 - self._l2**2) / (2 * self._l1 * self._l2)
        if abs(cos_g) > 1:
            return ThreeAxisIK(
                (),
                f"target {reach:.3f} m from the shoulder is outside the reach "
                f"[{abs(self._l1 - self._l2):.3f}, {self._l1 + self._l2:.3f}] m",
            )
        candidates = []
        base = np.arctan2(y, x)
        for q1, h in ((base, np.hypot(x, y)), (base - np.pi, -np.hypot(x, y))):
            for gamma in (np.arccos(cos_g), -np.arccos(cos_g)):
                t1 = np.arctan2(h, z) - np.arctan2(
                    self._l2 * np.sin(gamma), self._l1 + self._l2 * np.cos(gamma)
                )
                q = np.array([q1, t1 - self._b1, gamma + self._b1 + self._b2])
                q = (q + np.pi) % (2 * np.pi) - np.pi
                if np.all(q >= self.lower) and np.all(q <= self.upper):
                    candidates.append(q)
        candidates.sort(key=lambda q: float(np.linalg.norm(q - ref)))
        if not candidates:
            return ThreeAxisIK((), "no solution inside the joint limits")
        return ThreeAxisIK(tuple(candidates), f"{len(candidates)} solution(s)")
