"""A UVS node's run over ROS recorded like a simulated one: the run folder under ``--out`` and
the annotated overlay on ``/uvs/overlay/image_raw`` (on the MuJoCo sim wam_node and camera)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import missing_dependency
from test_ros import LOADED, RUN_TIMEOUT

from uvs.ros.env import RosUnavailable, import_ros

try:
    import_ros("rospy")
except RosUnavailable as exc:  # pragma: no cover - depends on the machine
    missing_dependency(f"ROS 1: {exc}")
if subprocess.run(["which", "rosmaster"], capture_output=True).returncode != 0:  # pragma: no cover
    missing_dependency("rosmaster (Debian python3-rosmaster)")

pytestmark = [pytest.mark.ros, pytest.mark.slow]

# A second node on the graph: the first overlay image's encoding and size, as a line of JSON.
LISTENER = """
import json
from uvs.ros.env import init_node
rospy = init_node("overlay_listener", anonymous=True)
from sensor_msgs.msg import Image
msg = rospy.wait_for_message("/uvs/overlay/image_raw", Image, timeout=180)
print(json.dumps({"encoding": msg.encoding, "width": msg.width, "height": msg.height,
                  "bytes": len(msg.data), "stamp": msg.header.stamp.to_sec()}), flush=True)
"""


def test_ros_servo_writes_the_run_folder_and_publishes_the_overlay(tmp_path: Path) -> None:
    from uvs.ros.launch import RosSystem, free_port

    out = tmp_path / "runs"
    with RosSystem("127.0.0.1", free_port(), tmp_path) as system:
        system.env["XDG_CACHE_HOME"] = str(tmp_path / "cache")
        system.start_master()
        system.start_uvs("sim-wam", ["sim-wam"])
        listener = subprocess.Popen(
            [sys.executable, "-c", LISTENER], env=system.env, stdout=subprocess.PIPE, text=True
        )
        servo = system.start_uvs("servo", ["servo", "--out", str(out), *LOADED], subprocess.PIPE)
        text, _ = servo.communicate(timeout=RUN_TIMEOUT)
        seen, _ = listener.communicate(timeout=60)
    text = text.decode().replace("\r", "\n")
    assert servo.returncode == 0, text[-3000:]
    assert "uvs ros servo: reached" in text
    (folder,) = out.iterdir()
    assert folder.name.startswith("ros-servo-seed0-")
    assert f"run folder: {folder}" in text
    for name in ("steps.jsonl", "summary.json", "run.mp4", "run.gif", "error.png"):
        assert (folder / name).stat().st_size > 0, name
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["success"] and summary["world"] == "ros" and summary["time_s"] > 0
    steps = [json.loads(line) for line in (folder / "steps.jsonl").read_text().splitlines()]
    assert len(steps) == summary["steps"]
    image = json.loads(seen)
    assert (image["encoding"], image["width"], image["height"]) == ("rgb8", 640, 480)
    assert image["bytes"] == 640 * 480 * 3 and image["stamp"] > 0


TALKER = """
import logging, time
from uvs.ros.env import init_node
init_node("uvs_talker")
for _ in range(200):
    logging.getLogger("uvs.talk").warning("hello rosout")
    time.sleep(0.1)
"""
ROSOUT = """
from uvs.ros.env import init_node
rospy = init_node("rosout_listener", anonymous=True)
from rosgraph_msgs.msg import Log
while True:
    msg = rospy.wait_for_message("/rosout", Log, timeout=20)
    if msg.name == "/uvs_talker" and msg.msg == "hello rosout":
        print(msg.level, flush=True)
        break
"""


def test_uvs_log_records_reach_rosout(tmp_path: Path) -> None:
    from uvs.ros.launch import RosSystem, free_port

    with RosSystem("127.0.0.1", free_port(), tmp_path) as system:
        system.start_master()
        run = [sys.executable, "-c"]
        talker = subprocess.Popen([*run, TALKER], env=system.env)
        try:
            heard = subprocess.run(
                [*run, ROSOUT], env=system.env, capture_output=True, text=True, timeout=60
            )
        finally:
            talker.kill()
            talker.wait()
    assert heard.returncode == 0, heard.stderr[-2000:]
    assert heard.stdout.strip() == "4"  # rosgraph_msgs/Log.WARN
