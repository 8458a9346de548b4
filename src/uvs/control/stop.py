"""A stop request: a flag the servo loop checks, set by whoever wants the run to end (the GUI's
stop and quit keys, a signal handler, a supervisor). Nothing is raised through other code."""

from __future__ import annotations

import threading


class StopSignal:
    """Thread-safe: :meth:`request` from any thread; the loop checks :attr:`requested`."""

    def __init__(self) -> None:
        self._event = threading.Event()
        self.reason = ""

    def request(self, reason: str) -> None:
        """Ask the run to stop (the first reason is kept)."""
        if not self._event.is_set():
            self.reason = reason
            self._event.set()

    @property
    def requested(self) -> bool:
        return self._event.is_set()


class StopRequested(Exception):
    """Raised by the servo loop itself (never by observers or clocks) when it finds a stop
    requested in the middle of a motion sequence, to unwind to where the run ends."""
