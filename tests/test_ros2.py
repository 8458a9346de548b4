"""ROS 2 on a real rclpy graph (loopback, a private domain): the ros2_control arm client against
the simulated controllers, the camera client on the simulated RealSense, and ``uvs ros2 up``."""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from conftest import missing_dependency, require
from cpu_load import cpu_hogs
from ros2_graph import private_graph, wait

try:
    import rclpy  # noqa: F401
    from sensor_msgs.msg import Image, JointState
except ImportError as exc:  # pragma: no cover - depends on the machine
    missing_dependency(f"ROS 2 wheels ({exc}); pip install 'uvs-servo[ros2]'")

from uvs.clock import SimClock
from uvs.geometry import Intrinsics
from uvs.protocols import Frame, TrackState
from uvs.robots import ActiveSubset, robot
from uvs.ros2 import inputs
from uvs.ros2.arm import Ros2Arm, StaleData
from uvs.ros2.controllers import preset
from uvs.ros2.env import Graph, loopback_environment
from uvs.ros2.sim import SimControl
from uvs.sim.geometric import SimArm

WAM = robot("wam7")


@pytest.fixture(scope="module")
def graph() -> Iterator[Graph]:
    with private_graph() as graph:
        yield graph


def test_every_socket_is_on_loopback(graph: Graph) -> None:
    """The Fast DDS profile binds this process' UDP sockets to 127.0.0.1 only (no multicast)."""
    graph.node("probe")
    inodes = set()
    for fd in os.listdir("/proc/self/fd"):
        try:
            target = os.readlink(f"/proc/self/fd/{fd}")
        except FileNotFoundError:  # closed meanwhile (the listing's own)
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    ours = []
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[9] in inodes:
                ours.append(fields[1].split(":")[0])
    assert ours and set(ours) == {"0100007F"}, ours  # 127.0.0.1, little-endian hex
    env = loopback_environment(5)
    assert (
        env["ROS_DOMAIN_ID"] == "5"
        and "127.0.0.1" in Path(env["FASTDDS_DEFAULT_PROFILES_FILE"]).read_text()
    )


def test_shared_memory_holds_camera_images(graph: Graph) -> None:
    """The profile's shared memory segment (mapped by this process) holds several 640x480
    colour and depth pairs, so images go by shared memory, not in 64 KB datagrams; and user data
    is not pinned to UDP locators."""
    from uvs.ros2.env import PROFILE

    graph.node("shm_probe")
    segments = []
    for line in Path("/proc/self/maps").read_text().splitlines():
        if "/dev/shm/fastdds_" in line and "port" not in line:
            start, end = (int(x, 16) for x in line.split()[0].split("-"))
            segments.append(end - start)
    pair = 640 * 480 * 3 + 640 * 480 * 2
    assert segments and max(segments) >= 8 * pair, segments
    assert "defaultUnicastLocatorList" not in PROFILE


def test_joint_states_are_picked_by_name_in_any_order() -> None:
    msg = JointState(name=["c", "a", "b"], position=[3.0, 1.0, 2.0], velocity=[])
    q, qdot = inputs.joint_state(msg, ["a", "b", "c"])
    assert q.tolist() == [1.0, 2.0, 3.0] and qdot is None
    msg.velocity = [30.0, 10.0, 20.0]
    assert inputs.joint_state(msg, ["b"])[1].tolist() == [20.0]
    for bad, reason in [
        (JointState(name=["a", "b"], position=[1.0, 2.0]), "no joint c"),
        (JointState(name=["a", "b", "c"], position=[1.0, float("nan"), 3.0]), "position"),
        (JointState(name=["a", "b", "c"], position=[1.0, 2.0]), "position"),
        (JointState(name=["a", "a", "c"], position=[1.0, 2.0, 3.0]), "twice"),
    ]:
        with pytest.raises(inputs.Refused, match=reason):
            inputs.joint_state(bad, ["a", "b", "c"])


