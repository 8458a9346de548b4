"""CPU load beside a test: busy processes, as on a loaded lab machine (the ROS tests use it)."""

from __future__ import annotations

import contextlib
import subprocess
import sys
from collections.abc import Iterator

BUSY = "import time\nend = time.monotonic() + {limit}\nwhile time.monotonic() < end:\n    pass\n"


@contextlib.contextmanager
def cpu_hogs(count: int = 2, limit: float = 600.0) -> Iterator[list[subprocess.Popen]]:
    """``count`` processes spinning on a core each for the block (each ends by itself after
    ``limit`` s, so a killed test leaves no hog behind for long)."""
    hogs = [
        subprocess.Popen([sys.executable, "-c", BUSY.format(limit=limit)]) for _ in range(count)
    ]
    try:
        yield hogs
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
