"""The whole simulated system over ROS, each node its own process (``uvs ros up`` and friends)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import missing_dependency
from test_ros import LOADED, NO_VIDEO, RUN_TIMEOUT, STARTUP

from uvs.ros.env import RosUnavailable, import_ros

try:
    import_ros("rospy")
    import_ros("rosgraph")
except RosUnavailable as exc:  # pragma: no cover - depends on the machine
    missing_dependency(f"ROS 1: {exc}")
if subprocess.run(["which", "rosmaster"], capture_output=True).returncode != 0:  # pragma: no cover
    missing_dependency("rosmaster (Debian python3-rosmaster)")

pytestmark = pytest.mark.ros


def _uvs(*args: str, env: dict[str, str] | None = None, timeout: float = 30.0):
    return subprocess.run(
        [sys.executable, "-m", "uvs.cli.main", "ros", *args],
        env={**os.environ, **(env or {})},
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _cache(tmp_path: Path) -> dict[str, str]:
    return {"XDG_CACHE_HOME": str(tmp_path / "cache")}


def test_servo_without_a_master_is_a_clear_error(tmp_path: Path) -> None:
    from uvs.ros.launch import free_port

    start = time.monotonic()
    done = _uvs("servo", env={"ROS_MASTER_URI": f"http://127.0.0.1:{free_port()}"})
    assert done.returncode == 2 and "no ROS master" in done.stderr
    assert time.monotonic() - start < 15


def test_real_settings_need_a_region_and_a_target() -> None:
    done = _uvs("servo", "--real")
    assert done.returncode == 2 and "--region and --target" in done.stderr


def test_gui_needs_a_display_and_picks_the_task_itself() -> None:
    for command in ("servo", "up"):
        done = _uvs(command, "--gui", env={"DISPLAY": ""})
        assert done.returncode == 2 and "DISPLAY" in done.stderr and "not set" in done.stderr
    region = ("--region", "300", "200", "--target", "320", "240", "1.0")
    done = _uvs("servo", "--gui", *region, env={"DISPLAY": ":99"})
    assert done.returncode == 2 and "none with gui (--gui picks it)" in done.stderr


def test_up_refuses_a_port_in_use(tmp_path: Path) -> None:
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        done = _uvs("up", "--port", str(port), "--ros-home", str(tmp_path), env=_cache(tmp_path))
    assert done.returncode == 2 and "in use" in done.stderr


def test_up_checks_the_uvs_nodes_settings_before_starting_anything(tmp_path: Path) -> None:
    home = tmp_path / "home"
    done = _uvs("up", "--ros-home", str(home), "--set", "safety.max_step=-1", env=_cache(tmp_path))
    assert done.returncode == 2 and "safety.max_step=-1 is invalid" in done.stderr
    assert not home.exists()  # no master, no node: nothing was started


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    children = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:  # ended meanwhile
            continue
        if int(fields[1]) == pid:
            children.append(int(stat.parent.name))
    return children


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has ended


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl(PR_SET_PDEATHSIG)")
def test_a_killed_up_takes_its_nodes_along(tmp_path: Path) -> None:
    """``uvs ros up`` killed (SIGKILL: no clean-up of its own): master and sim node end too."""
    up = subprocess.Popen(
        [sys.executable, "-m", "uvs.cli.main", "ros", "up", "--no-servo", "--port", "0"]
        + ["--ros-home", str(tmp_path)],
        env={**os.environ, **_cache(tmp_path)},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + STARTUP
        while len(children := _children(up.pid)) < 2:  # the master, then the sim wam_node
            assert up.poll() is None and time.monotonic() < deadline, "up did not start its nodes"
            time.sleep(0.1)
    finally:
        up.kill()
        up.wait()
    deadline = time.monotonic() + STARTUP
    while any(map(_alive, children)):
        assert time.monotonic() < deadline, f"still running: {list(filter(_alive, children))}"
        time.sleep(0.1)


@pytest.mark.slow
def test_uvs_ros_up_reaches_the_target(tmp_path: Path) -> None:
    """Master, MuJoCo wam_node + camera, UVS node (esm on the camera topics): a 3-DOF reach."""
    runs = tmp_path / "runs"
    done = _uvs(
        "up", "--port", "0", "--ros-home", str(tmp_path), "--out", str(runs), *LOADED, *NO_VIDEO,
        env=_cache(tmp_path), timeout=RUN_TIMEOUT,
    )  # fmt: skip
    out = done.stdout.replace("\r", "\n")
    assert done.returncode == 0, out[-3000:]
    assert "uvs ros servo: reached" in out
    (folder,) = runs.iterdir()  # the UVS node's run folder
    assert (folder / "summary.json").exists() and (folder / "steps.jsonl").exists()
    for line in (
        "/wam/jnt_vel_cmd [wam_msgs/RTJointVel]  /uvs_servo -> /wam_node",
        "/wam/joint_states [sensor_msgs/JointState]  /wam_node -> /uvs_servo",
        "/camera/color/image_raw [sensor_msgs/Image]  /wam_node -> /uvs_servo",
        "/uvs/tracked_point [geometry_msgs/PointStamped]  /uvs_servo",
        "/wam/joint_move  (/wam_node)",
    ):
        assert line in out
    assert "stopped; logs in" in out


@pytest.mark.slow
def test_stale_joint_states_stop_the_uvs_node(tmp_path: Path) -> None:
    """The wam_node dies mid-run: the UVS node stops and says why (no trace)."""
    from uvs.ros.launch import RosSystem, free_port

    with RosSystem("127.0.0.1", free_port(), tmp_path) as system:
        system.env.update(_cache(tmp_path))
        system.start_master()
        sim = system.start_uvs("sim-wam", ["sim-wam"])
        servo = system.start_uvs(
            "servo", ["servo", "--out", str(tmp_path / "runs")], subprocess.PIPE
        )
        deadline = time.monotonic() + 60
        while not system.advertised("/uvs/tracked_point"):  # tracking: exploring now
            assert time.monotonic() < deadline and servo.poll() is None
            time.sleep(0.2)
        time.sleep(1.0)
        sim.kill()
        out, _ = servo.communicate(timeout=30)
    text = out.decode()
    assert servo.returncode == 1
    assert "uvs ros servo: FAILED (fault" in text and "Traceback" not in text, text
    # the joint states stop (on /clock too: sooner than the clock's stand-still bound), or a
    # move under way fails
    assert "joint_states are" in text or "/wam/joint_move failed" in text, text


@pytest.mark.slow
def test_servo_config_with_world_ros_reaches_over_the_topics(tmp_path: Path) -> None:
    """``uvs servo --config wam_3dof_ros``: the config's UVS node on a simulated
    wam_node and camera (the task is the simulated system's pick)."""
    from uvs.ros.launch import RosSystem, free_port

    config = "wam_3dof_ros"  # the shipped example, by name
    with RosSystem("127.0.0.1", free_port(), tmp_path) as system:
        system.env.update(_cache(tmp_path))
        system.start_master()
        system.start_uvs("sim-wam", ["sim-wam"])
        done = subprocess.run(
            [sys.executable, "-m", "uvs.cli.main", "servo", "--config", str(config), "--headless"]
            + ["--out", str(tmp_path / "runs"), *LOADED, *NO_VIDEO],
            env=system.env,
            capture_output=True,
            text=True,
            timeout=RUN_TIMEOUT,
        )
    out = done.stdout.replace("\r", "\n")
    assert done.returncode == 0, out[-3000:] + done.stderr[-2000:]
    assert "uvs ros servo: reached" in out
    (folder,) = (tmp_path / "runs").iterdir()  # --out honoured with world = "ros"
    assert json.loads((folder / "summary.json").read_text())["world"] == "ros"
