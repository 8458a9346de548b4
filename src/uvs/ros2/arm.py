"""An ``ArmDriver`` over ros2_control's standard interfaces (any arm: UR, Franka, Kinova, the
simulated system).

Joint states come from ``/joint_states`` (picked by name, in any order; other joints ignored),
taken when a reading, a command or the watchdog needs the newest (:class:`~uvs.ros2.polled.Polled`:
no executor callback per message; a state's age is from its reception by the middleware).
Velocities go to a ``JointGroupVelocityController`` (``/<velocity>/commands``), streamed at
``rate`` Hz of wall time while a command holds (by a thread of the client's own, not an rclpy
timer: every executor wake costs the process ~0.3 ms of Python under the GIL, which the servo
thread's wake-ups then wait on) and zeros on stop; positions go to a
``joint_trajectory_controller`` (one point, reached in a time set by the joint speed limits) or a
forward position controller. Forward controllers never time out by themselves, so the client's
watchdog sends zeros and ends the stream as soon as its joint states are older than
``stale_after``. Every wait is bounded; every failure is a :class:`~uvs.errors.Fault`.

On a node with ``use_sim_time`` (a simulation's ``/clock``) a run's waits (:attr:`Ros2Arm.clock`)
and a move's deadline are on the node's ROS time, and the client starts once /clock has reached
it (ROS time is 0 until then); staleness stays on the wall clock (the simulation publishes joint
states while its clock waits for a camera frame; one whose clock stands still for
:data:`~uvs.sim.pacing.CLOCK_STALL` s hangs).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Sequence

import numpy as np

from uvs.clock import WallClock
from uvs.errors import Fault, ParameterError, finite_vector, in_range, positive
from uvs.protocols import JointLimits
from uvs.robots import RobotDescription
from uvs.ros2 import inputs
from uvs.ros2.controllers import Controllers
from uvs.ros2.polled import Polled
from uvs.sim.pacing import CLOCK_STALL, FollowedClock

log = logging.getLogger(__name__)

SETTLED = 2e-3  # rad: a move is done within this of its target
STILL = 1e-2  # rad/s: ... and with joints slower than this
SETTLE_MARGIN = (2.0, 3.0)  # a move must settle within factor x its planned time + s
MIN_MOVE_TIME = 0.2  # s: the shortest trajectory sent


class StaleData(Fault):
    """The arm's joint states stopped arriving (or only refused ones arrive)."""


class DriverFault(Fault):
    """The controllers did not do what they were asked in time."""


def move_time(delta: np.ndarray, velocity: np.ndarray, speed: float) -> float:
    """Time of a smooth rest-to-rest move by ``delta``: every joint under ``speed`` x its limit
    on average, 1.5x that at the peak of a minimum-jerk-like profile."""
    return max(MIN_MOVE_TIME, 1.5 * float(np.max(np.abs(delta) / (speed * velocity))))


