"""ROS 1 integration: a real rosmaster on loopback, the simulated wam_node, the WAM client."""

from __future__ import annotations

import hashlib
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from conftest import missing_dependency

from uvs.ros.env import RosUnavailable, check_master, import_ros

try:
    import_ros("rospy")
    import_ros("genpy")
    MASTER = subprocess.run(["which", "rosmaster"], capture_output=True).returncode == 0
except RosUnavailable as exc:  # pragma: no cover - depends on the machine
    missing_dependency(f"ROS 1: {exc}")
if not MASTER:  # pragma: no cover
    missing_dependency("rosmaster (Debian python3-rosmaster)")

pytestmark = pytest.mark.ros
PHYSICS = ("kinematic", "mujoco")
STARTUP = 90.0  # s: a bound on a node's start (imports, MuJoCo), not an expectation of speed
# Tolerances of the MuJoCo WAM (PID-held joints, a velocity loop with a filter) and of the exact
# kinematic arm
# (still: drift of a held joint, locked: locked joints' deviation, travel: extra travel while
# the hold engages), in rad.
SLACK = {"kinematic": (1e-6, 1e-6, 0.0), "mujoco": (1e-4, 5e-3, 0.01)}
DELIVERY = 0.1  # s: a message may reach the node this late on a loaded machine
SETTLE_TIMEOUT = 20.0  # s of wall time: generous, a loaded machine slows the simulated node
# Flags for the end-to-end runs that are about reaching, not about the watchdogs: on a loaded
# 2-core machine (other tests, Xvfb, the MuJoCo node) the processes can stall past the default
# data-age and frozen-feature limits, and a tracker that skips frames re-detects a lost target
# on fewer of the frames the simulation renders while the servo waits.
LOADED = [
    *("--set", "safety.stale_after=2", "--set", "safety.frozen_after=4"),
    *("--set", "servo.lost_wait=6"),
]
# a reach whose test reads no video records none (the video is ~30 % of a tracked run's CPU)
NO_VIDEO = ["--set", "recording.video=false"]
RUN_TIMEOUT = 600.0  # s of wall time for a whole end-to-end reach: a bound, not an expectation


