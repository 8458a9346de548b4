"""``uvs ros servo --gui`` and ``uvs ros up --gui`` driven like a user: Xvfb, xdotool, a master.

A watcher process records the sim WAM's joint_states, so the tests can tell when the arm moved.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from conftest import missing_dependency
from test_gui import TIMEOUT, Xdo, wait_for
from test_ros import LOADED, RUN_TIMEOUT, stop_node

from uvs.interface.gui import PANEL_HEIGHT
from uvs.ros.env import RosUnavailable, import_ros
from uvs.sim.mujoco._gl import render_problem

try:
    import_ros("rospy")
    import_ros("rosgraph")
except RosUnavailable as exc:  # pragma: no cover - depends on the machine
    missing_dependency(f"ROS 1: {exc}")
if shutil.which("rosmaster") is None:  # pragma: no cover
    missing_dependency("rosmaster (Debian python3-rosmaster)")
if shutil.which("xdotool") is None:  # pragma: no cover
    missing_dependency("xdotool, to drive the window (Debian xdotool)")
if render_problem():  # pragma: no cover
    missing_dependency(str(render_problem()))

pytestmark = [pytest.mark.ros, pytest.mark.slow]
WINDOW = "uvs ros servo: camera /camera"
STILL = 2e-3  # rad: a held MuJoCo joint (PID) moves far less; a moving one far more

WATCH = """
import sys, time
from uvs.ros.env import import_ros
rospy = import_ros("rospy")
from sensor_msgs.msg import JointState
rospy.init_node("joint_watch", anonymous=True, disable_signals=True)
out = open(sys.argv[1], "w", buffering=1)
last = [0.0]
def record(msg):
    now = time.monotonic()
    if now - last[0] >= 0.02:
        last[0] = now
        out.write(" ".join(map(str, [now, *msg.position])) + "\\n")
rospy.Subscriber("/wam/joint_states", JointState, record, queue_size=1)
while not rospy.is_shutdown():
    time.sleep(0.1)
"""


class Joints:
    """The joint positions the watcher recorded, with their (monotonic) times."""

    def __init__(self, path: Path):
        self.path = path

    def _read(self) -> tuple[np.ndarray, np.ndarray]:
        lines = [line.split() for line in self.path.read_text().split("\n")[:-1]]  # whole
        rows = np.array([[float(x) for x in line] for line in lines if len(line) == 8])
        return (rows[:, 0], rows[:, 1:]) if len(rows) else (np.zeros(0), np.zeros((0, 7)))

    def moved(self, start: float, end: float = np.inf) -> float:
        """The largest joint displacement (rad) between ``start`` and ``end`` (monotonic s)."""
        t, q = self._read()
        window = q[(t >= start) & (t <= end)]
        return float(np.abs(window - window[0]).max()) if len(window) > 1 else 0.0

    def recorded_after(self, t: float) -> bool:
        times, _ = self._read()
        return bool(len(times)) and times[-1] > t


@pytest.fixture
def ros_home(tmp_path: Path) -> Path:
    home = tmp_path / "ros"
    home.mkdir()
    return home


def _watch(env: dict[str, str], path: Path) -> subprocess.Popen:
    path.touch()
    return subprocess.Popen(
        [sys.executable, "-c", WATCH, str(path)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def _gui_env(display: str) -> dict[str, str]:
    return {"DISPLAY": display, "QT_QPA_PLATFORM": "xcb"}


def _wait_log(log: Path, text: str, process: subprocess.Popen, timeout: float = TIMEOUT) -> None:
    """Wait until ``text`` appears in ``log`` (fails at once if ``process`` ended without it)."""

    def seen() -> bool:
        out = log.read_text()
        if text in out:
            return True
        assert process.poll() is None, f"ended ({process.returncode}) without {text!r}:\n{out}"
        return False

    wait_for(seen, timeout)


def _task() -> tuple[np.ndarray, np.ndarray]:
    """The corners of the cube face and the goal of the simulated system's episode 0."""
    from uvs.runs.build import demo_world

    world, task = demo_world(0)
    world.close()
    return task.regions[0], task.goal


def _pick(x: Xdo, corners: np.ndarray, target: Callable[[], None]) -> None:
    """c, the four corners, then ``target()`` clicks the target; each seen taken before the next."""
    x.key_taken("c")
    for corner in corners:
        x.click_taken(*corner)
    target()


