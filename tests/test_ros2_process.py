"""The ROS 2 test files (tests/test_ros2*.py) in pytest processes of their own (see
``is_ros2_test`` in conftest.py): ROS 1 and ROS 2 share message package names, and this session
may have spoken ROS 1 already. One process per file, so that the files spread over the
workers."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from conftest import is_ros2_test

HERE = Path(__file__).resolve().parent
FILES = sorted(p.name for p in HERE.glob("test_ros2*.py") if is_ros2_test(p.name))


@pytest.mark.parametrize("name", FILES)
def test_the_ros2_tests_pass_in_their_own_process(
    request: pytest.FixtureRequest, name: str
) -> None:
    command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rfEs"]
    marks = request.config.getoption("markexpr")
    if marks:
        command += ["-m", marks]
    result = subprocess.run(
        [*command, str(HERE / name)],
        cwd=HERE.parent,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert result.returncode == 0, result.stdout[-6000:] + result.stderr[-2000:]
    assert " passed" in result.stdout.splitlines()[-1], result.stdout[-2000:]
