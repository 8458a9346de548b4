"""An ``Arm`` over ROS: speaks Barrett's wam_node interface (real robot or ``uvs ros sim-wam``).

Position control through the ``joint_move`` service; velocity control by publishing
``jnt_vel_cmd`` at a steady rate, well inside the node's 0.3 s timeout. Joint vectors are in
active-joint space; the locked joints are commanded at the positions read when the client started.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Sequence

import numpy as np

from uvs.clock import WallClock
from uvs.errors import ParameterError, finite_vector, positive
from uvs.protocols import JointLimits
from uvs.robots import RobotDescription
from uvs.ros.env import check_master, import_ros
from uvs.ros.messages import load

log = logging.getLogger(__name__)


class StaleData(RuntimeError):
    """The robot's joint states stopped arriving."""


class DriverFault(RuntimeError):
    """The wam_node did not serve a request (it died or refused)."""


class WamClient:
    """A WAM (any DOF, any active joints) driven through a wam_node."""

    def __init__(
        self,
        robot: RobotDescription,
        active_joints: Sequence[int],
        *,
        namespace: str = "/wam",
        rate: float = 50.0,
        stale_after: float = 0.5,
        connect_timeout: float = 5.0,
        node_name: str | None = "uvs_wam_client",
    ):
        self.robot, self.ns = robot, namespace.rstrip("/")
        self.dof = robot.dof
        self.active_joints = tuple(int(j) for j in active_joints)
        if not self.active_joints or any(not 0 <= j < self.dof for j in self.active_joints):
            raise ParameterError("active_joints", active_joints, f"indices in 0..{self.dof - 1}")
        self.joint_names = tuple(robot.names[j] for j in self.active_joints)
        idx = list(self.active_joints)
        self.limits = JointLimits(
            np.asarray(robot.lower)[idx],
            np.asarray(robot.upper)[idx],
            np.asarray(robot.velocity_limits)[idx],
        )
        self.rate = positive("rate", rate)
        if self.rate < 10:
            raise ParameterError("rate", rate, "at least 10 Hz (the node holds after 0.3 s)")
        self.stale_after = positive("stale_after", stale_after)
        self.clock = WallClock()  # move_to waits on it (a GUI's clock keeps its window live)
        self._lock = threading.Lock()
        self._state: tuple[float, np.ndarray, np.ndarray] | None = None
        self._velocity: np.ndarray | None = None  # full-length command while streaming

        check_master(timeout=min(3.0, connect_timeout))
        rospy = self._rospy = import_ros("rospy")
        from sensor_msgs.msg import JointState

        msgs, srvs = load("wam_msgs"), load("wam_srvs")
        self._msgs = msgs
        if node_name is not None and not rospy.core.is_initialized():
            rospy.init_node(node_name, anonymous=True, disable_signals=True)
        rospy.Subscriber(f"{self.ns}/joint_states", JointState, self._on_state, queue_size=1)
        self._pub = rospy.Publisher(f"{self.ns}/jnt_vel_cmd", msgs.RTJointVel, queue_size=1)
        try:
            rospy.wait_for_service(f"{self.ns}/joint_move", timeout=connect_timeout)
        except rospy.ROSException:
            raise StaleData(
                f"no {self.ns}/joint_move service within {connect_timeout} s: is wam_node running?"
            ) from None
        self._joint_move = rospy.ServiceProxy(f"{self.ns}/joint_move", srvs.JointMove)
        deadline = time.monotonic() + connect_timeout
        while self._state is None:
            if time.monotonic() > deadline:
                raise StaleData(f"no {self.ns}/joint_states within {connect_timeout} s")
            time.sleep(0.01)
        self.locked = self._full_positions()
        self._timer = rospy.Timer(rospy.Duration(1.0 / self.rate), self._stream)

    def _on_state(self, msg) -> None:  # noqa: ANN001 (rospy message)
        if len(msg.position) != self.dof:
            log.error(
                "joint_states with %d positions for a %d-DOF WAM", len(msg.position), self.dof
            )
            return
        with self._lock:
            self._state = (time.monotonic(), np.array(msg.position), np.array(msg.velocity))

    def _full_positions(self) -> np.ndarray:
        with self._lock:
            stamp, q, _ = self._state
        age = time.monotonic() - stamp
        if age > self.stale_after:
            raise StaleData(f"joint_states are {age:.2f} s old (limit {self.stale_after} s)")
        return q.copy()

    def joint_positions(self) -> np.ndarray:
        return self._full_positions()[list(self.active_joints)]

    def _expand(self, name: str, q: np.ndarray, base: np.ndarray) -> np.ndarray:
        full = base.copy()
        full[list(self.active_joints)] = finite_vector(name, q, len(self.active_joints))
        return full

    def move_to(self, q: np.ndarray, blocking: bool = True, timeout: float = 30.0) -> None:
        """``joint_move`` to ``q`` (refused outside the limits); waits until settled if blocking."""
        target = self._expand("q", q, self.locked)
        if not self.limits.contains(target[list(self.active_joints)]):
            raise ParameterError("q", q, f"within {self.limits.lower} .. {self.limits.upper}")
        self.stop()
        try:
            self._joint_move(target.astype(np.float32).tolist())
        except self._rospy.ServiceException as exc:
            raise DriverFault(f"{self.ns}/joint_move failed: {exc}") from None
        deadline = time.monotonic() + timeout
        while blocking:
            with self._lock:
                _, now_q, now_qdot = self._state
            if np.max(np.abs(now_q - target)) < 2e-3 and np.linalg.norm(now_qdot) < 1e-2:
                return
            if time.monotonic() > deadline:
                raise TimeoutError(f"joint_move to {target} did not settle in {timeout} s")
            self._full_positions()  # raises on stale states
            self.clock.sleep(0.005)

    def command_velocity(self, qdot: np.ndarray) -> None:
        """Stream ``qdot`` (active joints; others 0) until the next command or ``stop``."""
        qdot = finite_vector("qdot", qdot, len(self.active_joints))
        too_fast = np.abs(qdot) > self.limits.velocity
        if np.any(too_fast):
            log.warning("velocity %s clipped to the joint limits %s", qdot, self.limits.velocity)
            qdot = np.clip(qdot, -self.limits.velocity, self.limits.velocity)
        full = self._expand("qdot", qdot, np.zeros(self.dof))
        with self._lock:
            if self._velocity is None:  # wam_node applies the first message as zero
                self._pub.publish(self._msgs.RTJointVel(velocities=[0.0] * self.dof))
            self._velocity = full
            self._pub.publish(self._msgs.RTJointVel(velocities=full.tolist()))

    def _stream(self, _event) -> None:  # noqa: ANN001 (rospy timer event)
        with self._lock:  # publish under the lock: a stop() can never be overtaken
            if self._velocity is not None:
                self._pub.publish(self._msgs.RTJointVel(velocities=self._velocity.tolist()))

    def stop(self) -> None:
        """Send zero velocity and end the stream (the node then holds the position)."""
        with self._lock:
            if self._velocity is not None:
                self._velocity = None
                self._pub.publish(self._msgs.RTJointVel(velocities=[0.0] * self.dof))

    def close(self) -> None:
        self.stop()
        self._timer.shutdown()
