"""The simulated ros2_control lab enforces the real driver's rules, judged on the arm's true
motion: the trajectory controller follows its points in time (a new trajectory replaces the
running one, an empty one holds), only the active controller moves the arm, the forward velocity
controller never times out, images may go out best-effort, and a camera can be unplugged."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest
from conftest import missing_dependency, require
from cpu_load import cpu_hogs
from ros2_graph import private_graph, wait

try:
    from builtin_interfaces.msg import Duration, Time
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import Image, JointState
    from std_msgs.msg import Bool, Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
except ImportError as exc:  # pragma: no cover - depends on the machine
    missing_dependency(f"ROS 2 wheels ({exc}); pip install 'uvs-servo[ros2]'")

from test_ros2 import WAM

from uvs.clock import SimClock
from uvs.features.live import StaleFrames
from uvs.geometry import Intrinsics
from uvs.protocols import Frame
from uvs.robots import ActiveSubset, robot
from uvs.ros2.arm import Ros2Arm
from uvs.ros2.camera import Ros2Camera
from uvs.ros2.controllers import preset
from uvs.ros2.env import Graph
from uvs.ros2.sim import SimControl
from uvs.sim.geometric import SimArm

NAMES = [f"wam_j{i}" for i in range(1, 8)]
TRAJECTORY = "/joint_trajectory_controller/joint_trajectory"
VELOCITY = "/forward_velocity_controller/commands"


class Traced:
    """A simulated arm whose every tick's (time, positions) and every ``follow`` and ``stop``
    (simulated time of the call) are kept: the arm's true motion."""

    def __init__(self, arm: SimArm):
        self.arm, self.trace, self.follows, self.stops = arm, [], [], []
        arm.clock.subscribe(lambda dt: self.trace.append((arm.clock.now() + dt, arm._q.copy())))

    def __getattr__(self, name: str):
        return getattr(self.arm, name)

    def follow(self, path) -> None:
        self.follows.append(self.arm.clock.now())
        self.arm.follow(path)

    def stop(self) -> None:
        self.stops.append(self.arm.clock.now())
        self.arm.stop()

    def at(self, t: float) -> np.ndarray:
        """The true positions at simulated time ``t`` (a tick's)."""
        times = [s for s, _ in self.trace]
        i = int(np.argmin(np.abs(np.array(times) - t)))
        assert abs(times[i] - t) <= self.arm.clock.period, (t, times[0], times[-1])
        return self.trace[i][1]

    def until(self, t: float, timeout: float = 60.0) -> None:
        assert wait(lambda: self.arm.clock.now() > t, timeout), "the simulation stalled"


def home() -> np.ndarray:
    q = np.clip(WAM.home, WAM.lower, WAM.upper)
    q[3] = 2.0  # J4 away from its limit
    return q


@pytest.fixture
def graph() -> Iterator[Graph]:
    """A graph of its own for each test (a closed simulation's node would still hear the
    commands of the next test)."""
    with private_graph() as graph:
        yield graph


@pytest.fixture
def lab(graph: Graph, request: pytest.FixtureRequest) -> Iterator[tuple[Traced, SimControl]]:
    """The kinematic WAM behind the simulated controllers, ``active`` as the test's param."""
    active = getattr(request, "param", "trajectory")
    arm = Traced(SimArm(ActiveSubset(WAM, range(WAM.dof), locked=home()), home(), SimClock()))
    sim = SimControl(graph.node(f"lab_{active}"), arm, preset("wam7"), active=active)
    sim.start()
    try:
        yield arm, sim
    finally:
        sim.close()


def publisher(graph: Graph, kind, topic: str):
    pub = graph.node("lab_commands").create_publisher(kind, topic, 10)
    assert wait(lambda: pub.get_subscription_count() > 0, 10.0)
    return pub


