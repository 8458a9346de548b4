"""The loop's watchdog on its feature input: finite values of the right size, and no frozen
content (the same vector again and again while the commands should move it)."""

from __future__ import annotations

import numpy as np

from uvs.protocols import FeatureSource
from uvs.safety.arm import SafeArm, SafetyFault

# Features that moved less than this (px, or px-equivalents: see ``WatchedSource``'s ``weights``)
# since they last changed count as unchanged: a tracker run again on the same image converges to
# nearly, not exactly, the same place.
FROZEN_CHANGE = 0.05
# Unchanged features are frozen once the commands since should have moved them this far (px, the
# sum of their predicted changes): well above what a tracker resolves (a registration tracker
# that stops iterating below a fraction of a pixel gives back the same state for a smaller
# motion) and the servo's 1 px of success, so the tiny steps of a servo at its goal, which
# the tracker may not see, are not taken for a frozen camera; a frozen source is still caught
# within a few steps, as the servo keeps asking for the same change.
FROZEN_MOTION = 3.0
# A joint commanded this far (rad) moves the features, unless it is degenerate.
JOINT_TRAVEL = 0.05


class WatchedSource:
    """A :class:`~uvs.protocols.FeatureSource` whose every measure is checked.

    ``measure`` raises :class:`SafetyFault` for a vector that is not ``size`` finite numbers,
    and once the features stayed within :data:`FROZEN_CHANGE` of where they last changed (a
    frozen camera or tracker) for longer than ``frozen_after`` s of the arm's clock while the
    commands since should have moved them: the changes reported through :meth:`expect` add up to
    more than :data:`FROZEN_MOTION` in some component (a sum, so steps that go back and forth
    around the goal cancel), or ``arm`` moved more than one joint :data:`JOINT_TRAVEL` (the
    exploratory motions, before there is a Jacobian; one joint alone may not move them).
    Changes are compared in px: component i's change counts ``weights[i]`` px per unit (the
    servo's row weights: a depth in metres counts ``depth_weight`` px per metre, so a depth
    still converging by a millimetre a step is not frozen); all 1 without ``weights``.
    """

    def __init__(
        self, source: FeatureSource, arm: SafeArm, weights: np.ndarray | None = None
    ) -> None:
        self.source, self.arm = source, arm
        self.clock, self.config = arm.clock, arm.config
        self.size = source.size
        self.weights = np.ones(self.size) if weights is None else np.asarray(weights, float)
        if self.weights.shape != (self.size,) or not np.all(self.weights > 0):
            raise ValueError(f"weights must be {self.size} positive numbers")
        self._last: np.ndarray | None = None
        self._since = self._previous = self.clock.now()
        self._predicted = np.zeros(self.size)  # weighted, since they last changed
        self._travel = arm.travel.copy()  # the arm's commanded travel when they last changed

    def measure(self) -> np.ndarray:
        y = np.asarray(self.source.measure(), dtype=float)
        if y.shape != (self.size,) or not np.all(np.isfinite(y)):
            raise SafetyFault(f"features {y.tolist()} are not {self.size} finite numbers")
        now = self.clock.now()
        if self._last is None or np.max(self.weights * np.abs(y - self._last)) > FROZEN_CHANGE:
            # they may have frozen any time after the measure before: count from that one
            self._last, self._since = y, self._previous
            self._predicted = np.zeros(self.size)
            self._travel = self.arm.travel.copy()
        elif now - self._since > self.config.frozen_after and self._should_have_moved():
            moved = self.arm.travel - self._travel
            raise SafetyFault(
                f"features frozen: unchanged for {now - self._since:.2f} s while the commands "
                f"should have moved them (predicted {self._motion():.1f} px; joints moved "
                f"{np.array2string(moved, precision=2)} rad)"
            )
        self._previous = now
        return y

    def _should_have_moved(self) -> bool:
        joints = np.count_nonzero(self.arm.travel - self._travel > JOINT_TRAVEL)
        return self._motion() > FROZEN_MOTION or joints > 1

    def _motion(self) -> float:
        """The most px one component should have moved since they last changed."""
        return float(np.max(np.abs(self._predicted), initial=0.0))

    def expect(self, change: np.ndarray) -> None:
        """Report the feature change a command should cause (``J dq``)."""
        self._predicted += self.weights * np.asarray(change, float)
