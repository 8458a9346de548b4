"""ROS 1 under faults: a frozen or hung wam_node, malformed messages, and nodes on loopback only.

The ROS parts run in one probe process (a ROS node of its own, so this module needs no rospy node
here) against the simulated wam_node and a fake one the probe serves itself.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from test_ros import _start_node, ros_env, stop_node  # noqa: F401 (ros_env: a fixture)

from uvs.ros.env import import_ros

pytestmark = pytest.mark.ros
STALE_AFTER, RATE = 0.3, 50.0  # the probe's client: s, Hz

PROBE = """
import json, os, signal, sys, threading, time
import numpy as np
from uvs.robots import wam7
from uvs.ros import wam_client
from uvs.ros.camera_topics import RosCamera, StaleFrames
from uvs.ros.env import import_ros
from uvs.ros.messages import load
from uvs.errors import NoTask
from uvs.ros.task import wait_for_task
from uvs.ros.wam_client import DriverFault, StaleData, WamClient, move_time

rospy = import_ros("rospy")
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import String

ns, pid, stale_after, rate = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
out = {}

# 1. the velocity stream ends once the (frozen) node's joint states are stale
arm = WamClient(wam7(), (0, 1, 3), namespace=ns, stale_after=stale_after, rate=rate,
                connect_timeout=30, node_name="safety_probe")
sent, publish = [], arm._pub.publish
arm._pub.publish = lambda msg: (sent.append((time.monotonic(), list(msg.velocities))), publish(msg))
arm.command_velocity(np.array([0.05, 0.0, 0.0]))
time.sleep(0.5)
os.kill(pid, signal.SIGSTOP)  # the test continues it
frozen = time.monotonic()
time.sleep(3 * stale_after + 0.5)
last_nonzero = max(t for t, v in sent if any(v))
out["stream"] = {
    "frozen": frozen, "last_state": arm._states.reading.arrived, "last_nonzero": last_nonzero,
    "after": [v for t, v in sent if t > last_nonzero],
}
try:
    arm.command_velocity(np.array([0.05, 0.0, 0.0]))
except StaleData as exc:
    out["stream"]["refused"] = str(exc)

# 2. a fake wam_node whose joint_move hangs, then answers but never moves the arm
srvs = load("wam_srvs")
hang, release = threading.Event(), threading.Event()
def on_move(req):
    if hang.is_set():
        release.wait(30)
    return srvs.JointMoveResponse()
rospy.Service("/hung/joint_move", srvs.JointMove, on_move)
rospy.Subscriber("/hung/jnt_vel_cmd", load("wam_msgs").RTJointVel, lambda _msg: None)
states = rospy.Publisher("/hung/joint_states", JointState, queue_size=1)
home = list(np.clip(wam7().home, wam7().lower, wam7().upper))
message = {"position": home}
def pump():
    while not rospy.is_shutdown():
        states.publish(JointState(position=message["position"], velocity=[0.0] * 7))
        time.sleep(0.01)
threading.Thread(target=pump, daemon=True).start()
fake = WamClient(wam7(), (0, 1, 3), namespace="/hung", stale_after=stale_after,
                 service_timeout=0.5, connect_timeout=30, node_name=None)
goal = fake.joint_positions() + np.array([0.1, 0.0, 0.0])
def timed_move(case):
    start = time.monotonic()
    try:
        fake.move_to(goal)
    except DriverFault as exc:
        out[case] = {"elapsed": time.monotonic() - start, "error": str(exc)}
hang.set()
timed_move("service")
hang.clear()
release.set()
wam_client.SETTLE_MARGIN = (1.0, 0.5)  # a short wait: the fake arm never moves
timed_move("settle")
out["settle"]["expected"] = move_time(0.1) + 0.5

# 3. malformed joint states are refused: the client sees them as stale and says why
message["position"] = [float("nan")] * 7
time.sleep(stale_after + 0.3)
try:
    fake.joint_positions()
except StaleData as exc:
    out["bad_states"] = str(exc)

# 4. malformed tasks are ignored; the first valid one is taken
tasks = rospy.Publisher("/probe/task", String, queue_size=10)
def send_tasks():
    time.sleep(0.5)
    for text in ("not json", '{"regions": 3}', '{"regions": [[1, 2]], "goal": [1e999, 0]}',
                 '{"regions": [[300, 200]], "goal": [310, 210]}'):
        tasks.publish(String(data=text))
        time.sleep(0.1)
