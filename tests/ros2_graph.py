"""The ROS 2 tests' graph (loopback, a private domain, the environment restored after it) and a
bounded wait."""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator

from uvs.ros2.env import Graph, private_domain


@contextlib.contextmanager
def private_graph() -> Iterator[Graph]:
    saved = dict(os.environ)
    graph = Graph(private_domain())
    try:
        yield graph
    finally:
        graph.close()
        os.environ.clear()
        os.environ.update(saved)


def wait(condition: Callable[[], object], timeout: float, step: float = 0.01) -> bool:
    """True once ``condition()`` holds, False after ``timeout`` s of wall time."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(step)
    return True
