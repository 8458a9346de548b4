"""The ROS 2 arm client on a real rclpy graph (loopback, a private domain) against the simulated
ros2_control arm with one controller active, as a real driver runs it; every assertion on the
simulated arm's true motion (its positions on the simulation's clock, every tick)."""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest
from conftest import missing_dependency
from cpu_load import cpu_hogs
from ros2_graph import private_graph, wait

try:
    import rclpy  # noqa: F401
    from sensor_msgs.msg import JointState
except ImportError as exc:  # pragma: no cover - depends on the machine
    missing_dependency(f"ROS 2 wheels ({exc}); pip install 'uvs-servo[ros2]'")

from uvs.clock import OBSERVING, SimClock
from uvs.errors import ParameterError
from uvs.features.live import StaleFrames
from uvs.robots import ActiveSubset, robot
from uvs.ros2 import segments
from uvs.ros2.arm import SETTLED, DriverFault, Ros2Arm, StaleData, move_time
from uvs.ros2.controllers import preset
from uvs.ros2.env import Graph, loopback_environment
from uvs.ros2.sim import SimControl
from uvs.sim.geometric import SimArm

WAM = robot("wam7")
JOINTS = (0, 1, 3)
ONE_SEGMENT = segments.SEGMENT + segments.RAMP
# s of simulated time a message may take to reach the simulation's callback after it was sent
# (its executor waits for the CPU: 0.18 s seen at a load average of 23 on 2 cores)
LATE = 0.3


class Trace:
    """The simulated arm's positions on its clock, every tick (the ground truth)."""

    def __init__(self, arm: SimArm):
        self.arm, self.samples = arm, []
        arm.clock.subscribe(self._record, OBSERVING)

    def _record(self, _period: float) -> None:
        self.samples.append((self.arm.clock.now(), self.arm.joint_positions().copy()))

    def now(self) -> float:
        return self.samples[-1][0]

    def at(self, t: float) -> np.ndarray:
        """The positions at the last tick not after ``t``."""
        return next(q for s, q in reversed(self.samples) if s <= t)

    def at_rest_since(self) -> float:
        """When the arm last moved (it has not moved since)."""
        last = self.samples[-1][1]
        return next((s for s, q in reversed(self.samples) if np.any(q != last)), 0.0)


@pytest.fixture(scope="module")
def graph() -> Iterator[Graph]:
    with private_graph() as graph:
        yield graph


def _simulated(graph: Graph, active: str, name: str) -> tuple[SimControl, Trace]:
    home = np.clip(WAM.home, WAM.lower, WAM.upper)
    home[3] = 2.0  # J4 away from its limit
    sim_arm = SimArm(ActiveSubset(WAM, range(WAM.dof), locked=home), home, SimClock())
    sim = SimControl(graph.node(name), sim_arm, preset("wam7"), active=active)
    trace = Trace(sim_arm)
    sim.start()
    return sim, trace


@contextlib.contextmanager
def lab(graph: Graph, active: str, interface: str, name: str) -> Iterator[tuple]:
    """The simulated WAM with ``active`` its one active controller, a client on ``interface``."""
    sim, trace = _simulated(graph, active, f"{name}_sim")
    try:
        arm = Ros2Arm(
            graph.node(f"{name}_arm"), WAM, JOINTS, preset("wam7"), interface=interface,
            connect_timeout=10.0,
        )  # fmt: skip
        try:
            yield sim, trace, arm
        finally:
            arm.close()
    finally:
        sim.close()


def _publishers(graph: Graph, topic: str, node: str) -> int:
    probe = graph.node(f"probe_{node}")
    return sum(info.node_name == node for info in probe.get_publishers_info_by_topic(topic))


def test_segments_move_the_arm_by_qdot_t_and_it_rests_after_a_stop_under_load(graph) -> None:
    """Trajectory interface, two CPU hogs beside it: the arm moves at the commanded velocity
    (the slope of its true positions, on the simulation's clock) and rests within a ramp of the
    stop; only the trajectory controller is ever commanded."""
    qdot = np.array([0.2, 0.0, -0.1])
    with cpu_hogs(), lab(graph, "trajectory", "trajectory", "segments") as (sim, trace, arm):
        start = trace.now()
        arm.command_velocity(qdot)
        assert wait(lambda: trace.now() > start + 1.5, 20.0)
        arm.stop()
        stopped = trace.now()
        assert wait(lambda: trace.now() > stopped + 1.0, 20.0)
        full = np.zeros(WAM.dof)
        full[list(JOINTS)] = qdot
        begin, end = start + 0.5, stopped - 0.1  # past the start-up, before the stop's message
        slope = (trace.at(end) - trace.at(begin)) / (end - begin)
        np.testing.assert_allclose(slope, full, atol=0.1 * 0.2)
        moved = trace.at(stopped) - trace.at(start)
        np.testing.assert_allclose(moved, full * (stopped - start), atol=0.2 * segments.SEGMENT)
        assert trace.at_rest_since() <= stopped + segments.RAMP + LATE
        assert sim.ignored == 0 and sim.refused.count == 0 and sim.commands > 10
        assert _publishers(graph, "/forward_velocity_controller/commands", "segments_arm") == 0