def test_servo_gui_picks_pauses_and_reaches(xvfb_display: str, ros_home: Path) -> None:
    """sim-wam + ``servo --gui --no-depth``: early Enter and a click on the help panel are
    refused and nothing moves; c, four corners, the target and Enter start the run; space
    pauses it (the arm holds) and resumes it; the cube face reaches the target."""
    from uvs.ros.launch import RosSystem, free_port

    corners, goal = _task()
    log = ros_home / "servo.out"
    with RosSystem("127.0.0.1", free_port(), ros_home) as system, log.open("w") as out:
        system.env.update(_gui_env(xvfb_display), XDG_CACHE_HOME=str(ros_home / "cache"))
        system.start_master()
        system.start_uvs("sim-wam", ["sim-wam"])
        joints = Joints(ros_home / "joints.txt")
        watcher = _watch(system.env, joints.path)
        servo = system.start_uvs(
            "servo", ["servo", "--gui", "--no-depth", "--out", str(ros_home / "runs"), *LOADED], out
        )
        try:
            x = Xdo(xvfb_display, WINDOW)
            x.id  # noqa: B018 (waits until the window is mapped)
            shown = time.monotonic()
            wait_for(lambda: joints.recorded_after(shown))
            x.key_taken("Return")  # nothing picked yet: refused
            x.key_taken("c")
            x.click_taken(corners[0, 0], 480 + PANEL_HEIGHT / 2)  # on the help panel: refused
            x.key_taken("Return")  # still nothing complete
            time.sleep(1.5)
            assert joints.moved(shown) < STILL
            _pick(x, corners, lambda: x.click_taken(*goal[:2]))
            x.key_taken("Return")
            _wait_log(log, "step   2", servo, RUN_TIMEOUT)  # exploration done, servoing
            x.key_taken("space")
            paused = time.monotonic()
            time.sleep(2.0)
            assert joints.moved(paused + 0.5, paused + 2.0) < STILL  # stopped and held
            x.key_taken("space")
            resumed = time.monotonic()
            assert servo.wait(timeout=RUN_TIMEOUT) == 0, log.read_text()[-3000:]
        finally:
            stop_node(watcher)
    text = log.read_text()
    assert joints.moved(resumed) > 10 * STILL  # it went on after the pause
    assert "uvs ros servo: reached" in text and "Traceback" not in text


def test_up_gui_refuses_a_target_without_depth_and_stops_on_s(
    xvfb_display: str, ros_home: Path
) -> None:
    """``up --gui`` (depth on): a target in the empty background (no depth) is refused and
    nothing moves; a target on the floor starts the run; s stops it with the reason."""
    from uvs.ros.launch import free_port, ros_environment

    corners, goal = _task()
    port = free_port()
    env = {**os.environ, **_gui_env(xvfb_display), "XDG_CACHE_HOME": str(ros_home / "cache")}
    log = ros_home / "up.out"
    argv = [sys.executable, "-m", "uvs.cli.main", "ros", "up", "--gui", "--port", str(port)]
    with log.open("w") as out:
        up = subprocess.Popen(
            [*argv, "--ros-home", str(ros_home), "--out", str(ros_home / "runs")],
            env=env,
            stdout=out,
            stderr=subprocess.STDOUT,
        )
    joints = Joints(ros_home / "joints.txt")
    watcher = None
    try:
        x = Xdo(xvfb_display, WINDOW)
        x.id  # noqa: B018
        watcher = _watch({**env, **ros_environment("127.0.0.1", port, ros_home)}, joints.path)
        shown = time.monotonic()
        wait_for(lambda: joints.recorded_after(shown))
        _pick(x, corners, lambda: x.click_taken(*goal[:2]))  # the goal shows the background
        x.key_taken("Return")
        time.sleep(2.0)
        assert joints.moved(shown) < STILL
        _pick(x, corners, lambda: x.click_taken(320, 440))  # on the floor
        x.key_taken("Return")
        started = time.monotonic()
        wait_for(lambda: joints.moved(started) > 10 * STILL)  # exploring
        x.key_taken("s")
        assert up.wait(timeout=TIMEOUT) == 1
    finally:
        if watcher is not None:
            stop_node(watcher)
        stop_node(up)
    text = log.read_text()
    assert "uvs ros servo: stopped" in text and "stop key in 0 steps" in text, text[-3000:]
    assert "Traceback" not in text and "uvs ros up: stopped" in text


def test_servo_gui_follows_a_tracked_target_region(xvfb_display: str, ros_home: Path) -> None:
    """sim-wam + ``servo --gui --no-depth``: c and the face's corners, then t and four corners
    of a floor patch the face can reach in the image; the target is tracked on its own topic
    and the face reaches it (the face hides the patch as it arrives: its last position holds)."""
    from uvs.ros.launch import RosSystem, free_port

    corners, _ = _task()
    patch = np.array([292.0, 345.0]) + 20.0 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    log = ros_home / "servo.out"
    with RosSystem("127.0.0.1", free_port(), ros_home) as system, log.open("w") as out:
        system.env.update(_gui_env(xvfb_display), XDG_CACHE_HOME=str(ros_home / "cache"))
        system.start_master()
        system.start_uvs("sim-wam", ["sim-wam"])
        servo = system.start_uvs(
            "servo",
            # the face hides the patch as it arrives: the patch's re-detection on a look-alike
            # elsewhere on the floor is a jump, and its last position holds
            ["servo", "--gui", "--no-depth", "--out", str(ros_home / "runs"), *LOADED]
            + ["--set", "servo.target_jump=40"],
            out,
        )
        x = Xdo(xvfb_display, WINDOW)
        x.id  # noqa: B018 (waits until the window is mapped)

        def target_region() -> None:
            x.key_taken("t")
            for corner in patch:
                x.click_taken(*corner)

        _pick(x, corners, target_region)
        x.key_taken("Return")
        _wait_log(log, "step   2", servo, RUN_TIMEOUT)
        assert system.advertised("/uvs/tracked_target")
        assert servo.wait(timeout=RUN_TIMEOUT) == 0, log.read_text()[-3000:]
    text = log.read_text()
    assert "uvs ros servo: reached" in text and "Traceback" not in text
