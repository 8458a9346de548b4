"""The safety layer: every reading and command checked, velocity commands expire on the arm side,
blocking calls are bounded, and every fault inside a run ends it with a reason, the arm stopped."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from uvs.clock import WallClock
from uvs.control.records import Outcome, StepLog
from uvs.control.servo import Servo, ServoConfig
from uvs.protocols import JointLimits
from uvs.safety import SafeArm, SafetyConfig, SafetyFault
from uvs.sim.geometric import GeometricWorld
from uvs.sim.scenes import scene


def _world(seed: int = 3) -> GeometricWorld:
    return GeometricWorld.build(scene("3dof"), cameras=2, rng=np.random.default_rng(seed))


class Glitching:
    """A driver whose joint reading is off by ``offset`` from reading number ``at`` on."""

    def __init__(self, driver, at: int, offset: np.ndarray):
        self.driver, self.at, self.offset, self.reads = driver, at, offset, 0
        self.moves: list[np.ndarray] = []

    def __getattr__(self, name):
        return getattr(self.driver, name)

    def joint_positions(self) -> np.ndarray:
        self.reads += 1
        q = self.driver.joint_positions()
        return q + self.offset if self.reads >= self.at else q

    def move_to(self, q, blocking=True):
        self.moves.append(np.array(q))
        self.driver.move_to(q, blocking)


def test_a_jumping_reading_never_becomes_a_position_target():
    world = _world()
    glitch = Glitching(world.arm, at=30, offset=np.array([0.0, 0.7, 0.0]))
    goal = world.sample_target(np.random.default_rng(1))[1]
    start = world.arm.joint_positions()
    result = Servo(glitch, world.sensor, world.layout, ServoConfig(mode="position")).run(goal)
    assert result.outcome is Outcome.FAULT and "jumped" in result.reason
    # every target sent was within the step limit of where the arm truly was
    steps = np.linalg.norm(np.diff(np.vstack([start, *glitch.moves]), axis=0), axis=1)
    assert steps.max() <= SafetyConfig().max_step + 1e-9
    assert world.arm.violations == 0


def test_readings_that_cannot_be_true_are_refused():
    world = _world()
    arm = SafeArm(Glitching(world.arm, at=1, offset=np.array([np.nan, 0.0, 0.0])))
    with pytest.raises(SafetyFault, match="finite"):
        arm.joint_positions()
    arm = SafeArm(Glitching(world.arm, at=1, offset=np.array([0.0, 0.0, 10.0])))
    with pytest.raises(SafetyFault, match="outside its limits"):
        arm.joint_positions()


def test_commands_outside_the_limits_never_reach_the_driver():
    world = _world()
    driver = Glitching(world.arm, at=10**9, offset=np.zeros(3))
    arm = SafeArm(driver, SafetyConfig(max_step=0.3))
    q = arm.joint_positions()
    bad_moves = [
        q + np.array([0.0, 0.31, 0.0]),  # beyond the step limit of the measured position
        np.array([q[0], q[1], world.arm.limits.upper[2] + 0.01]),  # outside the joint limits
        q + np.array([np.inf, 0.0, 0.0]),
        q[:2],
    ]
    for target in bad_moves:
        with pytest.raises(SafetyFault, match="refused"):
            arm.move_to(target)
    too_fast = world.arm.limits.velocity * np.array([0.0, 1.01, 0.0])
    for qdot, duration in ((too_fast, 0.3), (np.zeros(3), np.nan), (np.zeros(3), -1.0)):
        with pytest.raises(SafetyFault, match="refused"):
            arm.command_velocity(qdot, duration)
    assert driver.moves == [] and arm.refused == len(bad_moves) + 3 == arm.checked
    np.testing.assert_array_equal(world.arm.joint_velocities(), 0.0)


def test_a_velocity_command_expires_when_the_servo_stalls():
    world = _world()
    arm = SafeArm(world.arm, SafetyConfig(command_grace=0.05))
    q0 = arm.joint_positions()
    qdot = np.array([0.0, 0.2, 0.0])
    arm.command_velocity(qdot, 0.3)
    world.clock.sleep(3.0)  # the servo thread stalls for 10 T; the clock runs on
    travel = world.arm.joint_positions() - q0
    assert np.abs(travel[1]) <= 0.2 * 0.35 + 1e-3  # no farther than T + grace allows
    np.testing.assert_array_equal(world.arm.joint_velocities(), 0.0)
    kinds = [c.kind for c in arm.commands]
    assert kinds == ["velocity", "expired"]
    assert arm.commands[1].time == pytest.approx(0.35, abs=2 * world.clock.period)


class WallDriver:
    """A driver on wall time that records its calls; ``hang`` makes ``move_to`` block."""

    def __init__(self, hang: bool = False):
        self.dof, self.active_joints, self.joint_names = 2, (0, 1), ("J1", "J2")
        self.limits = JointLimits(np.full(2, -1.0), np.full(2, 1.0), np.full(2, 1.0))
        self.clock = WallClock()
        self.hang, self.release = hang, threading.Event()
        self.calls: list[tuple[float, str]] = []
        self.q = np.zeros(2)

    def joint_positions(self) -> np.ndarray:
        return self.q.copy()

    def move_to(self, q, blocking=True):
        self.calls.append((time.monotonic(), "move"))
        if self.hang:
            self.release.wait(30.0)
        self.q = np.array(q)

    def command_velocity(self, qdot):
        self.calls.append((time.monotonic(), "velocity"))

    def stop(self):
        self.calls.append((time.monotonic(), "stop"))


def _until(predicate, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def test_a_hung_driver_call_ends_within_the_timeout_with_the_arm_stopped():
    driver = WallDriver(hang=True)
    arm = SafeArm(driver, SafetyConfig(move_timeout=0.2))
    try:
        start = time.monotonic()
        with pytest.raises(SafetyFault, match="did not return within 0.2 s"):
            arm.move_to(np.array([0.1, 0.0]))
        assert time.monotonic() - start >= 0.2
        assert [kind for _, kind in driver.calls] == ["move", "stop"]
    finally:
        driver.release.set()


def test_on_wall_time_a_timer_stops_the_arm_when_the_command_expires():
    driver = WallDriver()
    arm = SafeArm(driver, SafetyConfig(command_grace=0.02))
    arm.command_velocity(np.array([0.1, 0.0]), 0.1)
    assert _until(lambda: len(driver.calls) == 2)
    (sent, first), (stopped, second) = driver.calls
    assert (first, second) == ("velocity", "stop")
    assert stopped - sent >= 0.12 - 1e-3  # never before T + grace
    # a newer command cancels the older one's expiry
    arm.command_velocity(np.array([0.1, 0.0]), 0.1)
    arm.command_velocity(np.array([0.2, 0.0]), 5.0)
    time.sleep(0.3)
    assert [kind for _, kind in driver.calls[2:]] == ["velocity", "velocity"]
    arm.stop()


class Frozen:
    """The world's features, frozen from measure number ``at`` on."""

    def __init__(self, source, at: int):
        self.source, self.at, self.count, self.last = source, at, 0, None
        self.size = source.size

    def measure(self) -> np.ndarray:
        self.count += 1
        if self.count < self.at or self.last is None:
            self.last = self.source.measure()
        return self.last.copy()