def point(t: float, q: np.ndarray, v: np.ndarray | None = None) -> JointTrajectoryPoint:
    sec = int(t)
    p = JointTrajectoryPoint(
        positions=q.tolist(), time_from_start=Duration(sec=sec, nanosec=round((t - sec) * 1e9))
    )
    if v is not None:
        p.velocities = v.tolist()
    return p


def time_msg(t: float) -> Time:
    sec, nanosec = divmod(round(t * 1e9), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def trajectory(*points: JointTrajectoryPoint, names: list[str] = NAMES) -> JointTrajectory:
    return JointTrajectory(joint_names=names, points=list(points))


def hermite(s: float, T: float, q0, v0, q1, v1) -> np.ndarray:
    """The cubic Hermite basis at fraction ``s`` of a ``T`` s segment."""
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * q0 + h10 * T * v0 + h01 * q1 + h11 * T * v1


def test_segments_with_accelerations_are_quintic() -> None:
    """Rest to rest with accelerations given: the minimum-jerk profile 10s^3 - 15s^4 + 6s^5."""
    from uvs.ros2.sim_trajectory import JointPath, Waypoint

    zero = np.zeros(1)
    path = JointPath(Waypoint(0.0, zero, zero, zero), [Waypoint(2.0, np.ones(1), zero, zero)])
    for t in (0.5, 1.0, 1.5):
        s = t / 2.0
        q, v = path.at(t)
        assert q[0] == pytest.approx(10 * s**3 - 15 * s**4 + 6 * s**5)
        assert v[0] == pytest.approx((30 * s**2 - 60 * s**3 + 30 * s**4) / 2.0)
    assert path.at(2.5) == (pytest.approx([1.0]), pytest.approx([0.0]))


def test_a_trajectory_is_followed_in_its_time_under_load(lab, graph: Graph) -> None:
    """Two CPU hogs beside it: from rest, a cubic segment to a point with velocities in 1 s, then
    a linear one to a point with positions only at 2 s; the true positions at mid-segment are the
    interpolation's, the arm is at the last point at 2 s and holds it."""
    arm, sim = lab
    q0 = arm.joint_positions()
    q1, v1 = q0 + np.array([0.3, 0.2, 0, 0.1, 0, 0, 0]), np.array([0.2, 0, 0, 0.1, 0, 0, 0])
    q2 = q0 + np.array([0.4, 0.1, 0, 0.2, 0, 0, 0])
    with cpu_hogs():
        pub = publisher(graph, JointTrajectory, TRAJECTORY)
        pub.publish(trajectory(point(1.0, q1, v1), point(2.0, q2)))
        assert wait(lambda: arm.follows, 10.0)
        (t0,) = arm.follows
        arm.until(t0 + 2.5)
    np.testing.assert_allclose(arm.at(t0 + 0.5), hermite(0.5, 1.0, q0, 0 * q0, q1, v1), atol=1e-6)
    np.testing.assert_allclose(arm.at(t0 + 1.0), q1, atol=1e-6)
    np.testing.assert_allclose(arm.at(t0 + 1.5), (q1 + q2) / 2, atol=1e-6)
    np.testing.assert_allclose(arm.at(t0 + 2.0), q2, atol=1e-9)
    np.testing.assert_allclose(arm.joint_positions(), q2, atol=1e-9)
    assert sim.commands == 1 and sim.refused.count == 0


def test_a_new_trajectory_replaces_the_running_one_from_where_the_arm_is(
    lab,
    graph: Graph,
) -> None:
    """A 3 s trajectory replaced 1 s in by a 1 s one: the second starts from the arm's state
    when it arrived (position and velocity), the first goal is never reached."""
    arm, _sim = lab
    q0 = arm.joint_positions()
    far, other = q0 + np.array([0.6, 0, 0, 0, 0, 0, 0]), q0 + np.array([0, 0.2, 0, 0, 0, 0, 0])
    pub = publisher(graph, JointTrajectory, TRAJECTORY)
    pub.publish(trajectory(point(3.0, far, 0 * far)))
    assert wait(lambda: arm.follows, 10.0)
    arm.until(arm.follows[0] + 1.0)
    pub.publish(trajectory(point(1.0, other, 0 * other)))
    assert wait(lambda: len(arm.follows) == 2, 10.0)
    t1 = arm.follows[1]
    arm.until(t1 + 1.5)
    qa, dt = arm.at(t1), arm.clock.period
    va = (arm.at(t1) - arm.at(t1 - dt)) / dt  # the arm's velocity as it arrived
    assert va[0] > 0.05  # it was moving toward the first goal
    expected = hermite(0.5, 1.0, qa, va, other, 0 * other)
    np.testing.assert_allclose(arm.at(t1 + 0.5), expected, atol=2e-3)
    np.testing.assert_allclose(arm.joint_positions(), other, atol=1e-9)
    assert max(q[0] for _, q in arm.trace) < far[0] - 0.1


def test_a_trajectory_starts_at_its_stamp_and_one_that_ended_before_it_arrived_is_refused(
    graph: Graph,
) -> None:
    """As the joint_trajectory_controller, on the lab's /clock: a 1 s trajectory stamped 0.4 s
    before it is sent reaches its goal 1 s after its stamp, whenever it arrived (from the arm's
    state then to the goal in what is left); one stamped 2 s ago is refused."""
    arm = Traced(SimArm(ActiveSubset(WAM, range(WAM.dof), locked=home()), home(), SimClock()))
    sim = SimControl(graph.node("lab_stamped"), arm, preset("wam7"), sim_time=True)
    sim.start()
    try:
        q0 = arm.joint_positions()
        goal = q0 + np.array([0.2, 0, 0, 0.1, 0, 0, 0])
        pub = publisher(graph, JointTrajectory, TRAJECTORY)
        arm.until(2.5)  # a clock with 2 s behind it
        sent = arm.clock.now()
        msg = trajectory(point(1.0, goal, 0 * goal))
        msg.header.stamp = time_msg(sent - 0.4)
        pub.publish(msg)
        assert wait(lambda: arm.follows, 10.0)
        (arrived,) = arm.follows
        end = sent - 0.4 + 1.0
        arm.until(max(end, arrived) + 0.5)
        if arrived < end - 0.1:  # it arrived in time to be seen moving
            assert np.max(np.abs(arm.at(end - 0.1) - goal)) > 1e-3
        np.testing.assert_allclose(arm.at(max(end, arrived) + arm.clock.period), goal, atol=1e-9)
        old = trajectory(point(1.0, q0, 0 * q0))
        old.header.stamp = time_msg(arm.clock.now() - 2.0)
        pub.publish(old)
        assert wait(lambda: sim.refused.count == 1, 10.0)
        assert "ends in the past" in sim.refused.last
        assert len(arm.follows) == 1
    finally:
        sim.close()


def test_an_empty_trajectory_is_refused_and_the_running_one_goes_on(lab, graph: Graph) -> None:
    """As ros2_controllers' (Humble on): "Empty trajectory received." is a refusal, not a stop."""
    arm, sim = lab
    q0 = arm.joint_positions()
    goal = q0 + np.array([0.3, 0, 0, 0, 0, 0, 0])
    pub = publisher(graph, JointTrajectory, TRAJECTORY)
    pub.publish(trajectory(point(1.0, goal, 0 * goal)))
    assert wait(lambda: arm.follows, 10.0)
    arm.until(arm.follows[0] + 0.3)
    pub.publish(trajectory())
    assert wait(lambda: sim.refused.count == 1, 10.0)
    assert "empty trajectory" in sim.refused.last
    arm.until(arm.follows[0] + 1.2)
    np.testing.assert_allclose(arm.joint_positions(), goal, atol=1e-9)
    assert len(arm.follows) == 1 and not arm.stops


@pytest.mark.parametrize("lab", ["trajectory", "velocity"], indirect=True)
def test_commands_to_the_inactive_controller_do_not_move_the_arm(
    lab,
    graph: Graph,
    caplog: pytest.LogCaptureFixture,
) -> None:
    """Valid commands to the controller that is not active are ignored: counted, logged once,
    the arm stays where it is (as on ur_robot_driver, which runs one of the two)."""
    arm, sim = lab
    q0 = arm.joint_positions()
    if sim.active == "trajectory":
        pub, msg = publisher(graph, Float64MultiArray, VELOCITY), Float64MultiArray(data=[0.1] * 7)
    else:
        pub = publisher(graph, JointTrajectory, TRAJECTORY)
        msg = trajectory(point(0.5, q0 + 0.1))
    with caplog.at_level(logging.WARNING, logger="uvs.ros2.sim"):
        for _ in range(3):
            pub.publish(msg)
        assert wait(lambda: sim.ignored == 3, 10.0)
        arm.until(arm.clock.now() + 1.0)
    np.testing.assert_array_equal(arm.joint_positions(), q0)
    assert sim.commands == 0 and sim.refused.count == 0
    assert len([r for r in caplog.records if "is not active: ignored" in r.message]) == 1


@pytest.mark.parametrize("lab", ["velocity"], indirect=True)
def test_the_forward_velocity_controller_keeps_the_last_command_forever(
    lab,
    graph: Graph,
) -> None:
    """One command and nothing after it: the arm goes on at that velocity (no timeout, as
    ros2_controllers' forward controllers: a client that died leaves the arm moving)."""
    arm, sim = lab
    q0 = arm.joint_positions()
    pub = publisher(graph, Float64MultiArray, VELOCITY)
    pub.publish(Float64MultiArray(data=[0.1, 0, 0, -0.05, 0, 0, 0]))
    assert wait(lambda: sim.commands == 1, 10.0)
    start = arm.clock.now()
    arm.until(start + 3.0)
    moved = arm.at(start + 3.0) - arm.at(start + 1.0)  # past any start-up ramp
    np.testing.assert_allclose(moved, [0.2, 0, 0, -0.1, 0, 0, 0], atol=1e-6)
    assert arm.joint_positions()[0] - q0[0] > 0.29


def test_refused_trajectories_do_not_move_the_arm(lab, graph: Graph) -> None:
    arm, sim = lab
    q0 = arm.joint_positions()
    pub = publisher(graph, JointTrajectory, TRAJECTORY)
    bad = [
        (trajectory(point(1.0, q0[:6]), names=NAMES[:6]), "has no joint wam_j7"),  # partial
        (trajectory(point(1.0, q0 + 0.1), point(1.0, q0)), "not after"),
        (trajectory(point(1.0, q0 + np.array([10.0, 0, 0, 0, 0, 0, 0]))), "joint limits"),
        (trajectory(point(1.0, np.full(7, np.nan))), "positions"),
        (trajectory(point(1.0, q0, np.zeros(3))), "velocities"),  # for 3 of 7 joints
        (trajectory(point(1.0, q0 + 0.1, np.full(7, 0.1))), "not zero"),  # ends moving
    ]
    for n, (msg, reason) in enumerate(bad, 1):
        pub.publish(msg)
        assert wait(lambda n=n: sim.refused.count == n, 10.0), sim.refused.last
        assert reason in sim.refused.last
    np.testing.assert_array_equal(arm.joint_positions(), q0)
    assert not arm.follows and sim.commands == 0


def test_joint_states_carry_the_tf_prefix_in_sorted_order(graph: Graph) -> None:
    controllers = preset("ur", tf_prefix="left_")
    ur = robot("ur5e")
    q = np.clip(np.zeros(ur.dof), ur.lower, ur.upper)
    arm = Traced(SimArm(ActiveSubset(ur, range(ur.dof), locked=q), q, SimClock()))
    states = []
    graph.node("prefix_probe").create_subscription(JointState, "/joint_states", states.append, 10)
    sim = SimControl(graph.node("lab_prefix"), arm, controllers)
    sim.start()
    try:
        assert wait(lambda: states, 10.0)
        pub = publisher(
            graph, JointTrajectory, "/scaled_joint_trajectory_controller/joint_trajectory"
        )
        names = [f"left_{n}" for n in controllers.joints]
        pub.publish(trajectory(point(0.2, q + 0.05), names=names))
        assert wait(lambda: arm.follows, 10.0)
    finally:
        sim.close()
    assert list(states[-1].name) == sorted(names)


def _move(client: Ros2Arm, target: np.ndarray, faults: list[Exception]) -> None:
    try:
        client.move_to(target)
    except StaleFrames as exc:
        faults.append(exc)


class Blank:
    """A camera of grey frames stamped with the simulation's time (the instant they show)."""

    intrinsics = Intrinsics(40.0, 40.0, 16.0, 12.0, 32, 24)

    def __init__(self, clock: SimClock):
        self.clock = clock

    def read(self) -> Frame:
        rgb = np.full((24, 32, 3), 128, np.uint8)
        return Frame(rgb=rgb, depth=None, stamp=self.clock.now(), intrinsics=self.intrinsics)


@pytest.mark.parametrize("interface", ["trajectory", "velocity"])
@pytest.mark.parametrize("motion", ["velocity", "move"])
def test_a_lost_camera_has_the_arm_at_rest_by_the_limit_and_a_period_under_load(
    graph: Graph, interface: str, motion: str
) -> None:
    """Two CPU hogs beside it, the lab on its own /clock, the client on it: a velocity holds (or
    a long move runs, as the exploration's) and the camera is unplugged; from the last frame's
    stamp the arm is at rest (its true positions, every tick) within ``stale_after`` + one
    control period, through either controller, and no command is taken after."""
    arm = Traced(SimArm(ActiveSubset(WAM, range(WAM.dof), locked=home()), home(), SimClock()))
    stamps: list[float] = []
    sim = SimControl(
        graph.node(f"lab_loss_{interface}"),
        arm,
        preset("wam7"),
        camera=lambda: Blank(arm.clock),
        active=interface,
        sim_time=True,
    )
    sim.on_frame.append(lambda frame: stamps.append(frame.stamp))
    nodes = [graph.node(f"loss_{kind}_{interface}") for kind in ("camera", "arm")]
    for node in nodes:  # on the lab's /clock
        node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
    sim.start()
    with cpu_hogs():
        try:
            camera = Ros2Camera(nodes[0], depth=False, timeout=30.0)
            client = Ros2Arm(
                nodes[1], WAM, (0, 1, 3), preset("wam7"), interface=interface,
                connect_timeout=30.0,
            )  # fmt: skip
            try:
                client.watches.append(camera.check)
                if motion == "velocity":
                    client.command_velocity(np.array([0.2, 0.0, -0.1]))
                else:  # 0.5 rad at 10 % of the speed limits: over 4 s
                    client.speed = 0.1
                    target = client.joint_positions() + np.array([0.5, 0.0, -0.2])
                    faults: list[Exception] = []
                    threading.Thread(target=_move, args=(client, target, faults)).start()
                arm.until(arm.clock.now() + 1.0)
                sim.camera_on.clear()  # unplugged
                assert wait(lambda: stamps and arm.clock.now() > stamps[-1] + 2.0, 60.0)
                with pytest.raises(StaleFrames, match="limit 0.5 s"):
                    client.command_velocity(np.array([0.2, 0.0, -0.1]))
            finally:
                client.close()
                camera.close()
        finally:
            sim.close()
    last, times = stamps[-1], [t for t, _ in arm.trace]
    qs = [q for _, q in arm.trace]
    moved = [t for t, q, p in zip(times[1:], qs[1:], qs[:-1], strict=True) if np.any(q != p)]
    assert moved[-1] > last  # it was moving when the camera went
    limit = camera.stale_after + 1.0 / client.rate
    assert moved[-1] - last <= limit, f"at rest {moved[-1] - last:.3f} s after the last frame"


@pytest.fixture
def mujoco_lab(graph: Graph, request: pytest.FixtureRequest):
    """The MuJoCo world behind the simulated controllers (``active`` as the param), images
    best-effort; yields (system, follows: simulated times of the arm's ``follow`` calls,
    colour images heard by a SENSOR_DATA subscriber)."""
    require("mujoco")
    from rclpy.qos import qos_profile_sensor_data

    from uvs.ros2.sim_mujoco import MujocoSystem
    from uvs.runs.build import demo_world

    world, task = demo_world(0)
    node = graph.node(f"mujoco_lab_{request.param}")
    system = MujocoSystem(
        node, world, task, preset("wam7"), active=request.param, image_reliability="best_effort"
    )
    arm, follows, images = system.control.arm, [], []
    follow = arm.follow
    arm.follow = lambda path: (follows.append(world.clock.now()), follow(path))
    graph.node(f"mujoco_probe_{request.param}").create_subscription(
        Image, "/camera/camera/color/image_raw", images.append, qos_profile_sensor_data
    )
    system.start()
    try:
        assert wait(lambda: len(images) >= 3, 60.0), "no best-effort images"
        yield system, follows, images
    finally:
        system.close()


@pytest.mark.slow
@pytest.mark.parametrize("mujoco_lab", ["trajectory"], indirect=True)
def test_the_mujoco_lab_tracks_a_trajectory_in_its_time_and_its_camera_unplugs(
    mujoco_lab,
    graph: Graph,
) -> None:
    """The world's controller (the physics underneath) tracks a 1 s trajectory from rest: at
    0.5 s the arm is half way (a symmetric cubic), at 1.5 s at the goal; best-effort images
    came, and stop when the camera is unplugged."""
    from uvs.ros2.sim import CAMERA_SWITCH_TOPIC

    system, follows, images = mujoco_lab
    arm, clock = system.control.arm, system.world.clock
    q0 = arm.joint_positions()
    goal = q0 + np.array([0.2, 0.1, 0, -0.1, 0, 0, 0])
    publisher(graph, JointTrajectory, TRAJECTORY).publish(trajectory(point(1.0, goal, 0 * goal)))
    assert wait(lambda: follows, 10.0)
    (t0,) = follows
    assert wait(lambda: clock.now() > t0 + 1.5, 30.0)
    mid = system.world.arm.configuration_at(t0 + 0.5)  # the stepping view keeps the history
    np.testing.assert_allclose(mid, (q0 + goal) / 2, atol=3e-3)  # 0.3 mrad seen
    np.testing.assert_allclose(arm.joint_positions(), goal, atol=3e-3)
    publisher(graph, Bool, CAMERA_SWITCH_TOPIC).publish(Bool(data=False))
    assert wait(lambda: not system.control.camera_on.is_set(), 10.0)
    time.sleep(0.5)
    seen = len(images)
    time.sleep(1.0)
    assert len(images) == seen  # unplugged


@pytest.mark.slow
@pytest.mark.parametrize("mujoco_lab", ["velocity"], indirect=True)
def test_the_mujoco_forward_velocity_controller_never_times_out(
    mujoco_lab,
    graph: Graph,
) -> None:
    """One command: 2 s later the arm still moves at it (the world's own 0.3 s timeout is
    lifted, as a forward controller has none)."""
    system, _follows, _images = mujoco_lab
    arm, clock = system.control.arm, system.world.clock
    q0 = arm.joint_positions()
    pub = publisher(graph, Float64MultiArray, VELOCITY)
    pub.publish(Float64MultiArray(data=[0.1, 0, 0, 0, 0, 0, 0]))
    assert wait(lambda: system.control.commands == 1, 10.0)
    t0 = clock.now()
    assert wait(lambda: clock.now() > t0 + 2.0, 30.0)
    assert arm.joint_velocities()[0] == pytest.approx(0.1, abs=0.01)
    assert arm.joint_positions()[0] - q0[0] > 0.15