threading.Thread(target=send_tasks, daemon=True).start()
out["task"] = wait_for_task("/probe/task", timeout=20).goal.tolist()
try:
    wait_for_task("/probe/none", timeout=0.5)
except NoTask as exc:
    out["no_task"] = str(exc)

# 5. frames whose bytes do not match their size are refused
from sensor_msgs.msg import CameraInfo
from uvs.geometry import Intrinsics
from uvs.ros.camera_topics import camera_info
images = rospy.Publisher("/probe/camera/color/image_raw", Image, queue_size=1)
infos = rospy.Publisher("/probe/camera/color/camera_info", CameraInfo, queue_size=1)
intrinsics = Intrinsics(100.0, 100.0, 31.5, 23.5, 64, 48)
def send_frames():
    while not rospy.is_shutdown():
        infos.publish(camera_info(intrinsics, rospy.Time.now(), "c"))
        images.publish(Image(height=48, width=64, encoding="rgb8", step=192, data=bytes(100)))
        time.sleep(0.05)
threading.Thread(target=send_frames, daemon=True).start()
try:
    RosCamera("/probe/camera", depth=False, timeout=3.0)
except StaleFrames as exc:
    out["frames"] = str(exc)
print(json.dumps(out), flush=True)
"""


@pytest.fixture(scope="module")
def probe(
    ros_env: dict[str, str],  # noqa: F811 (the fixture)
    tmp_path_factory: pytest.TempPathFactory,
) -> Iterator[dict]:
    """The probe's findings against a kinematic wam_node that it freezes (SIGSTOP)."""
    script = tmp_path_factory.mktemp("probe") / "probe.py"
    script.write_text(PROBE)
    node = _start_node("/frozen/wam")
    try:
        done = subprocess.run(
            [sys.executable, str(script), "/frozen/wam", str(node.pid), str(STALE_AFTER)]
            + [str(RATE)],
            env={**os.environ},
            capture_output=True,
            text=True,
            timeout=180,
        )
    finally:
        os.kill(node.pid, signal.SIGCONT)
        stop_node(node)
    assert done.returncode == 0, done.stderr[-3000:]
    yield json.loads(done.stdout.strip().splitlines()[-1])


def test_velocity_stream_ends_when_joint_states_stop(probe: dict) -> None:
    """From the last joint state the client received to its last non-zero jnt_vel_cmd: at most
    the staleness limit plus one stream period; then one zero command and nothing more."""
    s = probe["stream"]
    loss_to_last = s["last_nonzero"] - s["last_state"]
    assert loss_to_last <= STALE_AFTER + 1.0 / RATE, s
    assert s["last_nonzero"] > s["frozen"]  # it streamed on until the states were stale
    assert s["after"] == [[0.0] * 7], s  # one zero, then silence
    assert "joint_states are" in s["refused"] and f"limit {STALE_AFTER} s" in s["refused"]


def test_a_hung_or_idle_wam_node_is_a_driver_fault(probe: dict) -> None:
    service, settle = probe["service"], probe["settle"]
    assert "/hung/joint_move did not answer within 0.5 s" in service["error"]
    assert 0.5 <= service["elapsed"] < 0.5 + 10.0  # bounded (generous: a loaded machine)
    assert "did not settle within" in settle["error"]
    assert settle["expected"] <= settle["elapsed"] < settle["expected"] + 10.0


def test_malformed_messages_are_refused_and_named(probe: dict) -> None:
    assert "refused: position=" in probe["bad_states"] and "finite" in probe["bad_states"]
    assert probe["task"] == [310.0, 210.0]
    assert "no task on /probe/none within 0.5 s" in probe["no_task"]
    assert "no frames on /probe/camera/color/image_raw" in probe["frames"]
    assert "64x48 rgb8 image with step 192 and 100 bytes" in probe["frames"]