@pytest.mark.parametrize("mode", ["velocity", "position"])
def test_frozen_features_end_the_run_before_the_arm_wanders_off(mode):
    world = _world()
    goal = world.sample_target(np.random.default_rng(2))[1]
    log = StepLog()
    source = Frozen(world.sensor, at=10)
    result = Servo(world.arm, source, world.layout, ServoConfig(mode=mode), [log]).run(goal)
    assert result.outcome is Outcome.FAULT and "frozen" in result.reason
    assert len(log.records) < 20
    np.testing.assert_array_equal(world.arm.joint_velocities(), 0.0)


class Converging:
    """Image features at rest at ``y`` and its depth closing in by ``step`` m a reading: a servo
    near its goal whose image error is already gone."""

    def __init__(self, y: np.ndarray, step: float):
        self.y, self.step, self.size = y.copy(), step, y.size

    def measure(self) -> np.ndarray:
        self.y[2] -= self.step
        return self.y.copy()


@pytest.mark.parametrize("step,frozen", [(0.001, False), (0.0, True)])
def test_a_depth_still_converging_is_not_frozen(step, frozen):
    """The watchdog weighs a depth (m) as the solve does (``depth_weight`` px per metre): 1 mm a
    step is 0.5 px, not under the 0.05 px of a frozen tracker; a depth at rest is frozen."""
    world = GeometricWorld.build(scene("3dof"), cameras=1, depth=True, pixel_noise=0.0)
    source = Servo(world.arm, Converging(world.sensor.measure(), step), world.layout).source
    expected = np.array([0.02, 0.02, -0.002])  # the commands' prediction: 0.02 px, 2 mm a step

    def readings() -> None:
        for _ in range(int(3 * SafetyConfig().frozen_after / 0.3)):  # 0.3 s steps
            source.measure()
            source.expect(expected)
            world.clock.sleep(0.3)

    if frozen:
        with pytest.raises(SafetyFault, match="features frozen"):
            readings()
    else:
        readings()


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_features_end_the_run_with_a_reason(bad):
    world = _world()
    goal = world.sample_target(np.random.default_rng(2))[1]

    class Poisoned:
        size, count = world.sensor.size, 0

        def measure(self):
            self.count += 1
            y = world.sensor.measure()
            return y + bad if self.count > 12 else y

    result = Servo(world.arm, Poisoned(), world.layout).run(goal)
    assert result.outcome is Outcome.FAULT and "finite" in result.reason
    np.testing.assert_array_equal(world.arm.joint_velocities(), 0.0)


