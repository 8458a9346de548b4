"""The run's control signal: stop and pause requests, set by whoever steers the run (the GUI's
keys, a signal handler, the ROS 2 services) and checked by the servo loop before every motion
and within velocity steps. Setting it never blocks and nothing is raised through other code:
the loop itself stops the arm, holds while paused and resumes where it was."""

from __future__ import annotations

import threading


class RunSignal:
    """Thread-safe: :meth:`request` and :meth:`pause` from any thread; the loop reads
    :attr:`requested` and :attr:`paused`."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._pause = threading.Event()
        self.reason = ""

    def request(self, reason: str) -> None:
        """Ask the run to stop (the first reason is kept); it ends a pause."""
        with self._lock:
            if not self._stop.is_set():
                self.reason = reason
                self._stop.set()
            self._pause.clear()

    def pause(self, paused: bool) -> bool:
        """Ask the run to pause (True) or resume (False); refused (False) once it is stopping."""
        with self._lock:
            if self._stop.is_set():
                return False
            if paused:
                self._pause.set()
            else:
                self._pause.clear()
            return True

    @property
    def requested(self) -> bool:
        """Whether a stop was requested."""
        return self._stop.is_set()

    @property
    def paused(self) -> bool:
        """Whether a pause is asked (never once a stop was requested)."""
        return self._pause.is_set()


class StopRequested(Exception):
    """Raised by the servo loop itself (never by observers or clocks) when it finds a stop
    requested in the middle of a motion sequence, to unwind to where the run ends."""