def test_a_killed_client_leaves_the_arm_at_rest_within_one_segment(graph: Graph) -> None:
    """SIGKILL while a velocity holds: the arm was moving, and is at rest within one segment
    (+ the last message's flight) of the kill, on the simulation's clock."""
    sim, trace = _simulated(graph, "trajectory", "killed_sim")
    client = (
        "import sys, time, numpy as np\n"
        "from uvs.robots import robot\n"
        "from uvs.ros2.arm import Ros2Arm\n"
        "from uvs.ros2.controllers import preset\n"
        "from uvs.ros2.env import Graph\n"
        "graph = Graph()\n"
        "arm = Ros2Arm(graph.node('doomed'), robot('wam7'), (0,), preset('wam7'),"
        " connect_timeout=30.0)\n"
        "arm.command_velocity(np.array([0.3]))\n"
        "print('moving', flush=True)\n"
        "time.sleep(60.0)\n"
    )
    env = {**os.environ, **loopback_environment(int(os.environ["ROS_DOMAIN_ID"]))}
    process = subprocess.Popen(
        [sys.executable, "-c", client], env=env, stdout=subprocess.PIPE, text=True
    )
    try:
        assert process.stdout.readline().strip() == "moving"
        moving_from = trace.now()
        assert wait(lambda: trace.now() > moving_from + 0.8, 20.0)
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=10.0)
        killed = trace.now()
        assert wait(lambda: trace.now() > killed + 1.5, 20.0)
        before = trace.at(killed) - trace.at(killed - 0.3)
        assert before[0] == pytest.approx(0.3 * 0.3, rel=0.1)  # it moved at the command
        assert trace.at_rest_since() <= killed + ONE_SEGMENT + LATE
        assert sim.ignored == 0
    finally:
        process.kill()
        process.wait()
        sim.close()


def test_the_velocity_interface_moves_and_settles_through_the_velocity_controller_alone(
    graph: Graph, caplog: pytest.LogCaptureFixture
) -> None:
    """Velocity interface: a warning names the risk; a velocity moves the arm by qdot t; a move
    is a velocity profile that settles at its target; nothing goes to the trajectory
    controller."""
    qdot = np.array([0.1, 0.05, 0.0])
    with caplog.at_level(logging.WARNING, logger="uvs.ros2.arm"):
        with lab(graph, "velocity", "velocity", "velocities") as (sim, trace, arm):
            assert "keeps its last command" in caplog.text and "dies" in caplog.text
            start = trace.now()
            arm.command_velocity(qdot)
            assert wait(lambda: trace.now() > start + 1.0, 20.0)
            begin, end = start + 0.3, trace.now()
            slope = (trace.at(end) - trace.at(begin)) / (end - begin)
            np.testing.assert_allclose(slope[list(JOINTS)], qdot, atol=1e-3)
            arm.stop()
            target = arm.joint_positions() + np.array([-0.2, 0.15, 0.1])
            arm.speed = 0.3
            arm.move_to(target)
            reached = trace.now()
            np.testing.assert_allclose(trace.at(reached)[list(JOINTS)], target, atol=SETTLED)
            assert wait(lambda: trace.now() > reached + 0.5, 10.0)
            assert trace.at_rest_since() <= reached + 0.1
            np.testing.assert_allclose(trace.at(trace.now())[list(JOINTS)], target, atol=SETTLED)
            assert sim.ignored == 0 and sim.refused.count == 0
            topic = "/joint_trajectory_controller/joint_trajectory"
            assert _publishers(graph, topic, "velocities_arm") == 0


