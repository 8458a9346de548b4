"""A simulated Barrett ``wam_node``: a simulated WAM behind the real node's topics and services.

Semantics follow barrett-ros-pkg (see shared/reference/ros.md): joint_states and pose published
every control period; ``jnt_vel_cmd`` / ``jnt_pos_cmd`` streams that hold the position 0.3 s after
their last message; joint velocity beats joint position when both are live; the first velocity
message after a mode change is applied as zero; commands of the wrong length are refused;
``hold_joint_pos(false)`` idles the arm as the real node's ``wam.idle()`` (no position hold, gravity
compensation only) until the next command.

Simulated time, as Gazebo serves it: with ``sim_time`` the node publishes ``/clock``
(rosgraph_msgs/Clock) every :data:`CLOCK_PERIOD` s of simulated time (a control tick's instant;
as Gazebo's ``pub_clock_frequency``), and its joint_states and pose carry the simulated instants
(the graph's ``/use_sim_time`` is set by whoever starts it: :func:`uvs.ros.launch.use_sim_time`),
so clients on ROS time see the arm move as a real one, whatever the simulation's pace. Without it
the stamps are wall-clock times, as a real node's: now, less how long ago (in simulated time) the
instant shown was (a frame rendered after its instant is stamped when it was taken). The
real-time factor (simulated seconds per wall second over the last 5 s) goes out on
:data:`FACTOR_TOPIC` (std_msgs/Float64) every second and to the log every 5 s.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation

from uvs.clock import SimClock
from uvs.errors import ParameterError, finite_vector
from uvs.robots import ActiveSubset, RobotDescription
from uvs.ros.env import import_ros
from uvs.ros.inputs import Refusals
from uvs.ros.messages import load
from uvs.sim.geometric import SimArm
from uvs.sim.pacing import Pacer

if TYPE_CHECKING:
    from uvs.sim.mujoco.world import MujocoArm

STREAM_TIMEOUT = 0.3  # s without a real-time command before the node holds
FACTOR_TOPIC = "/uvs/sim/real_time_factor"
# s of simulated time between /clock messages (every control tick cost every node that follows
# the clock, the node itself too, a sixth of a core on rospy: CPU a loaded machine lacks)
CLOCK_PERIOD = 0.01


class SimWamNode:
    """Serves ``namespace``/{joint_states, pose, jnt_vel_cmd, jnt_pos_cmd, joint_move, go_home,
    hold_joint_pos, gravity_comp} for a simulated arm (every joint active), paced to wall time
    (and ``/clock`` with ``sim_time``).

    ``efforts`` gives the commanded torques published as joint_states' effort (zeros without).
    ``idle`` lets the arm go (the MuJoCo controller's gravity compensation only, on which it
    coasts or drifts freely); without it, the kinematic arm, which has no dynamics, stays where
    it is, as a perfectly gravity-compensated arm at rest would. ``gravity(on)`` switches the
    arm's gravity compensation (``gravity_comp``). :attr:`ready` is asked before
    every control tick; while it is false the simulation waits (joint_states still go out).
    """

    def __init__(
        self,
        robot: RobotDescription,
        arm: SimArm | MujocoArm,
        namespace: str = "/wam",
        efforts: Callable[[], np.ndarray] | None = None,
        idle: Callable[[], None] | None = None,
        gravity: Callable[[bool], None] | None = None,
        sim_time: bool = True,
    ) -> None:
        self.robot, self.arm, self.ns = robot, arm, namespace.rstrip("/")
        self.sim_time = sim_time
        self._set_gravity = gravity or (lambda _on: None)  # the kinematic arm has no gravity
        self.efforts = efforts or (lambda: np.zeros(robot.dof))
        self.idle = idle or arm.stop
        self.ready: Callable[[], bool] = lambda: True  # e.g. not while a camera frame is due
        self.clock: SimClock = arm.clock
        self.lock = threading.Lock()
        self.mode = "hold"  # hold, idle, velocity, position, move
        self.last_stream = -np.inf  # clock time of the last real-time command
        self._setup_ros()

    def _setup_ros(self) -> None:
        rospy = import_ros("rospy")
        from geometry_msgs.msg import PoseStamped
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64
        from std_srvs.srv import Empty, EmptyResponse

        msgs, srvs = load("wam_msgs"), load("wam_srvs")
        self._rospy, self._empty = rospy, EmptyResponse
        self._joint_state = JointState(name=[f"wam_j{i + 1}" for i in range(self.robot.dof)])
        self._clock_msg, self._clock_due = Clock(), -np.inf
        self.pub_clock = rospy.Publisher("/clock", Clock, queue_size=1) if self.sim_time else None
        factor = rospy.Publisher(FACTOR_TOPIC, Float64, queue_size=1, latch=True)
        self.pacer = Pacer(
            self.clock.period,
            lambda f: factor.publish(Float64(data=f)),
            name=f"{self.ns} simulation",
        )
        self._pose = PoseStamped()
        self._pose.header.frame_id = "wam/base_link"
        ns = self.ns
        self.pub_joints = rospy.Publisher(f"{ns}/joint_states", JointState, queue_size=1)
        self.pub_pose = rospy.Publisher(f"{ns}/pose", PoseStamped, queue_size=1)
        rospy.Subscriber(f"{ns}/jnt_vel_cmd", msgs.RTJointVel, self._on_velocity, queue_size=1)
        rospy.Subscriber(f"{ns}/jnt_pos_cmd", msgs.RTJointPos, self._on_position, queue_size=1)
        rospy.Service(f"{ns}/joint_move", srvs.JointMove, self._on_joint_move)
        rospy.Service(f"{ns}/hold_joint_pos", srvs.Hold, self._on_hold)
        rospy.Service(f"{ns}/gravity_comp", srvs.GravityComp, self._on_gravity)
        rospy.Service(f"{ns}/go_home", Empty, self._on_go_home)
        self._refused = Refusals(f"{ns} commands")
        self._srv_response = {
            "joint_move": srvs.JointMoveResponse,
            "hold": srvs.HoldResponse,
            "gravity": srvs.GravityCompResponse,
        }

    # --- commands -------------------------------------------------------------------------
    def _vector(self, name: str, values: list[float]) -> np.ndarray:
        """A DOF-length finite command, or ParameterError (logged and refused)."""
        try:
            return finite_vector(name, values, self.robot.dof)
        except ParameterError as exc:
            self._refused(exc)
            raise

    def _on_velocity(self, msg) -> None:  # noqa: ANN001 (rospy message)
        try:
            qdot = self._vector("velocities", msg.velocities)
        except ParameterError:
            return
        with self.lock:
            if self.mode != "velocity":  # wam_node applies the first message as zero
                self.mode, qdot = "velocity", np.zeros(self.robot.dof)
            self.last_stream = self.clock.now()
            self.arm.command_velocity(
                np.clip(qdot, -self.arm.limits.velocity, self.arm.limits.velocity)
            )

    def _on_position(self, msg) -> None:  # noqa: ANN001
        try:
            q = self._vector("joints", msg.joints)
        except ParameterError:
            return
        with self.lock:
            if self.mode == "velocity" and self._stream_live():
                return  # joint velocity has priority over joint position
            self.mode, self.last_stream = "position", self.clock.now()
            self.arm.move_to(
                np.clip(q, self.arm.limits.lower, self.arm.limits.upper), blocking=False
            )

    def _on_joint_move(self, req):  # noqa: ANN001, ANN202
        q = self._checked_goal(req.joints)
        with self.lock:
            self.mode = "move"
            self.arm.move_to(q, blocking=False)
        return self._srv_response["joint_move"]()

    def _checked_goal(self, values: list[float]) -> np.ndarray:
        try:
            q = self._vector("joints", values)
        except ParameterError as exc:
            raise self._rospy.ServiceException(str(exc)) from None
        if not self.arm.limits.contains(q):
            raise self._rospy.ServiceException(f"joints {q} outside the joint limits")
        return q

    def _on_go_home(self, _req):  # noqa: ANN001, ANN202
        with self.lock:
            self.mode = "move"
            home = home_within_limits(self.robot)
            self.arm.move_to(home, blocking=False)
        while not self._rospy.is_shutdown():  # blocking, as the real node's go_home
            with self.lock:
                q, qdot = self.arm.joint_positions(), self.arm.joint_velocities()
            if np.linalg.norm(q - home) < 1e-3 and np.linalg.norm(qdot) < 1e-3:
                break
            time.sleep(0.01)
        return self._empty()

    def _on_hold(self, req):  # noqa: ANN001, ANN202
        with self.lock:
            if req.hold:
                self.arm.stop()  # hold where it is
                self.mode = "hold"
            else:
                self.idle()
                self.mode = "idle"
        return self._srv_response["hold"]()

    def _on_gravity(self, req):  # noqa: ANN001, ANN202
        with self.lock:
            self._set_gravity(bool(req.gravity))
        return self._srv_response["gravity"]()

    # --- control loop ---------------------------------------------------------------------
    def _stream_live(self) -> bool:
        return self.clock.now() - self.last_stream <= STREAM_TIMEOUT

    def _control_tick(self) -> None:
        if self.mode in ("velocity", "position") and not self._stream_live():
            self.arm.stop()  # hold the current position
            self.mode = "hold"
        self.clock.tick()

    def ros_time(self, instant: float) -> float:
        """The ROS time (s) of the simulated ``instant``: what its messages are stamped."""
        if self.sim_time:
            return instant
        return time.time() - (self.clock.now() - instant)

    def _publish(self) -> None:
        q, qdot = self.arm.joint_positions(), self.arm.joint_velocities()
        stamp = self._rospy.Time.from_sec(self.ros_time(self.clock.now()))
        if self.pub_clock is not None and self.clock.now() >= self._clock_due:
            self._clock_due = self.clock.now() + CLOCK_PERIOD - self.clock.period / 2
            self._clock_msg.clock = stamp
            self.pub_clock.publish(self._clock_msg)
        js = self._joint_state
        js.header.stamp, js.position, js.velocity = stamp, q.tolist(), qdot.tolist()
        js.effort = self.efforts().tolist()
        self.pub_joints.publish(js)
        T = self.arm.subset.chain.fk(self.arm.subset.expand(q))
        pose = self._pose
        pose.header.stamp = stamp
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = T[:3, 3]
        o = pose.pose.orientation
        o.x, o.y, o.z, o.w = Rotation.from_matrix(T[:3, :3]).as_quat()
        self.pub_pose.publish(pose)

    def spin(self, duration: float | None = None) -> None:
        """Run the control loop at wall-clock pace (or slower: see ``ready``) until ROS shuts
        down (or ``duration`` seconds)."""
        start = time.perf_counter()
        while not self._rospy.is_shutdown():
            with self.lock:
                if self.ready():
                    self._control_tick()
                self._publish()
                now = self.clock.now()
            if duration is not None and time.perf_counter() - start >= duration:
                return
            self.pacer.wait(now)


def home_within_limits(robot: RobotDescription) -> np.ndarray:
    """Home, clamped into the joint limits (the WAM's home J4 = 3.13 rests past its 3.1 limit)."""
    return np.clip(robot.home, robot.lower, robot.upper)


def simulated_wam(robot: RobotDescription) -> SimArm:
    """A kinematic WAM with every joint active, at home, on a 500 Hz clock."""
    home = home_within_limits(robot)
    return SimArm(ActiveSubset(robot, range(robot.dof), locked=home), home, SimClock(0.002))
