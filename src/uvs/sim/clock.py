"""A deterministic simulation clock: sleeping advances the simulation in fixed periods."""

from __future__ import annotations

from collections.abc import Callable

from uvs.errors import positive


class SimClock:
    """Simulation time. ``sleep`` steps every subscribed system once per period."""

    def __init__(self, period: float = 0.002):
        self.period = positive("period", period)
        self._ticks = 0
        self._systems: list[Callable[[float], None]] = []

    def subscribe(self, step: Callable[[float], None]) -> None:
        """Call ``step(period)`` on every tick."""
        self._systems.append(step)

    def now(self) -> float:
        return self._ticks * self.period

    def tick(self) -> None:
        for step in self._systems:
            step(self.period)
        self._ticks += 1

    def sleep(self, seconds: float) -> None:
        for _ in range(max(0, round(seconds / self.period))):
            self.tick()
