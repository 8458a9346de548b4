"""Shared fixtures, and the one way a test says that a dependency is missing.

A dependency skip's reason starts with ``missing dependency:`` (:func:`missing_dependency`,
:func:`needs`, :func:`require`). With ``CI=true`` in the environment such a skip fails the run:
CI installs everything the README's install brings, so a missing package there is a bug.
"""

from __future__ import annotations

import importlib
import os
import select
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import NoReturn

import pytest

XVFB_START_TIMEOUT = 30.0  # s, generous: the server only has to open its socket
MISSING = "missing dependency: "
IN_CI = os.environ.get("CI", "").lower() == "true"


def missing_dependency(what: str) -> NoReturn:
    """Skip the test (or, at module level, the module): ``what`` is not installed."""
    pytest.skip(MISSING + what, allow_module_level=True)


def needs(problem: str | None) -> pytest.MarkDecorator:
    """A mark that skips as a missing dependency when ``problem`` (why not) is not None."""
    return pytest.mark.skipif(problem is not None, reason=MISSING + str(problem))


def require(module: str) -> ModuleType:
    """Import ``module`` (a pip package of uvs' extras) or skip as a missing dependency.

    ``mujoco`` is imported after ``uvs.sim.mujoco``, which picks the offscreen OpenGL backend:
    MuJoCo reads ``MUJOCO_GL`` once, at import.
    """
    if module == "mujoco":
        importlib.import_module("uvs.sim.mujoco")
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        missing_dependency(f"{module} ({exc}); `./dev.sh test` installs it")


def _fail_in_ci(report: pytest.TestReport | pytest.CollectReport) -> None:
    if IN_CI and report.skipped and isinstance(report.longrepr, tuple):
        reason = report.longrepr[2].removeprefix("Skipped: ")
        if reason.startswith(MISSING):
            report.outcome = "failed"
            report.longrepr = f"CI=true: {reason}"


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo) -> pytest.TestReport:
    report = yield
    _fail_in_ci(report)
    return report


@pytest.hookimpl(wrapper=True)
def pytest_make_collect_report(collector: pytest.Collector) -> pytest.CollectReport:
    report = yield
    _fail_in_ci(report)
    return report


# ROS 1 (Debian) and ROS 2 (PyPI wheels) share message package names (std_msgs, sensor_msgs...):
# a process speaks one ROS. In a session that collects more than them, the ROS 2 test files
# (tests/test_ros2*.py) run in a pytest process of their own (tests/test_ros2_process.py); asked
# for alone, they run here.
ROS2_PROCESS = "test_ros2_process.py"


def is_ros2_test(name: str) -> bool:
    """Whether the test file ``name`` speaks ROS 2."""
    return name.startswith("test_ros2") and name.endswith(".py") and name != ROS2_PROCESS


def ros2_alone(config: pytest.Config) -> bool:
    """Whether the session asks for ROS 2 test files and nothing else."""
    return bool(config.args) and all(
        is_ros2_test(Path(arg.split("::")[0]).name) for arg in config.args
    )


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    if is_ros2_test(collection_path.name) and not ros2_alone(config):
        return True
    return None


# With pytest-xdist (``./dev.sh test``: ``-n auto --dist loadgroup``) a group of tests (an
# xdist_group) runs on one worker: a test file, or the files that start ROS 1 nodes (rosmaster,
# simulated wam_nodes), which all run on the same worker one after the other as without workers
# (two MuJoCo nodes at once would starve each other), or one ROS 2 file's own pytest process.
ROS1_FILES = "test_ros"
# A worker takes the next group in the collection's order when it has almost run its own: the
# heaviest go first, so that no long group starts at the end while the other workers idle. An
# end-to-end test (marked slow, or a ROS 2 file's process) weighs as much as this many others.
END_TO_END_WEIGHT = 100


def _group(item: pytest.Item) -> str:
    name = item.path.name
    if name == ROS2_PROCESS:
        return item.nodeid
    return "ros1" if name.startswith(ROS1_FILES) and not is_ros2_test(name) else name


def _weight(item: pytest.Item) -> int:
    heavy = item.path.name == ROS2_PROCESS or item.get_closest_marker("slow") is not None
    return END_TO_END_WEIGHT if heavy else 1


def pytest_configure(config: pytest.Config) -> None:
    if hasattr(config.option, "loadscopereorder"):
        config.option.loadscopereorder = False  # the order below, not xdist's (by test count)


@pytest.hookimpl(trylast=True)  # after -m and -k deselected what they do
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    weights: dict[str, int] = {}  # in the order the groups come
    for item in items:
        group = _group(item)
        item.add_marker(pytest.mark.xdist_group(group))
        weights[group] = weights.get(group, 0) + _weight(item)
    if hasattr(config, "workerinput"):  # an xdist worker: the heaviest groups first
        order = {
            group: rank for rank, group in enumerate(sorted(weights, key=weights.get, reverse=True))
        }
        items.sort(key=lambda item: order[_group(item)])


@pytest.fixture(scope="session")
def xvfb_display() -> Iterator[str]:
    """A private Xvfb server for the session: yields its ``DISPLAY`` (e.g. ``":3"``).

    Xvfb picks a free display number itself (``-displayfd``) and is killed by its PID at the
    end (SIGTERM, so it removes its socket). Nothing sets ``DISPLAY`` globally; tests pass it on.
    """
    if shutil.which("Xvfb") is None:
        missing_dependency("Xvfb (Debian package xvfb)")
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
            pytest.fail(f"Xvfb is installed but did not start within {XVFB_START_TIMEOUT:g} s")
        yield f":{number}"
    finally:
        os.close(read_end)
        server.terminate()
        try:
            server.wait(timeout=XVFB_START_TIMEOUT)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
