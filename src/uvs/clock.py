"""The clocks: wall time (real robots, ROS clients), simulation time (deterministic, as fast as
the machine goes), simulation time paced to the wall clock (the GUI, ROS simulation) and another
process's simulated time followed by a client (:class:`FollowedClock`)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from uvs.errors import positive


class WallClock:
    """``now`` in seconds of a monotonic clock; ``sleep`` really waits."""

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)


# The order of a simulation tick, whoever subscribes first: the world moves, then the sensors
# see it, then the observers record it.
PHYSICS, SENSING, OBSERVING = 0, 1, 2


class SimClock:
    """Simulation time. ``sleep`` steps every subscribed system once per period, stage by stage
    (:data:`PHYSICS`, :data:`SENSING`, :data:`OBSERVING`), in subscription order within a stage."""

    def __init__(self, period: float = 0.002) -> None:
        self.period = positive("period", period)
        self._ticks = 0
        self._systems: list[tuple[int, Callable[[float], None]]] = []

    def subscribe(self, step: Callable[[float], None], stage: int = PHYSICS) -> None:
        """Call ``step(period)`` on every tick, in ``stage``."""
        self._systems.append((stage, step))
        self._systems.sort(key=lambda entry: entry[0])  # stable: subscription order kept

    def now(self) -> float:
        return self._ticks * self.period

    def tick(self) -> None:
        for _, step in self._systems:
            step(self.period)
        self._ticks += 1

    def sleep(self, seconds: float) -> None:
        for _ in range(max(0, round(seconds / self.period))):
            self.tick()


class RealtimeClock(SimClock):
    """A :class:`SimClock` whose ticks wait for the wall clock: ``speed`` sim seconds per second.

    Simulation stays deterministic (same ticks, same results); only the pacing differs.
    """

    def __init__(self, period: float = 0.002, speed: float = 1.0) -> None:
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


# s of wall time a followed clock may stand still: a simulation waits for its camera's frames,
# which a loaded machine renders in well under this; a dead one is caught sooner by ``alive``
CLOCK_STALL = 10.0


class FollowedClock:
    """Another process's simulated time (ROS time on ``/clock``) as a run's clock: ``sleep``
    waits until ``now()`` has advanced by the seconds asked, checking the source all along.

    Two watchdogs, because a simulation's clock legitimately stands still (while it waits for a
    camera frame to render, for as long as a loaded machine needs): ``alive()`` raises the
    moment the simulation is dead (e.g. its joint states, published on every loop pass even
    while it waits, stopped: within their own staleness bound), and a clock that stood still
    for ``stalled`` wall seconds, a bound no render reaches, raises ``error(reason)`` (a
    simulation that hangs while still publishing). The stand-still is measured across calls.
    """

    def __init__(
        self,
        now: Callable[[], float],
        stalled: float,
        error: Callable[[str], Exception],
        alive: Callable[[], object] = lambda: None,
        poll: float = 0.005,
    ) -> None:
        self.now, self.stalled, self.alive = now, positive("stalled", stalled), alive
        self._error, self._poll = error, poll
        self._last, self._since = -math.inf, time.monotonic()

    def check(self) -> float:
        """The followed time, after both watchdogs (raises if the source is dead or hangs)."""
        self.alive()
        now, wall = self.now(), time.monotonic()
        if now != self._last:
            self._last, self._since = now, wall
        elif wall - self._since > self.stalled:
            raise self._error(
                f"the simulated clock stopped at {now:.3f} s for over {self.stalled:g} s "
                "(the simulation hangs)"
            )
        return now

    def sleep(self, seconds: float) -> None:
        end = self.check() + seconds
        while self.check() < end:
            time.sleep(self._poll)
