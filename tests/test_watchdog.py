"""The feature watchdog at a servo's goal: the tiny steps a tracker does not resolve are not a
frozen camera; features that stay put while the commands keep asking for the same change are."""

from __future__ import annotations

import numpy as np
import pytest

from uvs.control.records import Outcome
from uvs.control.servo import Servo, ServoConfig
from uvs.safety import SafetyConfig, SafetyFault
from uvs.sim.geometric import GeometricWorld
from uvs.sim.scenes import scene

STEP = 0.3  # s between two measures (a velocity step)
RESOLUTION = 0.25  # px: the tracker's


class Resolving:
    """A tracker of resolution ``RESOLUTION``: its state stays where it was until the true point
    moved more than that from it (a registration tracker that stops iterating below a fraction
    of a pixel returns the same state). The true features are set by the test."""

    def __init__(self, y: np.ndarray):
        self.true, self.shown, self.size = y.copy(), y.copy(), y.size

    def measure(self) -> np.ndarray:
        if np.max(np.abs(self.true - self.shown)) > RESOLUTION:
            self.shown = self.true.copy()
        return self.shown.copy()


def _watched(y: np.ndarray):
    """The servo's own watched source around a :class:`Resolving` tracker at ``y``, and the
    world's clock."""
    world = GeometricWorld.build(scene("3dof"), cameras=1, pixel_noise=0.0)
    source = Resolving(y)
    return source, Servo(world.arm, source, world.layout).source, world.clock


def test_a_servo_converging_in_steps_the_tracker_does_not_resolve_is_not_frozen() -> None:
    """The true point halves its 1.2 px error every step (each step's predicted change is the
    true change, J exact) and then dithers by 0.1 px around the goal: most steps go unseen for
    longer than ``frozen_after``, and nothing faults."""
    goal = np.array([320.0, 240.0])
    source, watched, clock = _watched(goal + [1.2, 0.0])
    changes, unseen, since = [], 0.0, clock.now()
    last = watched.measure()
    for k in range(40):
        error = goal - source.true
        change = error / 2 if k < 12 else np.array([0.1 * (-1) ** k, 0.0])
        source.true += change
        watched.expect(change)
        changes.append(float(np.max(np.abs(change))))
        clock.sleep(STEP)
        y = watched.measure()
        if not np.array_equal(y, last):
            last, since = y, clock.now()
        unseen = max(unseen, clock.now() - since)
    # the case a sum of the steps' sizes over 0.05 px took for a frozen camera
    assert unseen > 2 * SafetyConfig().frozen_after and sum(changes) > 1.0


def test_features_that_stay_put_while_the_servo_asks_for_the_same_change_are_frozen() -> None:
    """A frozen camera 1.5 px from the goal: the servo asks for 1.5 px every step (its error does
    not change); the fault comes once ``frozen_after`` passed and the asked changes add up to
    over 3 px, within a few steps."""
    goal = np.array([320.0, 240.0])
    _source, watched, clock = _watched(goal + [1.5, 0.0])
    watched.measure()
    steps = 0
    with pytest.raises(SafetyFault, match="features frozen") as fault:
        while steps < 20:
            watched.expect(np.array([-1.5, 0.0]))  # the source never shows it
            clock.sleep(STEP)
            steps += 1
            watched.measure()
    # the first step past frozen_after (the window opened at the first measure) and 3 px
    expected = max(int(SafetyConfig().frozen_after / STEP) + 1, int(3.0 / 1.5) + 1)
    assert steps == expected, str(fault.value)
    assert "predicted 6.0 px" in str(fault.value)


def test_a_servo_on_a_coarse_tracker_reaches_its_goal() -> None:
    """The geometric world's 3-axis arm through a tracker of 0.25 px resolution, velocity mode:
    it reaches (its true error under 1 px, from the world's own features), no frozen fault."""
    world = GeometricWorld.build(scene("3dof"), cameras=1, pixel_noise=0.0)
    goal = world.sample_target(np.random.default_rng(4))[1]

    class Coarse(Resolving):
        def measure(self) -> np.ndarray:
            self.true = world.sensor.measure()
            return super().measure()

    source = Coarse(world.sensor.measure())
    result = Servo(world.arm, source, world.layout, ServoConfig(mode="velocity")).run(goal)
    assert result.outcome is Outcome.REACHED, result.reason
    assert world.layout.image_error(goal - world.sensor.measure()) < 1.0 + RESOLUTION
