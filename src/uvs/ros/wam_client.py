"""An ``ArmDriver`` over ROS: speaks Barrett's wam_node interface (real robot or ``uvs ros
sim-wam``).

Position control through the ``joint_move`` service; velocity control by publishing
``jnt_vel_cmd`` at a steady rate, well inside the node's 0.3 s timeout. Joint vectors are in
active-joint space; the locked joints are commanded at the positions read when the client started.

Nothing blocks without a bound: a service call that does not return within ``service_timeout``
and a move that does not settle within its trapezoid's time (at wam_node's move speed) plus a
margin are :class:`DriverFault`; joint states older than ``stale_after`` are :class:`StaleData`,
and the velocity stream itself ends (one zero command, then nothing) as soon as they are.

Time: a node on simulated time (``/use_sim_time``, ``/clock``) runs on ROS time: the stream's
rate, how long a run's velocity step lasts (:attr:`WamClient.clock`) and how long a move may take
to settle, so a simulation slower than real time moves the arm as the real one; the client starts
once /clock has reached it (ROS time is 0 until then). Staleness stays on the wall clock: the
simulation publishes joint states even while its clock waits for a camera frame, so stale ones
mean it died, and a clock that stands still for :data:`~uvs.sim.pacing.CLOCK_STALL` s means it
hangs (:class:`~uvs.sim.pacing.FollowedClock`).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from uvs.clock import CLOCK_STALL, FollowedClock, WallClock
from uvs.errors import DriverFault, Fault, ParameterError, StaleData, positive
from uvs.hardware.joint_states import ActiveJoints, LatestJointState
from uvs.robots import RobotDescription
from uvs.ros import inputs
from uvs.ros.env import check_master, import_ros, init_node
from uvs.ros.messages import load
from uvs.safety.config import STALE_AFTER

log = logging.getLogger(__name__)

NAMESPACE = "/wam"  # wam_node's

# libbarrett's moveTo defaults (wam_node's joint_move): rad/s along the joint-space line, rad/s^2
MOVE_SPEED, MOVE_ACCEL = 0.5, 0.5
SETTLE_MARGIN = (2.0, 5.0)  # a move must settle within factor x its trapezoid's time + s
SETTLE_CAP = 120.0  # s: the longest settle wait, whatever the move


def move_time(distance: float, speed: float = MOVE_SPEED, accel: float = MOVE_ACCEL) -> float:
    """Duration of a trapezoidal move of ``distance`` (rad along the line) from rest to rest."""
    if distance < speed**2 / accel:  # never reaches full speed
        return 2.0 * float(np.sqrt(distance / accel))
    return distance / speed + speed / accel


def settle_timeout(distance: float) -> float:
    """How long a ``joint_move`` of ``distance`` may take to settle."""
    factor, margin = SETTLE_MARGIN
    return min(SETTLE_CAP, factor * move_time(distance) + margin)


def bounded_call(what: str, call: Callable[[], Any], timeout: float) -> Any:
    """``call()`` on a worker thread; :class:`DriverFault` naming ``what`` if it raises or does
    not return within ``timeout`` s (a hung call is left to its daemon thread)."""
    done, outcome = threading.Event(), {}

    def work() -> None:
        try:
            outcome["value"] = call()
        except Exception as exc:  # handed to the caller
            outcome["error"] = exc
        finally:
            done.set()

    threading.Thread(target=work, name=f"uvs-{what}", daemon=True).start()
    if not done.wait(timeout):
        raise DriverFault(f"{what} did not answer within {timeout:g} s: is the wam_node hung?")
    if "error" in outcome:
        raise DriverFault(f"{what} failed: {outcome['error']}")
    return outcome.get("value")


class WamClient:
    """A WAM (any DOF, any active joints) driven through a wam_node."""

    def __init__(
        self,
        robot: RobotDescription,
        active_joints: Sequence[int],
        *,
        namespace: str = NAMESPACE,
        rate: float = 50.0,
        stale_after: float = STALE_AFTER,
        connect_timeout: float = 5.0,
        service_timeout: float = 5.0,
        node_name: str | None = "uvs_wam_client",
    ) -> None:
        self.robot, self.ns = robot, namespace.rstrip("/")
        self.dof = robot.dof
        self.joints = ActiveJoints(robot, active_joints)
        self.active_joints, self.joint_names = self.joints.indices, self.joints.names
        self.limits = self.joints.limits
        self.rate = positive("rate", rate)
        if self.rate < 10:
            raise ParameterError("rate", rate, "at least 10 Hz (the node holds after 0.3 s)")
        self.service_timeout = positive("service_timeout", service_timeout)
        self._lock = threading.Lock()
        self.refused = inputs.Refusals(f"{self.ns}/joint_states")
        self._states = LatestJointState(
            f"{self.ns}/joint_states", stale_after, self.refused, self._lock
        )
        self.stale_after = self._states.stale_after
        self._velocity: np.ndarray | None = None  # full-length command while streaming

        check_master(timeout=min(3.0, connect_timeout))
        rospy = import_ros("rospy")
        from sensor_msgs.msg import JointState

        msgs, srvs = load("wam_msgs"), load("wam_srvs")
        self._msgs = msgs
        if node_name is not None:
            init_node(node_name, anonymous=True)
        # the run waits on it (a GUI run shows its frames meanwhile); move deadlines are on it too,
        # on simulated time with its watchdogs (stale joint states, a clock that hangs)
        if rospy.rostime.is_wallclock():
            self.clock = WallClock()
            self._now = self.clock.now
        else:
            self.clock = FollowedClock(
                rospy.get_time, CLOCK_STALL, StaleData, alive=self._full_positions
            )
            self._now = self.clock.check
        rospy.Subscriber(f"{self.ns}/joint_states", JointState, self._on_state, queue_size=1)
        self._pub = rospy.Publisher(f"{self.ns}/jnt_vel_cmd", msgs.RTJointVel, queue_size=1)
        try:
            rospy.wait_for_service(f"{self.ns}/joint_move", timeout=connect_timeout)
        except rospy.ROSException:
            raise DriverFault(
                f"no {self.ns}/joint_move service within {connect_timeout} s: is wam_node running?"
            ) from None
        self._joint_move = rospy.ServiceProxy(f"{self.ns}/joint_move", srvs.JointMove)
        self._hold = rospy.ServiceProxy(f"{self.ns}/hold_joint_pos", srvs.Hold)
        self._moving = False  # a joint_move may be under way (stop holds the arm where it is)
        deadline = time.monotonic() + connect_timeout
        while (missing := self._missing(f"within {connect_timeout} s")) is not None:
            if time.monotonic() > deadline:
                raise missing
            time.sleep(0.01)
        self.locked = self._full_positions()
        self._timer = rospy.Timer(rospy.Duration(1.0 / self.rate), self._stream)

    def _missing(self, within: str) -> Fault | None:
        """What the client waits for before it may drive the arm (the error if it never comes):
        on simulated time the clock (ROS time is 0 until the first /clock message: a wait or a
        deadline taken from it would end at once), the states, and the node connected to the
        velocity stream (before that, commands would be lost: on a busy machine the connection
        can take seconds)."""
        rospy = import_ros("rospy")
        if not rospy.rostime.is_wallclock() and rospy.get_rostime().is_zero():
            clock = rospy.resolve_name("/clock")
            return StaleData(f"no {clock} {within}: is the simulation (/use_sim_time) running?")
        if (missing := self._states.missing(within)) is not None:
            return missing
        if not self._pub.get_num_connections():
            return DriverFault(
                f"nothing subscribes {self.ns}/jnt_vel_cmd {within}: is wam_node running?"
            )
        return None

    def _on_state(self, msg) -> None:  # noqa: ANN001 (rospy message)
        try:
            q, qdot = inputs.joint_state(msg, self.dof)
        except inputs.Refused as exc:
            self.refused(exc)
            return
        with self._lock:
            self._states.put(q, qdot)

    def _full_positions(self) -> np.ndarray:
        return self._states.positions()

    def joint_positions(self) -> np.ndarray:
        return self.joints.of(self._full_positions())

    def move_to(self, q: np.ndarray, blocking: bool = True) -> None:
        """``joint_move`` to ``q`` (refused outside the limits); if blocking, waits until settled
        (within :func:`settle_timeout` of the move)."""
        target = self.joints.target(q, self.locked)
        self.stop()
        start = self._full_positions()  # StaleData: no move from an unknown position
        request = target.astype(np.float32).tolist()
        move = f"{self.ns}/joint_move"
        self._moving = True
        bounded_call(move, lambda: self._joint_move(request), self.service_timeout)
        timeout = settle_timeout(float(np.linalg.norm(target - start)))
        deadline = self._now() + timeout
        while blocking:
            now_q = self._full_positions()  # raises on stale states
            with self._lock:
                now_qdot = self._states.reading.qdot
            still = now_qdot is None or np.linalg.norm(now_qdot) < 1e-2
            if np.max(np.abs(now_q - target)) < 2e-3 and still:
                self._moving = False
                return
            if self._now() > deadline:
                raise DriverFault(
                    f"{self.ns}/joint_move to {np.round(target, 3).tolist()} did not settle "
                    f"within {timeout:.1f} s"
                )
            time.sleep(0.005)  # not the clock: this may run on a worker thread (no GUI)

    def command_velocity(self, qdot: np.ndarray) -> None:
        """Stream ``qdot`` (active joints; others 0) until the next command or ``stop``."""
        full = self.joints.velocity(qdot)
        with self._lock:
            if (stale := self._states.stale()) is not None:
                self._end_stream()
                raise stale
            if self._velocity is None:  # wam_node applies the first message as zero
                self._pub.publish(self._msgs.RTJointVel(velocities=[0.0] * self.dof))
            self._velocity, self._moving = full, False  # the node: velocity beats a move
            self._pub.publish(self._msgs.RTJointVel(velocities=full.tolist()))

    def _stream(self, _event) -> None:  # noqa: ANN001 (rospy timer event)
        with self._lock:  # publish under the lock: a stop() can never be overtaken
            if self._velocity is None:
                return
            if (stale := self._states.stale()) is not None:
                log.error("%s; velocity stream stopped", stale)
                self._end_stream()
            else:
                self._pub.publish(self._msgs.RTJointVel(velocities=self._velocity.tolist()))

    def _end_stream(self) -> None:
        """Zero velocity once and no more stream (call under the lock)."""
        if self._velocity is not None:
            self._velocity = None
            self._pub.publish(self._msgs.RTJointVel(velocities=[0.0] * self.dof))

    def stop(self) -> None:
        """Send zero velocity and end the stream (the node then holds the position); a
        ``joint_move`` under way is ended by ``hold_joint_pos(true)`` (logged if that fails:
        stop is called while a run ends and must not replace its reason)."""
        with self._lock:
            self._end_stream()
        if self._moving:
            self._moving = False
            try:
                hold = f"{self.ns}/hold_joint_pos"
                bounded_call(hold, lambda: self._hold(True), self.service_timeout)
            except DriverFault as exc:
                log.error("could not stop a joint_move: %s", exc)

    def close(self) -> None:
        self.stop()
        self._timer.shutdown()