def test_a_trajectory_move_takes_the_time_the_speed_sets(graph: Graph) -> None:
    """``speed`` is validated and times the next move: the arm arrives (true positions) when
    :func:`move_time` says."""
    with lab(graph, "trajectory", "trajectory", "timed") as (_sim, trace, arm):
        for bad in (0.0, 1.5, float("nan")):
            with pytest.raises(ParameterError, match="speed"):
                arm.speed = bad
        arm.speed = 0.25
        start_q = arm.joint_positions()
        target = start_q + np.array([0.3, 0.2, 0.25])
        start = trace.now()
        arm.move_to(target)  # returns within SETTLED of the target, a little before it
        full_delta = np.zeros(WAM.dof)
        full_delta[list(JOINTS)] = target - start_q
        planned = move_time(full_delta, np.asarray(WAM.velocity_limits), 0.25)
        assert wait(lambda: trace.now() > start + planned + LATE, 10.0)
        idx = list(JOINTS)
        errors = [(t, np.max(abs(q[idx] - target))) for t, q in trace.samples if t > start]
        arrived = next(t for t, e in errors if e < 1e-6)
        assert planned - 0.01 < arrived - start < planned + LATE


@pytest.mark.parametrize("interface", ["trajectory", "velocity"])
def test_a_watch_that_fails_mid_move_brings_the_arm_to_rest_at_once(
    graph: Graph, interface: str
) -> None:
    """A watch (the node's camera staleness) that starts failing during a long move: move_to
    raises that fault, and the arm is at rest within a stop's ramp (+ a message's flight) of
    it, far short of the target, on the simulation's clock."""
    lost = threading.Event()

    def camera(_stopping: float) -> float:
        if lost.is_set():
            raise StaleFrames("the camera's newest frame is 0.60 s old (limit 0.5 s)")
        return np.inf

    name = f"watched_{interface}"
    with lab(graph, interface, interface, name) as (_sim, trace, arm):
        arm.watches.append(camera)
        arm.speed = 0.1
        start_q = arm.joint_positions()
        target = start_q + np.array([0.4, 0.0, 0.0])
        timer = threading.Timer(0.8, lost.set)
        timer.start()
        with pytest.raises(StaleFrames):
            arm.move_to(target)
        failed = trace.now()
        assert wait(lambda: trace.now() > failed + 1.0, 20.0)
        assert trace.at_rest_since() <= failed + segments.RAMP + LATE
        assert abs(trace.at(failed + 1.0)[JOINTS[0]] - target[0]) > 0.1  # stopped on the way


def test_a_wrong_or_inactive_controller_is_named_with_how_to_activate_it(graph: Graph) -> None:
    """The lab runs the other controller: the client says which one it needed active and how;
    a controller nobody runs is refused at connection."""
    with lab(graph, "trajectory", "velocity", "wrong_velocity") as (sim, _trace, arm):
        with pytest.raises(DriverFault, match="no arrival") as fault:
            arm.move_to(arm.joint_positions() + 0.05)
        message = str(fault.value)
        assert "is forward_velocity_controller active?" in message
        assert (
            "ros2 control switch_controllers --activate forward_velocity_controller "
            "--deactivate joint_trajectory_controller" in message
        )
        assert sim.ignored > 0 and sim.commands == 0
    with lab(graph, "velocity", "trajectory", "wrong_trajectory") as (sim, _trace, arm):
        with pytest.raises(DriverFault, match="no arrival") as fault:
            arm.move_to(arm.joint_positions() + 0.05)
        switch = "--activate joint_trajectory_controller --deactivate forward_velocity_controller"
        assert switch in str(fault.value)
    sim, _trace = _simulated(graph, "trajectory", "unnamed_sim")
    try:
        with pytest.raises(DriverFault, match="nothing subscribes to /nope/joint_trajectory"):
            Ros2Arm(
                graph.node("unnamed_arm"), WAM, JOINTS, preset("wam7", trajectory="nope"),
                connect_timeout=1.0,
            )  # fmt: skip
    finally:
        sim.close()


@pytest.mark.parametrize("interface", ["velocity", "trajectory"])
def test_stale_joint_states_stop_the_arm(graph: Graph, interface: str) -> None:
    """The driver stalls (no joint states) while a velocity holds: the arm is at rest within
    stale_after + one period (velocity: the zeros) or + one segment (trajectory), then no
    command is taken."""
    with lab(graph, interface, interface, f"stale_{interface}") as (sim, trace, arm):
        arm.command_velocity(np.array([0.1, 0.0, 0.0]))
        start = trace.now()
        assert wait(lambda: trace.now() > start + 0.5, 10.0)
        sim.publishing.clear()  # the driver stalls
        stalled = trace.now()
        assert wait(lambda: trace.now() > stalled + arm.stale_after + 1.5, 20.0)
        limit = 1.0 / arm.rate if interface == "velocity" else ONE_SEGMENT
        assert trace.at_rest_since() <= stalled + arm.stale_after + limit + LATE
        with pytest.raises(StaleData, match="joint_states are"):
            arm.command_velocity(np.array([0.1, 0.0, 0.0]))
        sim.publishing.set()


