"""A simulation clock paced to wall time (for the GUI and ROS); ``SimClock`` is the fast mode."""

from __future__ import annotations

import time

from uvs.errors import positive
from uvs.sim.clock import SimClock


class RealtimeClock(SimClock):
    """A :class:`SimClock` whose ticks wait for the wall clock: ``speed`` sim seconds per second.

    Simulation stays deterministic (same ticks, same results); only the pacing differs.
    """

    def __init__(self, period: float = 0.002, speed: float = 1.0):
        super().__init__(period)
        self.speed = positive("speed", speed)
        self._wall_start: float | None = None

    def tick(self) -> None:
        if self._wall_start is None:
            self._wall_start = time.perf_counter() - self.now() / self.speed
        super().tick()
        ahead = self._wall_start + self.now() / self.speed - time.perf_counter()
        if ahead > 0:
            time.sleep(ahead)