def test_an_unexpected_error_inside_the_loop_is_an_outcome_not_a_traceback():
    world = _world()
    goal = world.sample_target(np.random.default_rng(2))[1]

    class Broken:
        size, count = world.sensor.size, 0

        def measure(self):
            self.count += 1
            if self.count > 10:
                raise ZeroDivisionError("tracker bug")
            return world.sensor.measure()

    result = Servo(world.arm, Broken(), world.layout).run(goal)
    assert result.outcome is Outcome.FAULT
    assert result.reason.endswith("unexpected ZeroDivisionError: tracker bug")


def test_the_servo_cannot_be_handed_an_unsupervised_arm():
    world = _world()
    servo = Servo(world.arm, world.sensor, world.layout)
    assert isinstance(servo.arm, SafeArm) and servo.arm.driver is world.arm
    supervised = SafeArm(world.arm)
    assert Servo(supervised, world.sensor, world.layout).arm is supervised
    with pytest.raises(TypeError):
        SafeArm(supervised)


def test_frozen_joint_readings_are_a_fault_once_the_commands_moved_the_arm():
    world = _world()
    frozen = world.arm.joint_positions()
    driver = Glitching(world.arm, at=1, offset=np.zeros(3))
    driver.joint_positions = lambda: frozen.copy()  # the encoder stream froze
    arm = SafeArm(driver)
    arm.joint_positions()
    arm.command_velocity(np.array([0.0, 0.2, 0.0]), 0.03)  # 0.006 rad: may not show yet
    world.clock.sleep(0.03)
    arm.joint_positions()
    arm.command_velocity(np.array([0.0, 0.2, 0.0]), 0.3)  # 0.066 rad commanded in all
    world.clock.sleep(0.3)
    with pytest.raises(SafetyFault, match="frozen"):
        arm.joint_positions()


def test_a_late_reading_after_a_move_is_refused():
    world = _world()
    start = world.arm.joint_positions()
    driver = Glitching(world.arm, at=10**9, offset=np.zeros(3))
    arm = SafeArm(driver)
    arm.move_to(start + np.array([0.0, 0.2, 0.0]))
    driver.joint_positions = lambda: start.copy()  # the reading from before the move
    with pytest.raises(SafetyFault, match="jumped"):
        arm.joint_positions()