def test_refused_joint_states_look_stale(graph: Graph) -> None:
    """States the client refuses (NaN) are no news: it holds the arm once the last good one is
    stale_after old, and says why."""
    with lab(graph, "trajectory", "trajectory", "refused") as (sim, _trace, arm):
        bad = graph.node("refused_probe").create_publisher(JointState, "/joint_states", 10)
        sim.publishing.clear()
        names = [f"wam_j{i}" for i in range(1, 8)]
        deadline = time.monotonic() + 10.0
        with pytest.raises(StaleData, match="refused: position"):
            while time.monotonic() < deadline:
                bad.publish(JointState(name=names, position=[float("nan")] * 7))
                arm.joint_positions()
                time.sleep(0.01)
        sim.publishing.set()


@contextlib.contextmanager
def _node(graph: Graph, name: str, namespace: str, args: list[str]) -> Iterator[object]:
    """A node in ``namespace`` with command-line ``args`` (``--ros-args -r ...``), spinning."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    node = Node(name, namespace=namespace, context=graph.context, cli_args=args)
    executor = SingleThreadedExecutor(context=graph.context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        yield node
    finally:
        executor.shutdown(timeout_sec=1.0)
        thread.join(timeout=2.0)
        node.destroy_node()


def test_the_labs_names_a_tf_prefix_a_namespace_and_a_remap(graph: Graph) -> None:
    """A UR launched with ``tf_prefix:=left_`` in namespace /left, its joint states remapped:
    the client finds its prefixed joints on the node-relative, remapped topics and moves it."""
    ur = robot("ur5e")
    home = np.clip(np.zeros(ur.dof), ur.lower, ur.upper)
    sim_arm = SimArm(ActiveSubset(ur, range(ur.dof), locked=home), home, SimClock())
    lab_names = preset("ur", tf_prefix="left_", joint_states="states")
    remap = ["--ros-args", "-r", "joint_states:=/left/states"]
    with (
        _node(graph, "driver", "/left", []) as driver,
        _node(graph, "uvs_arm", "/left", remap) as client,
    ):
        sim = SimControl(driver, sim_arm, lab_names)
        sim.start()
        try:
            arm = Ros2Arm(client, ur, (0, 1), preset("ur", tf_prefix="left_"))
            try:
                assert arm.joint_names == ("left_shoulder_pan_joint", "left_shoulder_lift_joint")
                assert arm.topic == "/left/scaled_joint_trajectory_controller/joint_trajectory"
                target = arm.joint_positions() + np.array([0.1, -0.1])
                arm.move_to(target)
                np.testing.assert_allclose(sim_arm.joint_positions()[:2], target, atol=SETTLED)
            finally:
                arm.close()
        finally:
            sim.close()


def test_unknown_joint_names_are_refused(graph: Graph) -> None:
    """A client for joints the lab does not have says which; commands the controllers cannot
    take are refused by them (counted), not followed."""
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory

    sim, _trace = _simulated(graph, "trajectory", "unknown_sim")
    try:
        with pytest.raises(StaleData, match="no joint shoulder_pan_joint"):
            Ros2Arm(
                graph.node("ur_client"), robot("ur5e"), (0, 1), preset("ur"), connect_timeout=1.0
            )
        node = graph.node("bad_commands")
        trajectories = node.create_publisher(
            JointTrajectory, "/joint_trajectory_controller/joint_trajectory", 10
        )
        velocities = node.create_publisher(
            Float64MultiArray, "/forward_velocity_controller/commands", 10
        )
        time.sleep(0.3)
        trajectories.publish(JointTrajectory(joint_names=["wam_j1", "elbow_joint"]))
        assert wait(lambda: "unknown joints elbow_joint" in sim.refused.last, 5.0)
        velocities.publish(Float64MultiArray(data=[0.1, float("nan"), 0, 0, 0, 0, 0]))
        assert wait(lambda: sim.ignored == 1, 5.0)  # the inactive controller takes nothing
    finally:
        sim.close()