def test_images_are_decoded_and_bad_ones_refused() -> None:
    depth = np.array([[0, 1500], [65535, 20]], np.uint16)
    padded = np.zeros((2, 6), np.uint8)  # 2 bytes of row padding
    padded[:, :4] = depth.view(np.uint8)
    msg = Image(height=2, width=2, encoding="16UC1", step=6, data=padded.tobytes())
    metres = inputs.depth_metres(inputs.image(msg, ("16UC1",)))
    assert np.isnan(metres[0, 0]) and metres[0, 1] == pytest.approx(1.5)
    assert metres.dtype == np.float32 and metres[1, 1] == pytest.approx(0.02)
    msg.data = padded.tobytes()[:-1]
    with pytest.raises(inputs.Refused, match="bytes"):
        inputs.image(msg, ("16UC1",))
    with pytest.raises(inputs.Refused, match="encoding"):
        inputs.image(msg, ("rgb8",))


def test_a_polled_subscription_takes_the_newest_message_with_its_arrival(graph: Graph) -> None:
    """Only the newest message is kept; its arrival is its reception, not the take; a message
    is taken once."""
    from uvs.ros2.polled import Polled

    sender = graph.node("polled_sender").create_publisher(JointState, "/polled", 10)
    polled = Polled(graph.node("polled_reader"), JointState, "/polled")
    try:
        assert wait(lambda: sender.get_subscription_count() == 1, 5.0)
        before = time.monotonic()
        for i in range(5):
            sender.publish(JointState(name=[str(i)]))
        time.sleep(1.0)  # delivered meanwhile (loopback)
        taking = time.monotonic()
        msg, arrived = polled.take()
        assert msg.name == ["4"]
        assert before - 0.01 < arrived < taking - 0.5
        assert polled.take() is None
    finally:
        polled.close()


def test_camera_client_gets_the_simulated_realsense(graph: Graph) -> None:
    """Frames of the simulated RealSense arrive whole: RGB, depth in metres aligned (NaN where
    invalid, as a direct render of the same state), intrinsics from camera_info, newer stamps."""
    require("mujoco")
    from uvs.ros2.camera import Ros2Camera
    from uvs.ros2.sim_mujoco import MujocoSystem
    from uvs.runs.build import demo_world

    world, task = demo_world(0)
    system = MujocoSystem(graph.node("sim_realsense"), world, task, preset("wam7"))
    published = []
    system.control.on_frame.append(published.append)
    system.start()
    camera = None
    try:
        camera = Ros2Camera(graph.node("uvs_camera"), timeout=30.0)
        first = camera.read()
        second = camera.next_frame(first.stamp, 5.0)
        assert second is not None and second.stamp > first.stamp
        sent = published[-1]
        got = camera.next_frame(second.stamp, 5.0) or second
    finally:
        if camera is not None:
            camera.close()
        system.close()
    assert got.intrinsics == world.pinholes["center"].intrinsics
    assert got.rgb.shape == (480, 640, 3) and got.rgb.dtype == np.uint8
    assert got.depth.dtype == np.float32 and got.depth.shape == (480, 640)
    # the arm is at rest: every frame shows the same scene (depth within 1 mm quantisation
    # plus two draws of the sensor noise)
    assert np.abs(got.rgb.astype(int) - sent.rgb).mean() < 1.0
    valid = np.isfinite(got.depth) & np.isfinite(sent.depth)
    assert valid.mean() > 0.2 and (np.isfinite(got.depth) == np.isfinite(sent.depth)).mean() > 0.98
    z = sent.depth[valid]
    assert np.median(np.abs(got.depth[valid] - z) / (0.001 * z**2 + 0.001)) < 2.0


