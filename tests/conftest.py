"""Shared fixtures."""

from __future__ import annotations

import os
import select
import shutil
import subprocess
from collections.abc import Iterator

import pytest

XVFB_START_TIMEOUT = 30.0  # s, generous: the server only has to open its socket


@pytest.fixture(scope="session")
def xvfb_display() -> Iterator[str]:
    """A private Xvfb server for the session: yields its ``DISPLAY`` (e.g. ``":3"``).

    Xvfb picks a free display number itself (``-displayfd``) and is killed by its PID at the
    end (SIGTERM, so it removes its socket). Nothing sets ``DISPLAY`` globally; tests pass it on.
    """
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (Debian package xvfb)")
    read_end, write_end = os.pipe()
    server = subprocess.Popen(
        # -noreset: no server reset when the last client leaves (a short-lived xdotool), which
        # would refuse a connection made meanwhile (Qt then aborts the whole process)
        ["Xvfb", "-displayfd", str(write_end), "-noreset", "-nolisten", "tcp"]
        + ["-screen", "0", "1280x1024x24"],
        pass_fds=(write_end,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write_end)
    try:
        ready, _, _ = select.select([read_end], [], [], XVFB_START_TIMEOUT)
        number = os.read(read_end, 32).decode().strip() if ready else ""
        if not number:
            pytest.skip(f"Xvfb did not start within {XVFB_START_TIMEOUT:g} s")
        yield f":{number}"
    finally:
        os.close(read_end)
        server.terminate()
        try:
            server.wait(timeout=XVFB_START_TIMEOUT)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
