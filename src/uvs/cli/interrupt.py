"""Ctrl-C (SIGINT) and SIGTERM: an interrupted run is an outcome, not a traceback.

Outside a run both raise KeyboardInterrupt (nothing moves yet; ``uvs`` prints one line and exits
130). While a run executes (:func:`stopping_on_signals`) the first one requests the run's stop
(:class:`~uvs.control.stop.RunSignal`, reason ``interrupted``; a line on stdout says so): the
loop stops the arm and the run ends as ``stopped``, recorded in full. A second one raises
KeyboardInterrupt at once; the loop's ``finally`` still stops the arm.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from uvs.control.stop import RunSignal

INTERRUPTED = "interrupted"  # the stop request's reason
EXIT_STATUS = 130  # 128 + SIGINT, as a shell reports Ctrl-C
SIGNALS = (signal.SIGINT, signal.SIGTERM)
AGAIN = "interrupted again: the run ended at once, the arm stopped; its folder may be incomplete"
NOTICE = b"uvs: interrupted: ending the run (the arm stops; interrupt again to exit at once)\n"


def interrupt_on_signals() -> None:
    """SIGINT and SIGTERM raise KeyboardInterrupt, even in a process started in the background
    (where SIGINT is ignored)."""
    for sig in SIGNALS:
        signal.signal(sig, signal.default_int_handler)


@dataclass
class Interrupt:
    """What :func:`stopping_on_signals` received: the first signal's name, or None."""

    signal: str | None = None


@contextmanager
def handling_signals(handler: Callable[[int, object], None]) -> Iterator[None]:
    """``handler`` for SIGINT and SIGTERM while inside, then the previous handlers (in the main
    thread only: no other may set them)."""
    main = threading.current_thread() is threading.main_thread()
    previous = [signal.signal(sig, handler) for sig in SIGNALS] if main else []
    try:
        yield
    finally:
        for sig, old in zip(SIGNALS, previous, strict=False):
            if old is not None:  # None: set outside Python, not restorable
                signal.signal(sig, old)


@contextmanager
def stopping_on_signals(stop: RunSignal) -> Iterator[Interrupt]:
    """While inside, the first SIGINT/SIGTERM requests ``stop`` (reason ``interrupted``) and a
    second raises KeyboardInterrupt; afterwards the previous handlers are back."""
    received = Interrupt()

    def handle(signum: int, _frame: object) -> None:
        if received.signal is not None:
            raise KeyboardInterrupt(AGAIN)
        received.signal = signal.Signals(signum).name
        stop.request(INTERRUPTED)
        try:
            os.write(1, NOTICE)  # stdout's descriptor: a print could re-enter one in progress
        except OSError:
            pass

    with handling_signals(handle):
        yield received


def interrupted_line(name: str, received: Interrupt, folder: object) -> str:
    """The one line (for stderr) of a run ended by a signal."""
    return f"{name}: interrupted ({received.signal}): the arm stopped, the run is in {folder}"