class Ros2Arm:
    """An arm with ``robot``'s limits behind ``controllers``, driven on rclpy ``node``.

    Joint vectors are in active-joint space; the other joints are held at the positions read when
    the client connected.
    """

    def __init__(
        self,
        node,  # noqa: ANN001 (a spinning rclpy Node)
        robot: RobotDescription,
        active_joints: Sequence[int],
        controllers: Controllers,
        *,
        rate: float = 50.0,
        stale_after: float = 0.5,
        connect_timeout: float = 5.0,
        speed: float = 0.5,
    ):
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory

        self.node, self.robot, self.controllers = node, robot, controllers
        self.dof = robot.dof
        if len(controllers.joints) != self.dof:
            raise ParameterError(
                "joints", list(controllers.joints), f"{self.dof} names (the {robot.name}'s joints)"
            )
        self.active_joints = tuple(int(j) for j in active_joints)
        if not self.active_joints or any(not 0 <= j < self.dof for j in self.active_joints):
            raise ParameterError("active_joints", active_joints, f"indices in 0..{self.dof - 1}")
        self._idx = list(self.active_joints)
        self.joint_names = tuple(controllers.joints[j] for j in self._idx)
        self.limits = JointLimits(
            np.asarray(robot.lower)[self._idx],
            np.asarray(robot.upper)[self._idx],
            np.asarray(robot.velocity_limits)[self._idx],
        )
        self.rate = in_range("rate", rate, 10.0, 1000.0)
        self.stale_after = positive("stale_after", stale_after)
        self.speed = in_range("speed", speed, 0.0, 1.0, low_open=True)
        if node.get_parameter("use_sim_time").value:  # with the watchdogs of the simulation
            ros_clock = node.get_clock()
            self.clock = FollowedClock(
                lambda: ros_clock.now().nanoseconds * 1e-9,
                CLOCK_STALL,
                StaleData,
                alive=self._full_positions,
            )
            self._now = self.clock.check
        else:
            self.clock = WallClock()
            self._now = self.clock.now
        self._Float64MultiArray, self._JointTrajectory = Float64MultiArray, JointTrajectory
        self._lock = threading.Lock()
        self._state: tuple[float, np.ndarray, np.ndarray | None] | None = None
        self._velocity: np.ndarray | None = None  # full-length command while streaming
        self._moving = False  # a position command may be under way
        self.refused = inputs.Refusals("/joint_states")
        self._states = Polled(node, JointState, "/joint_states")
        self._vel_pub = node.create_publisher(Float64MultiArray, controllers.velocity_topic, 10)
        kind = JointTrajectory if controllers.trajectory else Float64MultiArray
        self._pos_pub = node.create_publisher(kind, controllers.position_topic, 10)
        deadline = time.monotonic() + connect_timeout
        while (missing := self._missing(f"within {connect_timeout} s")) is not None:
            if time.monotonic() > deadline:
                self.close()
                raise missing
            time.sleep(0.01)
        self.locked = self._full_positions()
        self._closed = threading.Event()
        self._streamer = threading.Thread(target=self._streaming, name="uvs-stream", daemon=True)
        self._streamer.start()

    # --- readings -------------------------------------------------------------------------
    def _take(self) -> None:
        """Take the newest joint state if one arrived since the last (under the lock)."""
        taken = self._states.take()
        if taken is None:
            return
        msg, arrived = taken
        try:
            q, qdot = inputs.joint_state(msg, self.controllers.joints)
        except inputs.Refused as exc:
            self.refused(exc)
            return
        self._state = (arrived, q, qdot)

    def _missing(self, within: str) -> StaleData | None:
        """What the arm waits for before it may be driven (the error if it never comes): on ROS
        time the clock (0 until the first /clock message: a wait or a deadline taken from it
        would end at once), and a usable joint state."""
        if isinstance(self.clock, FollowedClock) and not self.node.get_clock().now().nanoseconds:
            return StaleData(f"no /clock {within}: is the simulation (use_sim_time) running?")
        with self._lock:
            self._take()
            if self._state is None:
                return StaleData(f"no usable /joint_states {within}{self.refused.note()}")
        return None

    def _age(self) -> float:
        """Seconds since the newest accepted joint state arrived (under the lock)."""
        self._take()
        return time.monotonic() - self._state[0]

    def _stale(self, age: float) -> StaleData:
        return StaleData(
            f"/joint_states are {age:.2f} s old (limit {self.stale_after} s){self.refused.note()}"
        )

    def _full_positions(self) -> np.ndarray:
        with self._lock:
            age, q = self._age(), self._state[1]
        if age > self.stale_after:
            raise self._stale(age)
        return q.copy()

    def joint_positions(self) -> np.ndarray:
        return self._full_positions()[self._idx]

    def _expand(self, name: str, q: np.ndarray, base: np.ndarray) -> np.ndarray:
        full = base.copy()
        full[self._idx] = finite_vector(name, q, len(self._idx))
        return full

    # --- commands -------------------------------------------------------------------------
    def _send_velocity(self, full: np.ndarray) -> None:
        self._vel_pub.publish(self._Float64MultiArray(data=full.tolist()))

    def _send_position(self, target: np.ndarray | None, duration: float = 0.0) -> None:
        """A one-point trajectory to ``target`` (None: an empty one, which holds)."""
        if self.controllers.trajectory is None:
            q = self._full_positions() if target is None else target
            self._pos_pub.publish(self._Float64MultiArray(data=q.tolist()))
            return
        msg = self._JointTrajectory(joint_names=list(self.controllers.joints))
        if target is not None:
            from trajectory_msgs.msg import JointTrajectoryPoint

            point = JointTrajectoryPoint(positions=target.tolist(), velocities=[0.0] * self.dof)
            point.time_from_start.sec = int(duration)
            point.time_from_start.nanosec = int((duration % 1.0) * 1e9)
            msg.points = [point]
        self._pos_pub.publish(msg)

    def move_to(self, q: np.ndarray, blocking: bool = True) -> None:
        """Move to ``q`` (refused outside the limits); if blocking, wait until it is there and
        still, within :data:`SETTLE_MARGIN` of the planned time."""
        target = self._expand("q", q, self.locked)
        if not self.limits.contains(target[self._idx]):
            raise ParameterError("q", q, f"within {self.limits.lower} .. {self.limits.upper}")
        with self._lock:
            self._end_stream()
        start = self._full_positions()  # StaleData: no move from an unknown position
        full_limits = np.asarray(self.robot.velocity_limits)
        duration = move_time(target - start, full_limits, self.speed)
        self._moving = True
        self._send_position(target, duration)
        factor, margin = SETTLE_MARGIN
        deadline = self._now() + factor * duration + margin
        while blocking:
            now_q = self._full_positions()
            with self._lock:
                qdot = self._state[2]
            still = qdot is None or float(np.max(np.abs(qdot))) < STILL
            if float(np.max(np.abs(now_q - target))) < SETTLED and still:
                self._moving = False
                return
            if self._now() > deadline:
                raise DriverFault(
                    f"{self.controllers.position_topic}: no arrival at "
                    f"{np.round(target, 3).tolist()} within {factor * duration + margin:.1f} s"
                )
            time.sleep(0.005)

    def command_velocity(self, qdot: np.ndarray) -> None:
        """Stream ``qdot`` (active joints; the others 0) until the next command or ``stop``."""
        qdot = finite_vector("qdot", qdot, len(self._idx))
        if np.any(np.abs(qdot) > self.limits.velocity):
            log.warning("velocity %s clipped to the joint limits %s", qdot, self.limits.velocity)
            qdot = np.clip(qdot, -self.limits.velocity, self.limits.velocity)
        full = self._expand("qdot", qdot, np.zeros(self.dof))
        with self._lock:
            if (age := self._age()) > self.stale_after:
                self._end_stream()
                raise self._stale(age)
            self._velocity, self._moving = full, False
            self._send_velocity(full)

    def _streaming(self) -> None:
        period = 1.0 / self.rate
        while not self._closed.wait(period):
            self._stream()

    def _stream(self) -> None:
        """Repeat the held velocity; zeros and no more once the states are stale."""
        with self._lock:  # publish under the lock: a stop() is never overtaken
            if self._velocity is None:
                return
            if (age := self._age()) > self.stale_after:
                log.error("%s; velocity stream stopped (zeros sent)", self._stale(age))
                self._end_stream()
            else:
                self._send_velocity(self._velocity)

    def _end_stream(self) -> None:
        """Zeros once and no more stream (under the lock)."""
        if self._velocity is not None:
            self._velocity = None
            self._send_velocity(np.zeros(self.dof))

    def stop(self) -> None:
        """Zero velocity and end the stream; a position move under way is ended (an empty
        trajectory: the controller holds where the arm is)."""
        with self._lock:
            self._end_stream()
        if self._moving:
            self._moving = False
            try:
                self._send_position(None)
            except Fault as exc:  # stale states: nothing to hold at (logged, not raised)
                log.error("could not stop a move: %s", exc)

    def close(self) -> None:
        """Stop, then leave the graph (the node stays the caller's)."""
        if self._state is not None:
            self.stop()
        streamer = getattr(self, "_streamer", None)
        if streamer is not None:
            self._closed.set()
            streamer.join(timeout=1.0)
        for entity in (self._vel_pub, self._pos_pub):
            self.node.destroy_publisher(entity)
        self._states.close()