class _Numbered:
    """Frames numbered n (in two pixels) and a tracker whose point on frame n is (n % 60,
    n // 60), taking ``seconds`` per frame; it notes each n it sees."""

    intrinsics = Intrinsics(100.0, 100.0, 31.5, 23.5, 64, 48)

    def __init__(self, seconds: float = 0.0):
        self.seconds, self.seen = seconds, []

    def frame(self, n: int) -> Frame:
        rgb = np.zeros((48, 64, 3), np.uint8)
        rgb[0, 0, :2] = n % 256, n // 256
        return Frame(rgb, None, 0.0, self.intrinsics)

    @staticmethod
    def number(rgb: np.ndarray) -> int:
        return int(rgb[0, 0, 0]) + 256 * int(rgb[0, 0, 1])

    def initialize(self, frame: Frame, region: np.ndarray) -> None:
        pass

    reinitialize = initialize

    def update(self, frame: Frame) -> TrackState:
        time.sleep(self.seconds)
        n = self.number(frame.rgb)
        self.seen.append(n)
        point = np.array([[n % 60, n // 60]], float)
        return TrackState(point, point[0], True, 1.0)


def _pump(publisher, numbered: _Numbered, stamps: dict, running: threading.Event) -> None:
    """Numbered frames at 30 Hz while ``running``; ``stamps[n]`` is frame n's stamp."""
    n = 0
    while running.is_set():
        n += 1
        stamps[n] = publisher.publish(numbered.frame(n))
        time.sleep(1 / 30)


def test_a_best_effort_camera_is_tracked_in_order_and_measured_after_the_call(graph: Graph) -> None:
    """A best-effort publisher (SENSOR_DATA, as realsense2_camera may be) is heard; with two busy
    processes beside it, a tracker slower than the camera takes the frames in order, every
    measurement comes from a frame stamped after it was asked for, and the report's counts add
    up."""
    from uvs.features.live import LiveFeatures
    from uvs.ros2.camera import CameraPublisher, Ros2Camera

    publisher = CameraPublisher(
        graph.node("best_effort_camera"), "/best", reliability="best_effort"
    )
    numbered, stamps, running = _Numbered(0.05), {}, threading.Event()
    running.set()
    thread = threading.Thread(target=_pump, args=(publisher, numbered, stamps, running))
    camera = features = None
    measured = []
    with cpu_hogs():
        thread.start()
        try:
            camera = Ros2Camera(graph.node("best_effort_uvs"), "/best", depth=False, timeout=10.0)
            features = LiveFeatures(camera, numbered, depth=False)
            features.start(np.array([1.0, 1.0]))
            for _ in range(20):
                called = camera.now()
                u, v = features.measure()
                measured.append((called, stamps[int(u + 60 * v)]))
                time.sleep(0.05)
        finally:
            running.clear()
            thread.join()
            if features is not None:
                features.close()
            if camera is not None:
                camera.close()
    assert all(stamp > called for called, stamp in measured), measured
    assert np.all(np.diff(numbered.seen) > 0)  # in order
    report = features.report()
    received, tracked = report["frames_received"], report["frames_tracked"]
    assert tracked == len(numbered.seen) - 1  # the first: the one the tracker started on
    assert received >= tracked + report["frames_skipped"]  # and those queued at the close
    assert 0 < report["lag_median"] <= report["lag_max"]


def test_frames_taken_long_ago_are_stale_though_they_keep_arriving(graph: Graph) -> None:
    """A frame's age is the node clock's now minus its stamp, not the time since it arrived:
    frames stamped 1 s before they go out are stale however fresh their arrival."""
    from uvs.features.live import StaleFrames
    from uvs.ros2.camera import CameraPublisher, Ros2Camera

    publisher = CameraPublisher(graph.node("late_camera"), "/late")
    numbered, running = _Numbered(), threading.Event()
    running.set()

    def pump() -> None:
        while running.is_set():
            publisher.publish(numbered.frame(1), time.time() - 1.0)
            time.sleep(1 / 30)

    thread = threading.Thread(target=pump)
    thread.start()
    try:
        camera = Ros2Camera(graph.node("late_uvs"), "/late", depth=False, timeout=10.0)
        try:
            with pytest.raises(StaleFrames, match=r"is 1\.\d\d s old \(limit 0\.5 s\)"):
                camera.read()
        finally:
            camera.close()
    finally:
        running.clear()
        thread.join()


def test_a_dead_camera_is_stale_within_the_limit_and_a_period_of_its_last_stamp(
    graph: Graph,
) -> None:
    """Frames stop: with two busy processes beside it, a measurement every 0.1 s (the control
    period) raises StaleFrames between ``stale_after`` and ``stale_after`` + one period after
    the last frame's stamp, on the node's clock."""
    from uvs.features.live import LiveFeatures, StaleFrames
    from uvs.ros2.camera import CameraPublisher, Ros2Camera

    period = 0.1
    publisher = CameraPublisher(graph.node("dying_camera"), "/dying")
    numbered, stamps, running = _Numbered(), {}, threading.Event()
    running.set()
    thread = threading.Thread(target=_pump, args=(publisher, numbered, stamps, running))
    camera = features = None
    with cpu_hogs():
        thread.start()
        try:
            camera = Ros2Camera(graph.node("dying_uvs"), "/dying", depth=False, timeout=10.0)
            features = LiveFeatures(camera, numbered, depth=False)
            features.start(np.array([1.0, 1.0]))
            features.measure()
            running.clear()  # the camera dies
            thread.join()
            with pytest.raises(StaleFrames, match="limit 0.5 s") as stale:
                while True:
                    features.measure()
                    time.sleep(period)
            failed = camera.now()
        finally:
            running.clear()
            thread.join()
            if features is not None:
                features.close()
            if camera is not None:
                camera.close()
    last = stamps[max(stamps)]
    assert camera.stale_after <= failed - last <= camera.stale_after + period, str(stale.value)


@pytest.mark.slow
def test_uvs_ros2_up_reaches(tmp_path: Path) -> None:
    """The simulated system in its own process and the UVS node, on loopback in a private
    domain: the servo reaches, and the sim is stopped."""
    require("mujoco")
    done = subprocess.run(
        # on a loaded 2-core machine the sim (software rendering) runs slower than real time
        # and pauses: frames may be that late, and the features move slower than the
        # wall-clock commands say
        [sys.executable, "-m", "uvs.cli.ros2", "up", "--stale-after", "2"]
        + ["--set", "safety.frozen_after=4", "--logs", str(tmp_path / "sim.log")],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")},
    )
    assert done.returncode == 0, done.stdout + done.stderr + (tmp_path / "sim.log").read_text()
    assert "reached" in done.stdout and "sim exited (0)" in done.stdout, done.stdout


# run folders and overlay


def test_uvs_log_records_go_through_the_node_logger(graph: Graph) -> None:
    """uvs's log records reach /rosout from the node, at their level (one call site may log at
    several: rclpy refuses that of its own callers), and only there (not the root's handlers
    too) until undone."""
    from rcl_interfaces.msg import Log

    from uvs.ros2.node import log_to_node

    heard = []
    graph.node("rosout_probe").create_subscription(Log, "/rosout", heard.append, 100)
    undo = log_to_node(graph.node("uvs_talker"))
    logger = logging.getLogger("uvs.talk")
    try:
        assert not logging.getLogger("uvs").propagate
        assert wait(
            lambda: logger.warning("hello rosout") or any(m.name == "uvs_talker" for m in heard),
            10.0,
            0.1,
        )
        for level in (logging.ERROR, logging.CRITICAL):
            logger.log(level, "at %d", level)
        assert wait(lambda: any(m.msg == "uvs.talk: at 50" for m in heard), 10.0)
    finally:
        undo()
    talked = [(m.level, m.msg) for m in heard if m.name == "uvs_talker"]
    assert talked[0] == (Log.WARN, "uvs.talk: hello rosout")
    assert talked[-2:] == [(Log.ERROR, "uvs.talk: at 40"), (Log.FATAL, "uvs.talk: at 50")]
    assert logging.getLogger("uvs").propagate and not logging.getLogger("uvs").handlers


@pytest.mark.slow
def test_uvs_ros2_servo_records_its_run_folder_and_publishes_the_overlay(
    graph: Graph, tmp_path: Path
) -> None:
    """``uvs ros2 servo --out`` on the simulated system (on its /clock: a loaded machine renders
    it slower than real time; trajectories to the active trajectory controller): the run folder
    agrees with the run (a step budget of 3), the overlay arrives as images of the camera's
    size, the status topic ends with the outcome, and no traceback is printed at shutdown."""
    require("mujoco")
    from std_msgs.msg import String

    from uvs.ros2.sim_mujoco import MujocoSystem
    from uvs.ros2.task import latched
    from uvs.runs.build import demo_world

    world, task = demo_world(0)
    size = world.pinholes["center"].intrinsics
    system = MujocoSystem(graph.node("sim_for_servo"), world, task, preset("wam7"), sim_time=True)
    overlays, statuses = [], []
    probe = graph.node("overlay_probe")
    probe.create_subscription(Image, "/uvs/overlay/image_raw", overlays.append, 10)
    probe.create_subscription(
        String, "/uvs_servo/status", lambda m: statuses.append(json.loads(m.data)), latched()
    )
    out = tmp_path / "runs"
    system.start()
    try:
        done = subprocess.run(
            [sys.executable, "-m", "uvs.cli.ros2", "servo", "--out", str(out), "--max-steps", "3"]
            + ["--domain", str(graph.context.get_domain_id()), "--sim-time"]
            + ["--mode", "position"],  # moves end on ROS time; a slow sim slows them
            capture_output=True,
            text=True,
            timeout=300,
            env={**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")},
        )
    finally:
        system.close()
    (folder,) = out.iterdir()
    assert f"run folder: {folder}" in done.stdout, done.stdout + done.stderr
    assert "Traceback" not in done.stderr, done.stderr
    assert folder.name.startswith("ros2-servo-seed0-")
    summary = json.loads((folder / "summary.json").read_text())
    steps = [json.loads(line) for line in (folder / "steps.jsonl").read_text().splitlines()]
    assert summary["world"] == "ros2" and (done.returncode == 0) == summary["success"]
    assert summary["steps"] == len(steps) <= 3
    assert [s["step"] for s in steps] == list(range(1, len(steps) + 1))
    assert summary["outcome"] in ("step_budget", "reached"), summary["reason"]
    assert summary["final_error_px"] == pytest.approx(steps[-1]["image_error"])
    for name in ("run.mp4", "error.png", "camera_0.png"):
        assert name in summary["files"] and (folder / name).stat().st_size > 0, name
    assert overlays, "no overlay image"
    image = overlays[-1]
    assert (image.encoding, image.width, image.height) == ("rgb8", size.width, size.height)
    assert len(image.data) == size.width * size.height * 3
    assert wait(lambda: statuses and statuses[-1]["phase"] == "ended", 5.0), statuses
    phases = [s["phase"] for s in statuses]
    assert phases[0] == "connecting" and "exploring" in phases, phases
    end = statuses[-1]
    assert (end["outcome"], end["step"]) == (summary["outcome"], summary["steps"])
    assert end["error"] == pytest.approx(summary["final_error_px"], abs=1e-3)


def test_threads_left_are_daemons() -> None:
    assert all(t.daemon for t in threading.enumerate() if t is not threading.main_thread())


# simulated time


def test_sim_time_clock_stamps_and_a_client_on_ros_time(graph: Graph) -> None:
    """With ``sim_time`` the sim publishes /clock (control ticks from 0) and stamps its joint
    states with it; a client on ``use_sim_time`` streams 0.2 rad/s for 2 s of ROS time and the
    arm moves 0.4 rad; the real-time factor goes out on its topic."""
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64

    from uvs.clock import FollowedClock
    from uvs.ros2.sim import FACTOR_TOPIC, latched

    home = np.clip(WAM.home, WAM.lower, WAM.upper)
    sim_arm = SimArm(ActiveSubset(WAM, range(WAM.dof), locked=home), home, SimClock())
    sim = SimControl(
        graph.node("sim_time_control"), sim_arm, preset("wam7"), active="velocity", sim_time=True
    )
    clients = Graph(use_sim_time=True)  # the fixture's domain; every node on use_sim_time
    node = clients.node("sim_time_client")
    clock, stamps, factors = [], [], []
    node.create_subscription(Clock, "/clock", lambda m: clock.append(m.clock), 1000)
    node.create_subscription(
        JointState, "/joint_states", lambda m: stamps.append(m.header.stamp), 1000
    )
    node.create_subscription(Float64, FACTOR_TOPIC, lambda m: factors.append(m.data), latched())
    sim.start()
    try:
        arm = Ros2Arm(node, WAM, (0,), preset("wam7"), interface="velocity", connect_timeout=10.0)
        assert isinstance(arm.clock, FollowedClock)
        assert wait(lambda: arm.clock.now() > 0.1, 10.0)  # the node's clock follows /clock
        start, t0 = arm.joint_positions()[0], arm.clock.now()
        arm.command_velocity(np.array([0.2]))
        arm.clock.sleep(2.0)
        moved, elapsed = arm.joint_positions()[0] - start, arm.clock.now() - t0
        arm.close()
        assert wait(lambda: factors, 5.0)
    finally:
        sim.close()
        clients.close()
    # at least 2 s of ROS time (a float's rounding of t0 + 2 - t0); a loaded machine wakes the
    # client late, which adds ROS time (36 ms seen beside a bench), never half a second
    assert 2.0 - 1e-9 <= elapsed < 2.5
    # the kinematic arm follows the command from its arrival: a few ms of message latency
    assert 0.2 * (elapsed - 0.05) < moved <= 0.2 * elapsed + 1e-3
    seconds = np.array([t.sec + t.nanosec * 1e-9 for t in clock + stamps])
    ticks = seconds / sim.clock.period  # every instant is a whole control tick from 0
    np.testing.assert_allclose(ticks, np.round(ticks), atol=1e-6)
    assert seconds.max() < 600.0 and factors[-1] > 0


def test_a_client_on_ros_time_does_not_start_before_the_clock(graph: Graph) -> None:
    """Joint states but no /clock: a client on ``use_sim_time`` would measure its waits from ROS
    time 0, so it does not start, and it names the clock."""
    home = np.clip(WAM.home, WAM.lower, WAM.upper)
    sim_arm = SimArm(ActiveSubset(WAM, range(WAM.dof), locked=home), home, SimClock())
    sim = SimControl(graph.node("no_clock_control"), sim_arm, preset("wam7"))  # wall time
    clients = Graph(use_sim_time=True)
    sim.start()
    try:
        node = clients.node("no_clock_client")
        with pytest.raises(StaleData, match="no /clock within 1.0 s"):
            Ros2Arm(node, WAM, (0,), preset("wam7"), connect_timeout=1.0)
        # the same client on wall time starts: the joint states were there
        Ros2Arm(graph.node("wall_client"), WAM, (0,), preset("wam7"), connect_timeout=10.0).close()
    finally:
        sim.close()
        clients.close()


def test_sim_time_frames_carry_their_simulated_instant(graph: Graph) -> None:
    """On /clock each camera frame is stamped with the simulated instant it shows (the first
    control tick at or after each frame period), not the instant it went out."""
    from uvs.geometry import Intrinsics
    from uvs.protocols import Frame

    home = np.clip(WAM.home, WAM.lower, WAM.upper)
    sim_arm = SimArm(ActiveSubset(WAM, range(WAM.dof), locked=home), home, SimClock())

    class Camera:
        intrinsics = Intrinsics(100.0, 100.0, 31.5, 23.5, 64, 48)

        def read(self) -> Frame:
            rgb = np.zeros((48, 64, 3), np.uint8)
            return Frame(rgb, None, sim_arm.clock.now(), self.intrinsics)

    stamps: list[float] = []
    node = graph.node("instant_viewer")
    node.create_subscription(
        Image,
        "/instant/camera/color/image_raw",
        lambda m: stamps.append(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9),
        100,
    )
    sim = SimControl(
        graph.node("instant_control"),
        sim_arm,
        preset("wam7"),
        camera=Camera,
        camera_rate=30.0,
        camera_namespace="/instant/camera",
        sim_time=True,
    )
    sim.start()
    try:
        assert wait(lambda: len(stamps) >= 10, 20.0)
    finally:
        sim.close()
    ticks = np.array(stamps) / sim.clock.period
    np.testing.assert_allclose(ticks, np.round(ticks), atol=1e-6)
    np.testing.assert_allclose(np.diff(stamps), 1 / 30, atol=sim.clock.period + 1e-9)


def test_a_uvs_session_on_sim_time_measures_on_the_simulations_clock(graph: Graph) -> None:
    """``connect`` with ``ros2.use_sim_time`` on the simulated system with /clock: the arm's clock
    follows it and the tracked features are measured between waits of simulated time."""
    require("mujoco")
    from uvs.clock import FollowedClock
    from uvs.ros2.node import connect
    from uvs.ros2.sim_mujoco import MujocoSystem
    from uvs.runs.build import demo_world
    from uvs.runs.config import RunConfig
    from uvs.runs.worlds.ros2 import settings

    world, task = demo_world(0)
    system = MujocoSystem(
        graph.node("sim_time_system"),
        world,
        task,
        preset("wam7"),
        camera_namespace="/sim_time/camera",
        sim_time=True,
    )
    system.start()
    try:
        ros2 = {"camera_namespace": "/sim_time/camera", "connect_timeout": 60.0}
        ros2 |= {"domain": graph.context.get_domain_id(), "use_sim_time": True}
        session = connect(settings(RunConfig(world="ros2", ros2=ros2)))
        try:
            assert isinstance(session.arm.clock, FollowedClock)
            measured = []
            for _ in range(3):
                session.arm.clock.sleep(0.1)
                measured.append(session.features.measure())
        finally:
            session.close()
    finally:
        system.close()
    assert np.all(np.isfinite(measured)) and np.array(measured).shape == (3, 3)
    frame, _state = session.features.tracked.latest(0)
    assert frame.stamp < 600.0  # stamped on the simulated clock, from 0


def test_real_time_drops_the_frames_it_cannot_render_in_time(graph: Graph) -> None:
    """A camera that takes 0.15 s of wall time per frame at 30 Hz: with ``real_time`` the loop
    catches up by dropping the frames due meanwhile (every due frame rendered or dropped)."""
    from uvs.geometry import Intrinsics
    from uvs.protocols import Frame

    class SlowCamera:
        intrinsics = Intrinsics(100.0, 100.0, 31.5, 23.5, 64, 48)

        def read(self) -> Frame:
            time.sleep(0.15)
            return Frame(np.zeros((48, 64, 3), np.uint8), None, 0.0, self.intrinsics)

    home = np.clip(WAM.home, WAM.lower, WAM.upper)
    sim_arm = SimArm(ActiveSubset(WAM, range(WAM.dof), locked=home), home, SimClock())
    sim = SimControl(
        graph.node("real_time_control"),
        sim_arm,
        preset("wam7"),
        camera=SlowCamera,
        camera_rate=30.0,
        camera_namespace="/real_time/camera",
        real_time=True,
    )
    sim.start()
    try:
        assert wait(lambda: sim.frames >= 3, 20.0)
    finally:
        sim.close()
    due = int(sim.clock.now() * 30.0)
    assert sim.frames + sim.dropped in (due, due + 1)
    assert sim.dropped >= sim.frames - 1  # each slow render left frames no time to render
