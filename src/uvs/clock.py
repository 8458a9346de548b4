"""Wall-clock time, for real robots and ROS clients (simulations use ``uvs.sim.clock``)."""

from __future__ import annotations

import time


class WallClock:
    """``now`` in seconds of a monotonic clock; ``sleep`` really waits."""

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)