def _listening(pid: int) -> set[str]:
    """The local addresses of ``pid``'s listening TCP sockets (from /proc, IPv4 and IPv6)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    addresses = set()
    for table, width in (("tcp", 8), ("tcp6", 32)):
        for line in Path(f"/proc/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:  # 0A: LISTEN
                raw = bytes.fromhex(fields[1].split(":")[0][:width])
                addresses.add(_address(raw))
    return addresses


def _address(raw: bytes) -> str:
    import ipaddress

    if len(raw) == 4:
        return str(ipaddress.IPv4Address(raw[::-1]))
    words = b"".join(raw[i : i + 4][::-1] for i in range(0, 16, 4))
    return str(ipaddress.IPv6Address(words))


def test_cli_nodes_listen_on_loopback_by_default(ros_env: dict[str, str]) -> None:  # noqa: F811
    """sim-wam and servo started without ROS_IP / ROS_HOSTNAME bind and advertise 127.0.0.1."""
    rosgraph = import_ros("rosgraph")
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_IP", "ROS_HOSTNAME")}
    node = subprocess.Popen(
        [sys.executable, "-m", "uvs.cli.main", "ros", "sim-wam", "--physics", "kinematic"]
        + ["--namespace", "/lo/wam"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.STDOUT,
    )
    servo = subprocess.Popen(  # no camera on /lo/camera: it waits for frames
        [sys.executable, "-m", "uvs.cli.main", "ros", "servo", "--no-depth"]
        + ["--namespace", "/lo/wam", "--camera-namespace", "/lo/camera"]
        + ["--region", "300", "200", "--target", "310", "210", "--connect-timeout", "60"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.STDOUT,
    )
    master = rosgraph.Master("/loopback_test", master_uri=ros_env["ROS_MASTER_URI"])
    try:
        uris = {}
        deadline = time.monotonic() + 90
        while len(uris) < 2 and time.monotonic() < deadline:
            for name in ("/wam_node", "/uvs_servo"):
                try:
                    uris[name] = master.lookupNode(name)
                except rosgraph.MasterError:
                    pass
            time.sleep(0.2)
        assert set(uris) == {"/wam_node", "/uvs_servo"}, uris
        for process in (node, servo):
            listening = _listening(process.pid)
            assert len(listening) >= 1 and listening <= {"127.0.0.1"}, listening
        assert all(uri.startswith("http://127.0.0.1:") for uri in uris.values()), uris
    finally:
        stop_node(servo)
        stop_node(node)


def test_images_honour_step_and_byte_order() -> None:
    from sensor_msgs.msg import Image

    from uvs.ros.inputs import Refused, image

    mm = np.arange(12, dtype=np.uint16).reshape(3, 4) * 1000
    padded = np.zeros((3, 10), np.uint16)  # 12 bytes of padding per row
    padded[:, :4] = mm
    big = Image(height=3, width=4, encoding="16UC1", is_bigendian=1, step=20)
    big.data = padded.astype(">u2").tobytes()
    assert np.array_equal(image(big, ("16UC1",)), mm)
    for bad in (
        Image(height=3, width=4, encoding="16UC1", step=6, data=bytes(18)),  # step < row
        Image(height=3, width=4, encoding="16UC1", step=8, data=bytes(23)),
        Image(height=3, width=4, encoding="mono8", step=4, data=bytes(12)),
        Image(height=0, width=4, encoding="rgb8", step=12, data=b""),
    ):
        with pytest.raises(Refused):
            image(bad, ("16UC1", "rgb8"))


def test_tasks_and_addresses_are_checked() -> None:
    from uvs.errors import ParameterError
    from uvs.features.task_topic import parse_task
    from uvs.ros.env import check_address

    for text in ("", "[]", "{}", '{"regions": [[1]], "goal": [1, 2]}', "[" * 5000, "x" * 10**6):
        with pytest.raises(ValueError, match="task"):
            parse_task(text)
    assert parse_task('{"regions": [[1, 2]], "goal": [3, 4]}').goal.tolist() == [3.0, 4.0]
    for good in ("127.0.0.1", "192.168.1.20", "wam-pc.lab", "::1"):
        assert check_address(good) == good
    for bad in ("", "0.0.0.0", "::", "224.0.0.1", "a b", "http://x", "1.2.3.4.5", "host:11311"):
        with pytest.raises(ParameterError, match="address"):
            check_address(bad)


def test_settle_time_is_the_node_trapezoid() -> None:
    """The client's move time equals the simulated node's trapezoid (libbarrett's moveTo)."""
    from uvs.ros.wam_client import MOVE_ACCEL, MOVE_SPEED, SETTLE_CAP, move_time, settle_timeout
    from uvs.sim.base import Trapezoid

    for distance in (0.0, 0.1, 0.5, 2.0):
        goal = np.array([distance, 0.0])
        trapezoid = Trapezoid(np.zeros(2), goal, MOVE_SPEED, MOVE_ACCEL)
        assert move_time(distance) == pytest.approx(trapezoid.duration)
        assert settle_timeout(distance) > move_time(distance)
    assert settle_timeout(1000.0) == SETTLE_CAP
