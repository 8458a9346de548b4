"""A velocity command expires, and a blocking move times out, on the arm's own clock: a followed
simulation's time (ROS time on /clock), which may run far slower than the wall clock, not the
wall clock's; a followed clock that fails stops the arm at once."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from test_safety import _until

from uvs.clock import FollowedClock
from uvs.errors import StaleData
from uvs.protocols import JointLimits
from uvs.safety import SafeArm, SafetyConfig, SafetyFault


class Followed:
    """A driver on a followed clock whose time the test sets; its calls with that time."""

    def __init__(self) -> None:
        self.dof, self.active_joints, self.joint_names = 2, (0, 1), ("J1", "J2")
        self.limits = JointLimits(np.full(2, -1.0), np.full(2, 1.0), np.full(2, 1.0))
        self.time, self.dead = 0.0, threading.Event()
        self.clock = FollowedClock(lambda: self.time, 60.0, StaleData, alive=self._alive)
        self.calls: list[tuple[float, str]] = []
        self.arrives, self.q = 0.0, np.zeros(2)

    def _alive(self) -> None:
        if self.dead.is_set():
            raise StaleData("the simulation died")

    def joint_positions(self) -> np.ndarray:
        return self.q.copy()

    def move_to(self, q, blocking=True) -> None:
        """Blocks until the followed time passes :attr:`arrives` (a move that takes its time)."""
        self.calls.append((self.time, "move"))
        while self.time < self.arrives:
            time.sleep(0.005)
        self.q = np.array(q, float)

    def command_velocity(self, qdot) -> None:
        self.calls.append((self.time, "velocity"))

    def stop(self) -> None:
        self.calls.append((self.time, "stop"))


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


def test_a_blocking_move_times_out_on_the_followed_clock() -> None:
    """move_timeout 1 s, the followed clock at 0.3 x the wall clock's pace: a move that takes
    0.8 s of it (2.7 s of wall time) returns; one that has not arrived once it passed 1 s is a
    fault, the arm stopped then."""
    driver = Followed()
    arm = SafeArm(driver, SafetyConfig(move_timeout=1.0))
    start = time.monotonic()

    def advance() -> None:
        while driver.time < 10.0 and not driver.dead.is_set():
            driver.time = 0.3 * (time.monotonic() - start)
            time.sleep(0.005)

    threading.Thread(target=advance, daemon=True).start()
    try:
        driver.arrives = 0.8
        arm.move_to(np.array([0.1, 0.0]))
        assert driver.time >= 0.8 and [kind for _, kind in driver.calls] == ["move"]
        driver.arrives = 100.0  # never
        with pytest.raises(SafetyFault, match="did not return within 1.0 s"):
            arm.move_to(np.array([0.1, 0.1]))
        (began, _), (stopped, kind) = driver.calls[1:]
        assert kind == "stop" and stopped - began >= 1.0
    finally:
        driver.dead.set()
        driver.arrives = 0.0