def _settled(client, timeout: float = SETTLE_TIMEOUT) -> np.ndarray:
    """The joint positions once the arm has come to rest (measured speed below 1 mrad/s for
    0.2 s): a hold is judged on the settled arm, whatever the node's pace."""
    deadline, still_since = time.monotonic() + timeout, None
    while time.monotonic() < deadline:
        with client._lock:
            q, qdot = client._states.reading.q, client._states.reading.qdot
        if np.linalg.norm(qdot) < 1e-3:
            still_since = still_since or time.monotonic()
            if time.monotonic() - still_since >= 0.2:
                return q.copy()
        else:
            still_since = None
        time.sleep(0.01)
    raise AssertionError(f"the arm did not come to rest within {timeout} s")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_port(port: int, timeout: float = 15.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            check_master(f"http://127.0.0.1:{port}", timeout=0.2)
            return
        except RosUnavailable:
            time.sleep(0.1)
    raise RuntimeError(f"rosmaster did not open port {port}")


@pytest.fixture(scope="module")
def ros_env(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """A rosmaster of our own on 127.0.0.1 and a free port; stopped by PID afterwards."""
    home = tmp_path_factory.mktemp("ros_home")
    port = _free_port()
    env = {
        "ROS_MASTER_URI": f"http://127.0.0.1:{port}",
        "ROS_IP": "127.0.0.1",
        "ROS_HOSTNAME": "127.0.0.1",
        "ROS_HOME": str(home),
        "ROS_LOG_DIR": str(home / "log"),
        "XDG_CACHE_HOME": str(home / "cache"),
    }
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    master = subprocess.Popen(
        ["rosmaster", "--core", "-p", str(port)],
        env={**os.environ},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        _wait_port(port)
        yield env
    finally:
        master.terminate()
        master.wait(timeout=10)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _start_node(
    namespace: str, physics: str = "kinematic", *extra: str, sim_time: bool = False
) -> subprocess.Popen:
    """A simulated wam_node on ``namespace``, named after it: a second node of one name would make
    the master shut the first down. Without ``sim_time`` it publishes no /clock (several nodes
    share this master) and stamps on the wall clock."""
    name = "sim_" + namespace.strip("/").replace("/", "_")
    return subprocess.Popen(
        [sys.executable, "-m", "uvs.cli.main", "ros", "sim-wam", "--namespace", namespace]
        + ["--node-name", name, "--physics", physics, *extra]
        + ([] if sim_time else ["--no-sim-time"]),
        env={**os.environ},
        stdout=subprocess.DEVNULL,  # never read: a pipe could fill and block the node
        stderr=subprocess.STDOUT,
    )


def stop_node(proc: subprocess.Popen, timeout: float = 10.0) -> None:
    """Ctrl-C a node process; killed if it has not ended within ``timeout``."""
    if proc.poll() is not None:
        return
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


@pytest.fixture(scope="class", params=PHYSICS)
def sim_wam(request: pytest.FixtureRequest, ros_env: dict[str, str]) -> Iterator[str]:
    """The simulated wam_node on ``/<physics>/wam`` (MuJoCo's camera on ``/mujoco/camera``)."""
    physics = request.param
    node = _start_node(f"/{physics}/wam", physics, "--camera-namespace", f"/{physics}/camera")
    yield physics
    stop_node(node)


@pytest.fixture(scope="module")
def ros_node(ros_env: dict[str, str]) -> None:
    """This process as a ROS node (once: rospy cannot re-initialise)."""
    rospy = import_ros("rospy")
    if not rospy.core.is_initialized():
        rospy.init_node("uvs_tests", anonymous=True, disable_signals=True)


@pytest.fixture(scope="class")
def client(sim_wam: str, ros_node: None):
    from uvs.robots import wam7
    from uvs.ros.wam_client import WamClient

    # these tests are about motion, not staleness (the staleness tests set their own limits):
    # a loaded machine's MuJoCo node may pause its loop longer than the default 0.5 s
    arm = WamClient(
        wam7(), (0, 1, 3), namespace=f"/{sim_wam}/wam", connect_timeout=STARTUP, stale_after=2.0
    )
    arm.physics = sim_wam
    yield arm
    arm.close()


def _ros_md5(text: str) -> str:
    return hashlib.md5(text.encode()).hexdigest()


def test_md5_sums_match_the_reference_definitions(ros_env: dict[str, str]) -> None:
    """md5 = md5 of the field list (nested types replaced by their md5; srv: request + response)."""
    from uvs.ros.messages import load

    msgs, srvs = load("wam_msgs"), load("wam_srvs")
    expected_msgs = {
        "RTJointVel": "float32[] velocities",
        "RTJointPos": "float32[] joints\nfloat32[] rate_limits",
        "RTCartVel": "float32[3] direction\nfloat32 magnitude",
        "RTCartPos": "float32[3] position\nfloat32[3] rate_limits",
    }
    for name, text in expected_msgs.items():
        assert getattr(msgs, name)._md5sum == _ros_md5(text), name
    point = _ros_md5("float64 x\nfloat64 y\nfloat64 z")
    quaternion = _ros_md5("float64 x\nfloat64 y\nfloat64 z\nfloat64 w")
    pose = _ros_md5(f"{point} position\n{quaternion} orientation")
    from geometry_msgs.msg import Pose

    assert Pose._md5sum == pose  # our rule reproduces Debian's geometry_msgs
    expected_srvs = {
        "JointMove": "float32[] joints",
        "Hold": "bool hold",
        "GravityComp": "bool gravity",
        "CartPosMove": "float32[3] position",
        "PoseMove": f"{pose} pose",
    }
    for name, request in expected_srvs.items():
        assert getattr(srvs, name)._md5sum == _ros_md5(request), name


def _stamped_state(client) -> tuple[float, np.ndarray]:
    """The next joint_states message: its stamp (the node's simulated instant) and positions."""
    from sensor_msgs.msg import JointState

    rospy = import_ros("rospy")
    msg = rospy.wait_for_message(f"{client.ns}/joint_states", JointState, timeout=SETTLE_TIMEOUT)
    return msg.header.stamp.to_sec(), np.array(msg.position)


KILLED_CLIENT = """
import sys, time, numpy as np
from uvs.robots import wam7
from uvs.ros.wam_client import WamClient
arm = WamClient(wam7(), (0, 1, 3), namespace=sys.argv[1], node_name="victim", connect_timeout=90)
arm.command_velocity(np.array([0.2, 0.0, 0.0]))
print("streaming", flush=True)
time.sleep(60)
"""


class TestClient:
    """The client against a simulated wam_node of each physics: the nodes live while these
    tests run (class-scoped), as an idle MuJoCo node still renders its camera (~0.7 of a core
    the other tests need)."""

    def test_joint_move_moves_the_arm(self, client) -> None:
        start = client.joint_positions()
        goal = start + np.array([0.15, 0.1, -0.2])
        client.move_to(goal)
        np.testing.assert_allclose(client.joint_positions(), goal, atol=2e-3)
        full = client._full_positions()
        _, locked, _ = SLACK[client.physics]
        np.testing.assert_allclose(
            np.delete(full, [0, 1, 3]), np.delete(client.locked, [0, 1, 3]), atol=locked
        )  # locked joints stay put

    def test_stop_ends_a_move_under_way(self, client) -> None:
        """stop() after a non-blocking joint_move holds the arm short of the goal
        (hold_joint_pos)."""
        start = client.joint_positions()
        client.move_to(start + np.array([0.3, 0.0, 0.0]), blocking=False)  # 1.5 s at 0.5 rad/s^2
        time.sleep(0.4)
        client.stop()
        held = _settled(client)[client.active_joints[0]]
        client.move_to(start)
        assert held - start[0] < 0.2  # without the hold it would reach +0.3

    def test_velocity_command_moves_at_the_commanded_rate(self, client) -> None:
        """0.1 rad/s of the node's (simulated) time: measured against the joint states' stamps, so
        a node that lags on a loaded machine still shows the rate."""
        t0, q0 = _stamped_state(client)
        client.command_velocity(np.array([0.0, 0.1, 0.0]))
        time.sleep(1.0)
        t1, q1 = _stamped_state(client)
        client.stop()
        moved = (q1 - q0)[list(client.active_joints)]
        # ~0.1 rad/s while streaming (first message applied as zero, a ramp of 0.01 s)
        assert 0.06 < moved[1] / (t1 - t0) < 0.13
        _, locked, _ = SLACK[client.physics]
        assert abs(moved[0]) < max(locked, 1e-3) and abs(moved[2]) < max(locked, 1e-3)

    def test_wrong_length_joint_move_is_refused(self, client) -> None:
        rospy = import_ros("rospy")
        _settled(client)  # any earlier motion has ended, whatever the node's pace
        before = client._full_positions()
        with pytest.raises(rospy.ServiceException, match="7 numbers"):
            client._joint_move([0.0, 0.0, 0.0])
        time.sleep(0.2)
        still = SLACK[client.physics][0]
        np.testing.assert_allclose(client._full_positions(), before, atol=still)

    def test_efforts_are_the_commanded_torques(self, client) -> None:
        """MuJoCo: gravity compensation holds the arm up; the kinematic arm has no torques."""
        rospy = import_ros("rospy")
        from sensor_msgs.msg import JointState

        msg = rospy.wait_for_message(f"{client.ns}/joint_states", JointState, timeout=5.0)
        assert msg.name == [f"wam_j{i}" for i in range(1, 8)] and len(msg.effort) == 7
        assert (np.max(np.abs(msg.effort)) > 1.0) == (client.physics == "mujoco")

    @pytest.mark.parametrize("sim_wam", ["mujoco"], indirect=True)
    def test_camera_topics_match_a_direct_render(self, client) -> None:
        """The sim camera's frames equal a render of the same state here (depth within its
        noise)."""
        from uvs.ros.camera_topics import RosCamera
        from uvs.runs.build import demo_world

        client.stop()
        time.sleep(0.3)  # at rest, so the frame and the joint states show the same state
        frame = RosCamera("/mujoco/camera", timeout=20.0).read()
        direct, _ = demo_world(0)  # the node's world: same scene, cube and target ball
        try:
            direct.arm.data.qpos[:] = client._full_positions()
            expected = direct.camera("center").read()
        finally:
            direct.close()
        assert frame.intrinsics == expected.intrinsics and frame.rgb.shape == (480, 640, 3)
        assert np.abs(frame.rgb.astype(int) - expected.rgb).mean() < 1.0
        valid = np.isfinite(frame.depth) & np.isfinite(expected.depth)
        assert valid.mean() > 0.2  # the floor and the arm; the background is out of range
        assert (np.isfinite(frame.depth) == np.isfinite(expected.depth)).mean() > 0.98
        # two draws of noise 1 mm x z^2 (median |difference| ~ 0.95 sigma) and 1 mm quantisation
        z = expected.depth[valid]
        assert np.median(np.abs(frame.depth[valid] - z) / (0.001 * z**2 + 0.001)) < 1.5

    def test_client_rejects_bad_commands(self, client) -> None:
        from uvs.errors import ParameterError

        with pytest.raises(ParameterError, match="qdot"):
            client.command_velocity(np.array([np.nan, 0.0, 0.0]))
        with pytest.raises(ParameterError, match="qdot"):
            client.command_velocity(np.array([0.1, 0.0]))
        with pytest.raises(ParameterError, match="q"):
            client.move_to(np.array([5.0, 0.0, 0.0]))

    def test_hold_false_idles_and_hold_true_holds_again(self, client) -> None:
        """hold_joint_pos(false) as wam.idle(): the MuJoCo arm, left to gravity compensation, coasts
        on when a velocity stream ends (the kinematic arm, without dynamics, stays where it is);
        hold_joint_pos(true) holds it again."""
        rospy = import_ros("rospy")
        from uvs.ros.messages import load

        msgs, srvs = load("wam_msgs"), load("wam_srvs")
        hold = rospy.ServiceProxy(f"{client.ns}/hold_joint_pos", srvs.Hold)
        velocity = rospy.Publisher(f"{client.ns}/jnt_vel_cmd", msgs.RTJointVel, queue_size=1)
        deadline = time.monotonic() + 10
        while velocity.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        start = client.joint_positions()
        for _ in range(50):  # J1 at 0.3 rad/s for 1 s
            velocity.publish(msgs.RTJointVel(velocities=[0.3] + [0.0] * 6))
            time.sleep(0.02)
        time.sleep(0.05)  # the last command is in; the stream would hold 0.3 s after it
        hold(False)
        idled = client.joint_positions()[0]
        time.sleep(1.0)
        coasted = client.joint_positions()[0] - idled
        hold(True)
        held = _settled(client)[0]
        time.sleep(0.5)
        drift = abs(client.joint_positions()[0] - held)
        client.move_to(start)
        if client.physics == "mujoco":
            assert coasted > 0.03  # ~0.13 rad: nothing holds it; friction and damping slow it
        else:
            assert abs(coasted) < 0.3 * 0.02 + 1e-9  # at most our state's age at 0.3 rad/s
        assert drift < SLACK[client.physics][0]

    def test_gravity_comp_false_lets_the_idle_mujoco_arm_fall(self, client) -> None:
        """gravity_comp(false) with hold_joint_pos(false): nothing holds the shoulder up (on MuJoCo;
        the kinematic arm has no gravity); gravity_comp(true) and hold again restore it."""
        rospy = import_ros("rospy")
        from uvs.ros.messages import load

        srvs = load("wam_srvs")
        hold = rospy.ServiceProxy(f"{client.ns}/hold_joint_pos", srvs.Hold)
        gravity = rospy.ServiceProxy(f"{client.ns}/gravity_comp", srvs.GravityComp)
        start = client.joint_positions()
        hold(False)
        time.sleep(0.5)
        compensated = np.abs(client.joint_positions() - start).max()
        gravity(False)
        time.sleep(0.5)
        fallen = np.abs(client.joint_positions() - start).max()
        gravity(True)
        hold(True)
        client.move_to(start)
        assert compensated < 0.05  # idle, compensated: it barely moves
        if client.physics == "mujoco":
            assert fallen > 0.1
        else:
            assert fallen < 1e-3  # no gravity: only the last move's settling
        np.testing.assert_allclose(client.joint_positions(), start, atol=5e-3)  # restored

    def test_killed_client_makes_the_node_hold(self, client, tmp_path: Path) -> None:
        """After the last jnt_vel_cmd the node holds within 0.3 s + one control period."""
        script = tmp_path / "victim.py"
        script.write_text(KILLED_CLIENT)
        victim = subprocess.Popen(
            [sys.executable, str(script), client.ns],
            env={**os.environ},
            stdout=subprocess.PIPE,
            text=True,
        )
        try:
            assert victim.stdout.readline().strip() == "streaming"
            time.sleep(0.6)  # moving at 0.2 rad/s
            victim.kill()
            victim.wait()
            q_kill = _stamped_state(client)[1][client.active_joints[0]]  # a state after the kill
            time.sleep(1.0)
            q_after = _settled(client)[0]
            time.sleep(0.5)
            q_later = client.joint_positions()[0]
        finally:
            victim.kill()
        # after its last message (sent <= one 50 Hz client period before the kill, and reaching the
        # node up to DELIVERY later) the arm moves 0.2 rad/s for at most 0.3 s + one 2 ms control
        # period of the node's time (MuJoCo: plus the stop from 0.2 rad/s under the position PID)
        still, _, travel = SLACK[client.physics]
        assert 0.0 <= q_after - q_kill <= 0.2 * (0.3 + 0.002 + 0.02 + DELIVERY) + travel
        assert q_after - q_kill > 0.2 * 0.15  # it kept going towards the timeout, not stopping
        assert abs(q_later - q_after) < still  # and holds


def test_stale_joint_states_stop_the_client(ros_env: dict[str, str]) -> None:
    from uvs.robots import wam7
    from uvs.ros.wam_client import StaleData, WamClient

    node = _start_node("/stale")
    try:
        arm = WamClient(
            wam7(), (1, 3), namespace="/stale", stale_after=0.3, connect_timeout=STARTUP
        )
        arm.joint_positions()
        master = import_ros("rosgraph").Master("/uvs_tests")
        assert master.lookupNode("/sim_stale")  # named as asked (beside the fixtures' nodes)
    finally:
        stop_node(node)
    time.sleep(0.5)
    with pytest.raises(StaleData, match="old"):
        arm.joint_positions()
    arm.close()


def test_a_bad_node_name_is_refused_before_anything_starts() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "uvs.cli.main", "ros", "sim-wam", "--node-name", "wam/node"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert done.returncode == 2 and "'wam/node' is invalid" in done.stderr


def test_no_master_is_a_clear_error_not_a_hang(tmp_path: Path) -> None:
    port = _free_port()
    env = {**os.environ, "ROS_MASTER_URI": f"http://127.0.0.1:{port}"}
    start = time.monotonic()
    done = subprocess.run(
        [sys.executable, "-m", "uvs.cli.main", "ros", "sim-wam"],
        env=env,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert done.returncode == 2
    assert "no ROS master" in done.stderr and time.monotonic() - start < 15


def test_depth_and_camera_info_conversions() -> None:
    from uvs.geometry import Intrinsics
    from uvs.hardware.messages import depth_metres, millimetres
    from uvs.ros.camera_topics import camera_info
    from uvs.ros.inputs import intrinsics

    depth = np.array([[0.5, np.nan], [1.2345, 70.0]], np.float32)
    mm = millimetres(depth)
    assert mm.dtype == np.uint16 and mm.tolist() == [[500, 0], [1234, 65535]]
    back = depth_metres(mm)
    assert np.isnan(back[0, 1]) and back[0, 0] == pytest.approx(0.5)
    i = Intrinsics(610.0, 611.0, 320.5, 240.5, 640, 480)
    assert intrinsics(camera_info(i, None, "cam")) == i


def test_camera_topics_round_trip(ros_node: None) -> None:
    """A frame published in realsense2_camera's names comes back equal (depth to 1 mm)."""
    from skimage import data

    from uvs.geometry import Intrinsics
    from uvs.protocols import Frame
    from uvs.ros.camera_topics import CameraPublisher, RosCamera

    rgb = np.ascontiguousarray(data.astronaut()[:480, :512])
    depth = np.linspace(0.3, 3.0, rgb.shape[0] * rgb.shape[1], dtype=np.float32).reshape(
        rgb.shape[:2]
    )
    depth[:10] = np.nan
    frame = Frame(rgb, depth, 0.0, Intrinsics(600.0, 600.0, 255.5, 239.5, 512, 480))
    publisher = CameraPublisher("/roundtrip")
    stop = False

    def pump() -> None:
        while not stop:
            publisher.publish(frame)
            time.sleep(1 / 30)

    import threading

    thread = threading.Thread(target=pump, daemon=True)
    thread.start()
    try:
        got = RosCamera("/roundtrip", timeout=10.0).read()
    finally:
        stop = True
        thread.join()
    assert np.array_equal(got.rgb, rgb) and got.intrinsics == frame.intrinsics
    assert np.array_equal(np.isnan(got.depth), np.isnan(depth))
    np.testing.assert_allclose(got.depth[10:], depth[10:], atol=0.0005 + 1e-6)


def test_stale_camera_frames_stop_the_uvs_node(ros_node: None) -> None:
    """Frames stop once the UVS node tracks them: it stops, naming the topic, and the arm holds.

    (J1 and J3: the kinematic WAM starts at home, where J2 and J4 rest on their limits.)"""
    import threading

    from geometry_msgs.msg import PointStamped
    from sensor_msgs.msg import JointState
    from skimage import data

    from uvs.geometry import Intrinsics
    from uvs.protocols import Frame
    from uvs.ros.camera_topics import CameraPublisher

    rospy = import_ros("rospy")
    rgb = np.ascontiguousarray(data.astronaut()[:480])
    frame = Frame(rgb, None, 0.0, Intrinsics(600.0, 600.0, 255.5, 239.5, 512, 480))
    publisher = CameraPublisher("/stale_frames/camera")
    publishing = threading.Event()
    publishing.set()

    def pump() -> None:
        while publishing.is_set():
            publisher.publish(frame)
            time.sleep(1 / 30)

    node = _start_node("/stale_frames/wam")
    thread = threading.Thread(target=pump, daemon=True)
    thread.start()
    servo = subprocess.Popen(
        [sys.executable, "-m", "uvs.cli.main", "ros", "servo", "--no-depth", "--stale-after", "0.3"]
        + ["--namespace", "/stale_frames/wam", "--camera-namespace", "/stale_frames/camera"]
        + ["--region", "256", "180", "--target", "300", "200", "--joints", "1", "3"],
        env={**os.environ},
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        rospy.wait_for_message("/uvs/tracked_point", PointStamped, timeout=60.0)  # tracking
        publishing.clear()  # exploring now: the next measurement finds the frames stale
        out, _ = servo.communicate(timeout=60)
        before = rospy.wait_for_message("/stale_frames/wam/joint_states", JointState, timeout=5)
        time.sleep(0.3)
        after = rospy.wait_for_message("/stale_frames/wam/joint_states", JointState, timeout=5)
    finally:
        publishing.clear()
        servo.kill()
        stop_node(node)
    assert servo.returncode == 1, out
    assert (
        "uvs ros servo: FAILED (fault while exploring: the newest frame on "
        "/stale_frames/camera/color/image_raw is" in out
    ), out
    assert "Traceback" not in out
    np.testing.assert_array_equal(before.position, after.position)  # held


def test_ros_camera_hands_every_frame_to_its_listeners_in_order(ros_node: None) -> None:
    """Every frame the publisher sends once the camera is there reaches a listener, in order
    (a listener that only queues them: uvs.features.live tracks them in a thread)."""
    from uvs.geometry import Intrinsics
    from uvs.protocols import Frame
    from uvs.ros.camera_topics import CameraPublisher, RosCamera

    publisher = CameraPublisher("/in_order")
    intrinsics = Intrinsics(100.0, 100.0, 31.5, 23.5, 64, 48)

    def frame(i: int) -> Frame:
        return Frame(np.full((48, 64, 3), i, np.uint8), None, 0.0, intrinsics)

    import threading

    connected, seen = threading.Event(), []

    def pump() -> None:  # until the camera is there, then ten numbered frames
        while not connected.is_set():
            publisher.publish(frame(0))
            time.sleep(0.05)
        for i in range(1, 11):
            publisher.publish(frame(i))
            time.sleep(0.05)

    thread = threading.Thread(target=pump, daemon=True)
    thread.start()
    camera = RosCamera("/in_order", depth=False, timeout=10.0)
    camera.listeners.append(lambda f: seen.append(int(f.rgb[0, 0, 0])))
    connected.set()
    thread.join()
    deadline = time.monotonic() + 10.0
    while seen[-1:] != [10] and time.monotonic() < deadline:
        time.sleep(0.01)
    assert [n for n in seen if n] == list(range(1, 11))
    assert camera.read().rgb[0, 0, 0] == 10  # read: the newest


def test_ros_frames_taken_long_ago_are_stale_though_they_keep_arriving(ros_node: None) -> None:
    """A frame's age is ROS time now minus its stamp, not the time since it arrived: frames
    stamped 1 s before they go out are stale however fresh their arrival."""
    import threading

    from uvs.geometry import Intrinsics
    from uvs.protocols import Frame
    from uvs.ros.camera_topics import CameraPublisher, RosCamera, StaleFrames

    publisher = CameraPublisher("/late")
    intrinsics = Intrinsics(100.0, 100.0, 31.5, 23.5, 64, 48)
    frame = Frame(np.zeros((48, 64, 3), np.uint8), None, 0.0, intrinsics)
    running = threading.Event()
    running.set()

    def pump() -> None:
        while running.is_set():
            publisher.publish(frame, time.time() - 1.0)
            time.sleep(1 / 30)

    thread = threading.Thread(target=pump)
    thread.start()
    try:
        camera = RosCamera("/late", depth=False, timeout=10.0)
        with pytest.raises(StaleFrames, match=r"is 1\.\d\d s old \(limit 0\.5 s\)"):
            camera.read()
    finally:
        running.clear()
        thread.join()


class _SlowTracker:
    """A point tracker that takes ``seconds`` per frame (a machine too slow for the frame rate)
    and notes the number each frame carries in its pixels."""

    def __init__(self, seconds: float):
        self.seconds, self.seen = seconds, []

    def initialize(self, frame, region: np.ndarray) -> None:
        self.point = np.asarray(region, float).reshape(1, 2)

    reinitialize = initialize

    def update(self, frame):
        from uvs.protocols import TrackState

        time.sleep(self.seconds)
        self.seen.append(int(frame.rgb[0, 0, 0]))
        return TrackState(self.point, self.point[0], True, 1.0)


MEASURES = 15  # measurements 0.1 s apart: the in-order tracker falls over 1 s behind long before


@pytest.mark.parametrize("backlog", [0.25, np.inf])
def test_a_tracker_slower_than_the_camera_skips_ahead(ros_node: None, backlog: float) -> None:
    """A tracker five times slower than the frames skips to newer frames (in order, never more
    than ``max_backlog`` behind) and stays current; one that must take every frame falls
    further behind with each and is lost once ``stale_after`` behind."""
    import threading

    from uvs.geometry import Intrinsics
    from uvs.protocols import FeatureLost, Frame
    from uvs.ros.camera_topics import CameraPublisher, RosCamera
    from uvs.ros.live_features import LiveFeatures

    topic = f"/slow_{'skips' if np.isfinite(backlog) else 'in_order'}"
    publisher = CameraPublisher(topic, queue=3000)
    intrinsics = Intrinsics(100.0, 100.0, 31.5, 23.5, 64, 48)
    pumping = threading.Event()
    pumping.set()

    def pump() -> None:  # numbered frames at 30 Hz
        i = 0
        while pumping.is_set():
            publisher.publish(Frame(np.full((48, 64, 3), i % 256, np.uint8), None, 0.0, intrinsics))
            i += 1
            time.sleep(1 / 30)

    thread = threading.Thread(target=pump, daemon=True)
    thread.start()
    tracker = _SlowTracker(0.15)
    try:
        # buffers the test cannot fill (here and above): a dropped frame would look like a skip
        camera = RosCamera(topic, depth=False, timeout=10.0, stale_after=1.0, buffer=3000)
        features = LiveFeatures(
            camera, tracker, depth=False, topic=topic + "/point", max_backlog=backlog
        )
        features.start(np.array([30.0, 20.0]))
        measured, lost = 0, None
        try:
            while measured < MEASURES and lost is None:
                try:
                    features.measure()
                    measured += 1
                except FeatureLost as exc:
                    lost = exc
                time.sleep(0.1)
        finally:
            features.close()
    finally:
        pumping.clear()
        thread.join()
    seen = tracker.seen
    assert np.all(np.diff(seen) % 256 > 0)  # in order
    if np.isfinite(backlog):
        assert lost is None
        assert features.skipped > 0 and max(np.diff(seen) % 256) > 1
    else:
        assert features.skipped == 0 and set(np.diff(seen) % 256) == {1}
        assert "was tracked within 1.0 s of its clock" in str(lost)


def test_sim_camera_never_skips_a_frame_of_simulated_time(ros_node: None) -> None:
    """One frame per 1/rate s of simulated time even at a rate the renderer cannot keep up
    with in real time: the simulation waits for a due frame (and runs slower)."""
    from uvs.ros.sim_mujoco import MujocoWamNode, mujoco_wam
    from uvs.runs.build import demo_world

    rate = 90.0
    sim = mujoco_wam(*demo_world(0))
    node = MujocoWamNode(sim, "/lockstep/wam", "/lockstep/camera", rate, sim_time=False)
    node.spin(duration=3.0)
    simulated = node.sim.world.clock.now()
    assert simulated > 0.2
    assert node.camera.frames in (int(simulated * rate), int(simulated * rate) + 1)
    assert node.camera.dropped == 0


# simulated time


@pytest.fixture(scope="class")
def sim_time_wam(ros_node: None) -> Iterator[str]:
    """The MuJoCo wam_node on ``/simtime/wam`` serving /clock (the graph on simulated time, for
    the nodes that start from now on; this process stays on the wall clock)."""
    from rosgraph_msgs.msg import Clock

    rospy = import_ros("rospy")
    node = _start_node(
        "/simtime/wam", "mujoco", "--camera-namespace", "/simtime/camera", sim_time=True
    )
    try:
        rospy.wait_for_message("/clock", Clock, timeout=STARTUP)  # /use_sim_time is set by then
        yield "/simtime/wam"
    finally:
        stop_node(node)
        import_ros("rosgraph").Master("/uvs_tests").setParam("/use_sim_time", False)


ROS_TIME_CLIENT = """
import json, sys
import numpy as np
from uvs.robots import wam7
from uvs.ros.wam_client import WamClient
arm = WamClient(
    wam7(), (0,), namespace=sys.argv[1], node_name="ros_time", connect_timeout=90, stale_after=2
)
start, t0 = arm.joint_positions()[0], arm.clock.now()
arm.command_velocity(np.array([0.2]))
arm.clock.sleep(2.0)
moved, elapsed = arm.joint_positions()[0] - start, arm.clock.now() - t0
arm.close()
print(json.dumps({"clock": type(arm.clock).__name__, "moved": moved, "elapsed": elapsed}))
"""


CLOCKLESS_CLIENT = """
import sys
from uvs.robots import wam7
from uvs.ros.wam_client import WamClient
WamClient(wam7(), (0,), namespace=sys.argv[1], node_name="clockless", connect_timeout=3)
"""


class TestSimulatedTime:
    """A graph on the MuJoCo node's simulated time (its node lives while these tests run)."""

    def test_clock_advances_with_the_joint_states_stamps(self, sim_time_wam: str) -> None:
        """/clock is the simulated time from 0, in control ticks; joint_states carry its
        instants."""
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState

        rospy = import_ros("rospy")
        clock, stamps = [], []
        subs = [
            rospy.Subscriber(
                "/clock", Clock, lambda m: clock.append(m.clock.to_sec()), queue_size=1000
            ),
            rospy.Subscriber(
                f"{sim_time_wam}/joint_states",
                JointState,
                lambda m: stamps.append(m.header.stamp.to_sec()),
                queue_size=1000,
            ),
        ]
        deadline = time.monotonic() + SETTLE_TIMEOUT
        while (len(clock) < 50 or len(stamps) < 50) and time.monotonic() < deadline:
            time.sleep(0.05)
        for sub in subs:
            sub.unregister()
        assert len(clock) >= 50 and len(stamps) >= 50
        assert np.all(np.diff(clock) >= 0) and clock[-1] > clock[0]
        ticks = np.array(clock + stamps) / 0.002  # every instant is a whole control tick
        np.testing.assert_allclose(ticks, np.round(ticks), atol=1e-6)
        assert clock[0] < 600.0  # simulated time since the node started, not the wall clock's
        assert set(np.round(ticks[: len(clock)])) & set(np.round(ticks[len(clock) :]))

    def test_sim_camera_frames_carry_their_simulated_instant(self, sim_time_wam: str) -> None:
        """Each frame is stamped with the simulated instant it shows (a control tick on /clock),
        one frame period after the last: none skipped, none stamped at its publication."""
        from sensor_msgs.msg import Image

        rospy = import_ros("rospy")
        stamps: list[float] = []
        sub = rospy.Subscriber(
            "/simtime/camera/color/image_raw",
            Image,
            lambda m: stamps.append(m.header.stamp.to_sec()),
            queue_size=100,
            buff_size=1 << 24,
        )
        deadline = time.monotonic() + SETTLE_TIMEOUT
        while len(stamps) < 20 and time.monotonic() < deadline:
            time.sleep(0.05)
        sub.unregister()
        assert len(stamps) >= 20
        ticks = np.array(stamps) / 0.002
        np.testing.assert_allclose(ticks, np.round(ticks), atol=1e-6)
        # the first control tick at or after each k / 30 s: one period apart, within a tick
        np.testing.assert_allclose(np.diff(stamps), 1 / 30, atol=0.002 + 1e-9)

    def test_a_client_on_ros_time_moves_the_arm_as_commanded(self, sim_time_wam: str) -> None:
        """0.2 rad/s streamed for 2 s of ROS time moves J1 up to 0.4 rad, whatever the
        simulation's pace (the issue's 0.205 rad was 2 s of wall time on a simulation at half
        speed). About motion, not staleness: states may be 2 s old (at load 10 a 0.5 s pause of
        the node stopped the client)."""
        import json

        done = subprocess.run(
            [sys.executable, "-c", ROS_TIME_CLIENT, sim_time_wam],
            env={**os.environ},
            capture_output=True,
            text=True,
            timeout=STARTUP + 60,
        )
        assert done.returncode == 0, done.stderr[-2000:]
        result = json.loads(done.stdout.splitlines()[-1])
        assert result["clock"] == "FollowedClock"  # the client follows /clock
        assert result["elapsed"] >= 2.0 - 1e-9  # (a float's rounding of t0 + 2 - t0)
        # never more than the command allows in ROS time (the wall-clock client on a slow
        # simulation measured its 2 s on the wrong clock). How close to 0.4 rad it comes depends on
        # the client being scheduled: the simulation does not wait for its messages (0.37-0.39 rad
        # on a lightly loaded machine, from the second message on through the velocity filter and
        # PID; on a loaded one the stream can reach it for a few of its 0.3 s timeouts only), so the
        # lower bound only asks that the stream reached the node: J1 moved, well beyond a held
        # joint's drift (SLACK).
        assert 0.005 < result["moved"] < 0.2 * result["elapsed"] + 0.005

    def test_a_client_on_ros_time_does_not_start_before_the_clock(self, sim_time_wam: str) -> None:
        """On simulated time ROS time is 0 until /clock reaches the client: started then, its first
        wait would end at the first /clock message (the test above once measured its 2 s from 0 and
        moved nothing). With its /clock remapped to a silent topic (joint states and the velocity
        connection there), the client refuses to start, naming the clock."""
        done = subprocess.run(
            [sys.executable, "-c", CLOCKLESS_CLIENT, sim_time_wam, "/clock:=/uvs_tests/no_clock"],
            env={**os.environ},
            capture_output=True,
            text=True,
            timeout=STARTUP + 60,
        )
        assert done.returncode != 0
        assert "StaleData: no /uvs_tests/no_clock within 3 s" in done.stderr, done.stderr[-2000:]


def test_real_time_drops_frames_instead_of_slowing_the_clock(ros_node: None) -> None:
    """With ``real_time`` a camera that is still busy does not hold the simulation: the frames
    that fell due meanwhile are dropped (each due frame published or dropped); the real-time
    factor goes out on its topic."""
    from std_msgs.msg import Float64

    from uvs.ros.sim_mujoco import MujocoWamNode, mujoco_wam
    from uvs.ros.sim_wam_node import FACTOR_TOPIC
    from uvs.runs.build import demo_world

    rospy = import_ros("rospy")
    factors = []
    sub = rospy.Subscriber(FACTOR_TOPIC, Float64, lambda m: factors.append(m.data))
    rate, hold = 90.0, 0.2  # s of simulated time the first frame's publication is held up
    sim = mujoco_wam(*demo_world(0))
    node = MujocoWamNode(
        sim, "/realtime/wam", "/realtime/camera", rate, sim_time=False, real_time=True
    )
    publish, clock = node.camera.publisher.publish, sim.world.clock

    def slow_publish(frame, stamp) -> None:
        while clock.now() < hold and not rospy.is_shutdown():
            time.sleep(0.01)
        publish(frame, stamp)

    node.camera.publisher.publish = slow_publish
    node.spin(duration=3.0)
    sub.unregister()
    simulated = clock.now()
    assert simulated > hold + 0.1
    due = int(simulated * rate)
    assert node.camera.frames + node.camera.dropped in (due, due + 1)
    assert node.camera.dropped >= int(hold * rate) - 1  # those due while the first was held
    assert factors and all(f > 0 for f in factors)


def test_the_simulated_system_runs_on_sim_time(tmp_path: Path) -> None:
    """``uvs ros up``'s master has /use_sim_time before any node starts."""
    from uvs.ros.launch import RosSystem, free_port

    with RosSystem("127.0.0.1", free_port(), tmp_path) as system:
        system.start_master()
        master = import_ros("rosgraph").Master("/uvs_tests", master_uri=system.uri)
        assert master.getParam("/use_sim_time") is True


# a client's clock on another process's simulated time


class _Stale(Exception):
    pass


def test_a_followed_clock_that_stands_still_is_a_hang_with_its_instant() -> None:
    """A clock that never advances raises once it stood still ``stalled`` s (wall), in
    ``check`` as in ``sleep``, naming the instant it stopped at."""
    from uvs.clock import FollowedClock

    for wait in ("check", "sleep"):
        clock = FollowedClock(lambda: 1.5, 0.05, _Stale)
        with pytest.raises(_Stale, match=r"stopped at 1\.500 s for over 0\.05 s"):
            deadline = time.monotonic() + 5.0
            while time.monotonic() < deadline:
                clock.check() if wait == "check" else clock.sleep(1.0)


def test_a_followed_clock_that_pauses_briefly_is_no_fault() -> None:
    """A simulation waiting for a frame to render stops its clock for a while: far within the
    bound, ``sleep`` waits it out and returns once the clock passed the seconds asked."""
    from uvs.clock import FollowedClock

    resume = time.monotonic() + 0.3

    def now() -> float:  # stands still at 0 for 0.3 s, then runs
        return max(0.0, time.monotonic() - resume)

    clock = FollowedClock(now, 30.0, _Stale)
    clock.sleep(0.05)
    assert now() >= 0.05


def test_a_dead_source_ends_a_followed_wait_at_once() -> None:
    """``alive`` (e.g. the joint states' staleness) is checked all along: a dead simulation is
    reported with its own reason, not after the clock's long stand-still bound."""
    from uvs.clock import FollowedClock

    def dead() -> None:
        raise _Stale("joint_states are 0.60 s old")

    clock = FollowedClock(lambda: 2.0, 3600.0, _Stale, alive=dead)
    with pytest.raises(_Stale, match="joint_states are"):
        clock.sleep(1.0)


class _FakeClock:
    def __init__(self) -> None:
        self.t, self.slices = 0.0, []

    def now(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        self.slices.append(seconds)
        self.t += seconds


def test_gui_run_waits_on_the_arms_clock() -> None:
    """The GUI's waits are the arm's clock's (simulated time under /clock), in slices between
    which the newest tracked frame is shown."""
    from uvs.interface.gui_run import SHOW, GuiRun

    class Features:
        looks = 0

        def latest(self, _newer_than, timeout):
            assert timeout == 0.0  # never waits on the wall clock
            Features.looks += 1

    clock = _FakeClock()
    run = GuiRun(object(), Features(), np.zeros(2), clock)
    run.sleep(1.0)
    assert run.now() == clock.now() == pytest.approx(1.0)
    assert max(clock.slices) <= SHOW and Features.looks == len(clock.slices)
