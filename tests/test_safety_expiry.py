"""A velocity command expires on the arm's own clock: a followed simulation's time (ROS time on
/clock), which may run far slower than the wall clock, not the wall clock's; a followed clock
that fails stops the arm at once."""

from __future__ import annotations

import threading
import time

import numpy as np

from uvs.clock import FollowedClock
from uvs.errors import StaleData
from uvs.protocols import JointLimits
from uvs.safety import SafeArm, SafetyConfig


class Followed:
    """A driver on a followed clock whose time the test sets; its calls with that time."""

    def __init__(self) -> None:
        self.dof, self.active_joints, self.joint_names = 2, (0, 1), ("J1", "J2")
        self.limits = JointLimits(np.full(2, -1.0), np.full(2, 1.0), np.full(2, 1.0))
        self.time, self.dead = 0.0, threading.Event()
        self.clock = FollowedClock(lambda: self.time, 60.0, StaleData, alive=self._alive)
        self.calls: list[tuple[float, str]] = []

    def _alive(self) -> None:
        if self.dead.is_set():
            raise StaleData("the simulation died")

    def joint_positions(self) -> np.ndarray:
        return np.zeros(2)

    def command_velocity(self, qdot) -> None:
        self.calls.append((self.time, "velocity"))

    def stop(self) -> None:
        self.calls.append((self.time, "stop"))


def _until(predicate, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def test_a_velocity_expires_on_the_followed_clock_not_the_wall_clock() -> None:
    """T = 0.2 s, grace 0.05 s: with the followed clock at 0.2 s no stop comes, however long
    the wall clock runs (0.4 s); once it passes 0.25 s the supervisor stops the arm."""
    driver = Followed()
    arm = SafeArm(driver, SafetyConfig(command_grace=0.05))
    arm.command_velocity(np.array([0.1, 0.0]), 0.2)
    driver.time = 0.2
    time.sleep(0.4)
    assert driver.calls == [(0.0, "velocity")]
    driver.time = 0.3
    assert _until(lambda: len(driver.calls) == 2)
    assert driver.calls[1] == (0.3, "stop")


def test_a_followed_clock_that_fails_stops_the_arm_at_once() -> None:
    driver = Followed()
    arm = SafeArm(driver)
    arm.command_velocity(np.array([0.1, 0.0]), 5.0)
    driver.dead.set()
    assert _until(lambda: len(driver.calls) == 2)
    assert driver.calls[1] == (0.0, "stop")
