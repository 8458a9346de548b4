"""ros/uvs_ros: the parameter file mirrors the TOML example, ``uvs ros servo --rosparam`` reads
it from the parameter server, and roslaunch starts the UVS node (beside a lab's launches)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from conftest import missing_dependency, needs
from test_ros import LOADED, NO_VIDEO, RUN_TIMEOUT

from uvs.errors import validated
from uvs.ros.env import RosUnavailable, import_ros
from uvs.runs.config import RunConfig, load_config

ROOT = Path(__file__).parents[1]
PACKAGE = ROOT / "ros" / "uvs_ros"
PARAMS = PACKAGE / "config" / "uvs.yaml"
ROSLAUNCH = needs(None if shutil.which("roslaunch") else "roslaunch (Debian python3-roslaunch)")

try:
    import_ros("rospy")
except RosUnavailable as exc:  # pragma: no cover - depends on the machine
    missing_dependency(f"ROS 1: {exc}")

pytestmark = pytest.mark.ros


def test_the_parameter_file_is_the_toml_example() -> None:
    params = validated(RunConfig, **yaml.safe_load(PARAMS.read_text()))
    assert params == load_config("wam_3dof_ros")


def _env(system, tmp_path: Path) -> dict[str, str]:
    """The graph's environment, uvs's Python first on PATH (as an activated virtualenv), the
    package on ROS_PACKAGE_PATH (as in a catkin workspace)."""
    path = f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"
    return {
        **system.env,
        "PATH": path,
        "ROS_PACKAGE_PATH": str(PACKAGE.parent),
        "XDG_CACHE_HOME": str(tmp_path / "cache"),
    }


def test_servo_reads_its_configuration_from_the_parameter_server(tmp_path: Path) -> None:
    """Parameters under /uvs_servo (as the launch file loads them), flags over them; through the
    roslaunch entry script, which drops roslaunch's __name:= arguments."""
    from uvs.ros.launch import RosSystem, free_port

    params = yaml.safe_load(PARAMS.read_text())
    params["arm"]["active_joints"] = [2, 4]
    params["ros"]["wam_namespace"] = "/lab_wam"
    params["ros"]["connect_timeout"] = 1.0
    with RosSystem("127.0.0.1", free_port(), tmp_path) as system:
        system.start_master()
        import_ros("rosgraph").Master("/test", system.uri).setParam("/uvs_servo", params)
        done = subprocess.run(
            [sys.executable, str(PACKAGE / "scripts" / "uvs_servo"), "--rosparam", "/uvs_servo"]
            + ["--tracker", "lmes", "__name:=uvs_servo"],
            env=_env(system, tmp_path),
            capture_output=True,
            text=True,
            timeout=60,
        )
        missing = subprocess.run(
            [sys.executable, "-m", "uvs.cli.main", "ros", "servo", "--rosparam", "/nothing"],
            env=_env(system, tmp_path),
            capture_output=True,
            text=True,
            timeout=60,
        )
    # no wam_node on /lab_wam: it stops after the 1 s connect timeout, having said what it runs
    assert "uvs ros servo: wam7 joints [2, 4] on /lab_wam, camera /camera, tracker lmes" in (
        done.stdout
    ), done.stdout + done.stderr
    assert done.returncode == 1 and "stopped:" in done.stdout
    assert missing.returncode == 2
    assert "rosparam='/nothing' is invalid" in missing.stderr


@ROSLAUNCH
def test_launch_file_includes_the_lab_launches_and_loads_the_parameters(tmp_path: Path) -> None:
    lab = tmp_path / "lab.launch"  # stands for wam_node's and realsense2_camera's launches
    lab.write_text('<launch><node name="wam_node" pkg="uvs_ros" type="uvs_servo"/></launch>')
    env = {**os.environ, "ROS_PACKAGE_PATH": str(PACKAGE.parent)}

    def roslaunch(*args: str) -> str:
        done = subprocess.run(
            ["roslaunch", *args, "uvs_ros", "uvs.launch"], env=env, capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr
        return done.stdout

    assert roslaunch("--nodes").split() == ["/uvs_servo"]
    assert sorted(roslaunch("--nodes", f"wam_launch:={lab}").split()) == ["/uvs_servo", "/wam_node"]
    command = roslaunch("--args", "/uvs_servo", "args:=--out /data/runs")
    assert "uvs_servo --rosparam /uvs_servo --out /data/runs" in command
    dumped = yaml.safe_load(roslaunch("--dump-params"))
    assert dumped["/uvs_servo/arm/robot"] == "wam7"
    assert dumped["/uvs_servo/ros/wam_namespace"] == "/wam"


@ROSLAUNCH
@pytest.mark.slow
def test_roslaunch_runs_the_uvs_node_to_the_goal(tmp_path: Path) -> None:
    """roslaunch's UVS node on the simulated wam_node and camera: reached, run folder written."""
    from uvs.ros.launch import RosSystem, free_port

    out = tmp_path / "runs"
    with RosSystem("127.0.0.1", free_port(), tmp_path) as system:
        system.start_master()
        system.start_uvs("sim-wam", ["sim-wam"])
        done = subprocess.run(
            [
                "roslaunch",
                "uvs_ros",
                "uvs.launch",
                f"args:=--out {out} {' '.join(LOADED + NO_VIDEO)}",
            ],
            env={**_env(system, tmp_path), "ROS_HOME": str(tmp_path / "ros_home")},
            capture_output=True,
            text=True,
            timeout=RUN_TIMEOUT,
        )
    text = done.stdout.replace("\r", "\n")
    assert "uvs ros servo: reached" in text, text[-3000:] + done.stderr[-2000:]
    (folder,) = out.iterdir()
    assert json.loads((folder / "summary.json").read_text())["success"]
