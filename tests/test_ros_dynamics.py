"""``uvs dynamics collect --source ros`` on a simulated wam_node: the set-points reach the arm only
as the supervisor's steps (at rest at every intermediate point of at most max_step), and the
dataset holds the motion. Under CPU load, as a busy lab machine."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import missing_dependency
from cpu_load import cpu_hogs
from test_ros import RUN_TIMEOUT, STARTUP

from uvs.dynamics.dataset import load_dataset
from uvs.dynamics.excitation import gaussian_setpoints
from uvs.dynamics.supervised import STEP_MARGIN
from uvs.robots.wam import wam7
from uvs.ros.env import RosUnavailable, import_ros
from uvs.safety import SafetyConfig

try:
    import_ros("rospy")
except RosUnavailable as exc:  # pragma: no cover - depends on the machine
    missing_dependency(f"ROS 1: {exc}")

pytestmark = [pytest.mark.ros, pytest.mark.slow]
SEED, COUNT = 4, 2


def _rests_at(data, q: np.ndarray) -> bool:
    """Whether the recorded arm stood still at ``q`` at some sample."""
    near = np.max(np.abs(data.position - q), axis=1) < 5e-3
    still = np.linalg.norm(data.velocity, axis=1) < 2e-2
    return bool(np.any(near & still))


def test_collect_over_ros_moves_the_arm_in_supervised_steps(tmp_path: Path) -> None:
    from uvs.ros.launch import RosSystem, free_port

    out = tmp_path / "wam.json"
    with cpu_hogs(), RosSystem("127.0.0.1", free_port(), tmp_path / "ros") as system:
        system.env["XDG_CACHE_HOME"] = str(tmp_path / "cache")
        system.start_master()
        system.start_uvs("sim-wam", ["sim-wam", "--physics", "kinematic"])
        done = subprocess.run(
            [sys.executable, "-m", "uvs.cli.main", "dynamics", "collect", str(out)]
            + ["--source", "ros", "--count", str(COUNT), "--joint", "1", "--seed", str(SEED)]
            + ["--seconds", "5"],
            env=system.env,
            capture_output=True,
            text=True,
            timeout=STARTUP + RUN_TIMEOUT,
        )
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    robot = wam7()
    data = load_dataset(out, robot)
    points = gaussian_setpoints(robot, np.random.default_rng(SEED), COUNT, joint=0)
    step = SafetyConfig().max_step * STEP_MARGIN
    start, waypoints = data.position[0], []
    for target in points:  # the moves drive_setpoints makes, computed here on their own
        n = math.ceil(np.linalg.norm(target - start) / step)
        waypoints += [start + (target - start) * k / n for k in range(1, n + 1)]
        start = target
    assert len(waypoints) > COUNT + 5  # the first set-point is 3.1 rad from home: ten moves
    missed = [i for i, q in enumerate(waypoints) if not _rests_at(data, q)]
    assert missed == []  # the arm stopped at every step the supervisor passed, none skipped
    assert np.max(np.abs(data.position[-1] - points[-1])) < 5e-3
