"""Simulated time across processes: the wall-clock pace of a simulation served to others (the
simulated ROS nodes), and a client's clock that follows one.

:class:`Pacer` keeps a loop at most at real-time pace (it sleeps while the simulation is ahead of
the wall clock, and forgets a backlog instead of racing to catch it up) and measures the real-time
factor: simulated seconds per wall second over a sliding window, handed to ``report`` every
``report_every`` wall seconds and logged every ``log_every``. The client's side is
:class:`uvs.clock.FollowedClock`.
"""

from __future__ import annotations

import logging
import math
import time
from collections import deque
from collections.abc import Callable

from uvs.errors import positive

log = logging.getLogger(__name__)

BEHIND = 0.1  # s: a loop this far behind the wall clock drops the backlog instead of racing
REAL_TIME_BACKLOG = 1.0  # s: the backlog a real-time loop still catches up (after a render)
SAMPLE = 0.05  # s of wall time between real-time factor samples


class Pacer:
    """Paces a loop that steps simulated time by ``period`` to the wall clock; a backlog over
    ``forget`` s is dropped (the simulation then runs behind the wall clock)."""

    def __init__(
        self,
        period: float,
        report: Callable[[float], None] = lambda _factor: None,
        *,
        window: float = 5.0,
        report_every: float = 1.0,
        log_every: float = 5.0,
        name: str = "simulation",
        forget: float = BEHIND,
    ) -> None:
        self.period = positive("period", period)
        self.window = positive("window", window)
        self.report, self.report_every, self.log_every = report, report_every, log_every
        self.name, self.forget = name, forget
        self._origin: tuple[float, float] | None = None  # (wall, simulated) of one instant
        self._samples: deque[tuple[float, float]] = deque()
        self._last_sim = -math.inf
        self._reported = self._logged = -math.inf

    def behind(self, sim_now: float) -> float:
        """Wall seconds the simulation at ``sim_now`` is behind real-time pace (< 0: ahead)."""
        if self._origin is None:
            return 0.0
        wall, sim = self._origin
        return time.perf_counter() - (wall + sim_now - sim)

    def wait(self, sim_now: float) -> None:
        """After a loop pass that reached ``sim_now``: sleep while ahead of the wall clock (one
        ``period`` when the simulation did not advance: it is waiting for something)."""
        wall = time.perf_counter()
        if self._origin is None:
            self._origin = (wall, sim_now)
            self._reported = self._logged = wall
        self._sample(wall, sim_now)
        if sim_now <= self._last_sim:
            time.sleep(self.period)
            return
        self._last_sim = sim_now
        late = self.behind(sim_now)
        if late < 0:
            time.sleep(-late)
        elif late > self.forget:
            self._origin = (wall, sim_now)

    def factor(self) -> float:
        """Simulated seconds per wall second over the window (NaN before two samples)."""
        if len(self._samples) < 2:
            return math.nan
        (w0, s0), (w1, s1) = self._samples[0], self._samples[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else math.nan

    def _sample(self, wall: float, sim_now: float) -> None:
        if self._samples and wall - self._samples[-1][0] < SAMPLE:
            return
        self._samples.append((wall, sim_now))
        while wall - self._samples[0][0] > self.window:
            self._samples.popleft()
        if wall - self._reported >= self.report_every and len(self._samples) >= 2:
            self._reported = wall
            self.report(self.factor())
        if wall - self._logged >= self.log_every and len(self._samples) >= 2:
            self._logged = wall
            log.info("%s: real-time factor %.2f", self.name, self.factor())
