"""Joint positions sampled on the simulation (or wall) clock, for the joint plots."""

from __future__ import annotations

import numpy as np

from uvs.protocols import Arm


class JointTrace:
    """Samples ``arm.joint_positions()`` every ``period`` seconds of the arm's clock (subscribe
    it to a SimClock, or call it from a loop); it only reads."""

    def __init__(self, arm: Arm, period: float = 0.02) -> None:
        self.arm, self.period = arm, period
        self.times: list[float] = []
        self.positions: list[np.ndarray] = []

    def __call__(self, _dt: float = 0.0) -> None:
        now = self.arm.clock.now()
        if not self.times or now - self.times[-1] >= self.period - 1e-9:
            self.times.append(now)
            self.positions.append(self.arm.joint_positions())

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.times), np.array(self.positions)
