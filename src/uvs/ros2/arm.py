"""An ``ArmDriver`` over ros2_control's standard controllers (any arm: UR, Franka, Kinova, the
simulated system), through exactly one of them: the one a lab's driver can run.

``interface="trajectory"`` (the default) drives the joint trajectory controller only: a move is
one trajectory to its target, a velocity is short segments that end at rest
(:func:`~uvs.ros2.segments.velocity_segment`), re-sent while the command holds, each replacing
the last, and a stop is a trajectory to rest; if this process dies, the arm is at rest within
one segment. ``interface="velocity"`` drives the forward velocity controller only, moves
included (a velocity profile with feedback on the joint states until settled, within a
deadline); a forward controller keeps its last command forever, so the client's watchdog sends
zeros once its joint states are older than ``stale_after``, but nothing stops the arm if the
process dies: a warning says so when the arm is created. Commands go out from a thread of the
client's own at ``rate`` Hz of wall time, not an rclpy timer (every executor wake costs the
process Python under the GIL, which the servo thread's wake-ups then wait on). A controller that
is not there (nothing subscribes to its topic) or does not bring a move to its target (loaded
but inactive: exploration moves before any velocity step) is a :class:`DriverFault` naming it
and the command that activates it. :attr:`Ros2Arm.watches` (the UVS node adds its camera's
staleness) run before every command, while a move settles and on every stream tick, given the
arm's :attr:`~Ros2Arm.stopping` time: the first Fault brings the arm to rest at once, so a camera
lost during a long exploratory move stops it within a tick, and at rest by its staleness limit,
not at the move's end. Every wait is bounded; every failure is a :class:`~uvs.errors.Fault`.

Joint states (``controllers.joint_states``, picked by name, in any order; other joints ignored)
are the newest received (:class:`~uvs.ros2.polled.Polled`); their age counts from their
reception by the middleware on the wall clock, not from their header stamp: the stamp is on the
driver's clock (another host's, or a simulation's ROS time, which stands still while it waits
for a camera frame), and the reception already counts this process' own delays. On a node with
``use_sim_time`` a run's waits (:attr:`Ros2Arm.clock`) and a trajectory move's deadline are on the
node's ROS time, and the client starts once /clock has reached it (ROS time is 0 until then); one
whose clock stands still for :data:`~uvs.sim.pacing.CLOCK_STALL` s hangs.

Long because both interfaces share the state, the stream and its watchdogs under one lock.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Sequence

import numpy as np

from uvs.clock import CLOCK_STALL, FollowedClock, WallClock
from uvs.errors import DriverFault, Fault, ParameterError, StaleData, choice, in_range, positive
from uvs.hardware.joint_states import ActiveJoints, LatestJointState
from uvs.robots import RobotDescription
from uvs.ros2 import inputs, segments
from uvs.ros2.controllers import Controllers, activation
from uvs.ros2.polled import Polled
from uvs.safety.config import STALE_AFTER

log = logging.getLogger(__name__)

INTERFACES = ("trajectory", "velocity")
SETTLED = 2e-3  # rad: a move is done within this of its target
STILL = 1e-2  # rad/s: ... and with joints slower than this
SETTLE_MARGIN = (2.0, 3.0)  # a move must settle within factor x its planned time + s
LEAD = 0.05  # s: the most a state is moved on by its age to where the arm is now
MIN_MOVE_TIME = 0.2  # s: the shortest move planned
# s of delays zeros to a velocity controller allow for: a stream tick late, the graph's clock
# and the zeros' flight (0.05-0.1 s seen beside two CPU hogs on 2 cores)
DELAY = 0.1


def move_time(delta: np.ndarray, velocity: np.ndarray, speed: float) -> float:
    """Time of a smooth rest-to-rest move by ``delta``: every joint under ``speed`` x its limit
    on average, 1.5x that at the peak of a minimum-jerk-like profile."""
    return max(MIN_MOVE_TIME, 1.5 * float(np.max(np.abs(delta) / (speed * velocity))))


class Ros2Arm:
    """An arm with ``robot``'s limits behind ``controllers``' ``interface`` controller, driven on
    rclpy ``node``.

    Joint vectors are in active-joint space; the other joints are held at the positions read when
    the client connected. :attr:`speed` (a fraction of the joint speed limits) times the moves.
    """

    def __init__(
        self,
        node,  # noqa: ANN001 (a spinning rclpy Node)
        robot: RobotDescription,
        active_joints: Sequence[int],
        controllers: Controllers,
        *,
        interface: str = "trajectory",
        rate: float = 50.0,
        stale_after: float = STALE_AFTER,
        connect_timeout: float = 5.0,
        speed: float = 0.5,
    ) -> None:
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

        self.node, self.robot, self.controllers = node, robot, controllers
        self.dof = robot.dof
        if len(controllers.joints) != self.dof:
            raise ParameterError(
                "joints", list(controllers.joints), f"{self.dof} names (the {robot.name}'s joints)"
            )
        self.joints = ActiveJoints(robot, active_joints, controllers.joint_names)
        self.active_joints, self.joint_names = self.joints.indices, self.joints.names
        self.limits = self.joints.limits
        self.interface = choice("interface", interface, INTERFACES)
        velocity = interface == "velocity"
        if not velocity and controllers.trajectory is None:
            raise ParameterError(  # a forward position controller's commands would jump
                "interface", interface, "'velocity' (no trajectory controller is named)"
            )
        self._names = list(controllers.joint_names)
        self._full_limits = np.asarray(robot.velocity_limits, float)
        self.rate = in_range("rate", rate, 10.0, 1000.0)
        self.speed = speed
        stale_after = positive("stale_after", stale_after)  # before subscribing
        self._lock = threading.Lock()
        self.refused = inputs.Refusals(controllers.joint_states)
        self._polled = Polled(node, JointState, controllers.joint_states)
        self._states = LatestJointState(
            self._polled.subscription.topic_name, stale_after, self.refused, self._lock, self._take
        )
        self.stale_after = self._states.stale_after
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
        self.controller = controllers.velocity if velocity else controllers.trajectory
        other = controllers.trajectory or controllers.position if velocity else controllers.velocity
        self._activate = activation(self.controller, other)
        self._Float64MultiArray = Float64MultiArray
        self._trajectory = (JointTrajectory, JointTrajectoryPoint)
        self._velocity: np.ndarray | None = None  # full-length command while it holds
        self._goal: tuple[np.ndarray, float] | None = None  # velocity interface: target, deadline
        self._sent = np.zeros(self.dof)  # velocity interface: the last velocity sent
        self._moving = False  # trajectory interface: a move may be under way
        self._failure: DriverFault | None = None  # a move's (velocity interface)
        # checks that raise a Fault when the arm must not go on (e.g. the camera's staleness),
        # given the time it takes to stop (a watch faults that long before its input's limit),
        # else return when their input goes stale (s, node clock): run before a command, while
        # a move settles and on every stream tick while one holds
        self.watches: list[Callable[[float], float]] = []
        self._deadline = np.inf  # the watches' soonest: velocity segments end at rest by it
        # s from a watch's fault to the arm at rest: a stop goes out within a stream tick and a
        # trajectory to rest takes its ramp (its stamp and the deadline its segments keep make
        # up for the graph's delays); zeros to a velocity controller are delayed by the graph
        self.stopping = 1.0 / self.rate + (DELAY if velocity else segments.RAMP)
        kind = Float64MultiArray if velocity else JointTrajectory
        topic = controllers.velocity_topic if velocity else controllers.position_topic
        self._pub = node.create_publisher(kind, topic, 10)
        self.topic = self._pub.topic_name
        if velocity:
            log.warning(
                "driving %s: a forward controller keeps its last command, so if this process "
                "dies while the arm moves, the arm goes on until the lab stops it (while it "
                "lives, stale joint states send zeros); interface='trajectory' stops by itself",
                self.controller,
            )
        try:
            self._connect(connect_timeout)
        except Fault:
            self.close()
            raise
        self.locked = self._full_positions()
        self._closed = threading.Event()
        self._streamer = threading.Thread(target=self._streaming, name="uvs-stream", daemon=True)
        self._streamer.start()

    @property
    def speed(self) -> float:
        """The fraction (0, 1] of the joint speed limits the next moves are timed by."""
        return self._speed

    @speed.setter
    def speed(self, value: float) -> None:
        self._speed = in_range("speed", value, 0.0, 1.0, low_open=True)

    def _node_time(self) -> float:
        """The node's clock (ROS time on use_sim_time), without the followed clock's watchdogs
        (they take the lock): a velocity move's deadline."""
        return self.node.get_clock().now().nanoseconds * 1e-9

    def _connect(self, timeout: float) -> None:
        """Wait for a usable state and, on ROS time, the clock; then for the controller's
        subscription (the errors name what never came)."""
        deadline = time.monotonic() + timeout
        while (missing := self._missing(f"within {timeout} s")) is not None:
            if time.monotonic() > deadline:
                raise missing
            time.sleep(0.01)
        while self._pub.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                raise DriverFault(
                    f"nothing subscribes to {self.topic} within {timeout} s: is {self.controller}"
                    f" loaded and active? ({self._activate})"
                )
            time.sleep(0.01)

    # --- readings -------------------------------------------------------------------------
    def _take(self) -> None:
        """Take the newest joint state if one arrived since the last (under the lock)."""
        taken = self._polled.take()
        if taken is None:
            return
        msg, arrived = taken
        try:
            q, qdot = inputs.joint_state(msg, self._names)
        except inputs.Refused as exc:
            self.refused(exc)
            return
        self._states.put(q, qdot, msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, arrived)

    def _missing(self, within: str) -> StaleData | None:
        """What the arm waits for before it may be driven (the error if it never comes): on ROS
        time the clock (0 until the first /clock message: a wait or a deadline taken from it
        would end at once), and a usable joint state."""
        if isinstance(self.clock, FollowedClock) and not self.node.get_clock().now().nanoseconds:
            return StaleData(f"no /clock {within}: is the simulation (use_sim_time) running?")
        return self._states.missing(within)

    def _now_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Where the arm is now and its velocity, from the newest state moved on by its age on
        the controllers' clock (the node's now - the state's stamp: ROS time on a simulation,
        which may run slower than the wall clock), at most :data:`LEAD` (hosts' clocks apart);
        under the lock. The velocity is the command's when the states carry none."""
        _, q, qdot, stamp = self._states.reading
        if qdot is None:
            qdot = np.zeros(self.dof) if self._velocity is None else self._velocity
        return q + qdot * float(np.clip(self._node_time() - stamp, 0.0, LEAD)), qdot

    def _full_positions(self) -> np.ndarray:
        return self._states.positions()

    def joint_positions(self) -> np.ndarray:
        return self.joints.of(self._full_positions())

    # --- commands -------------------------------------------------------------------------
    def _send_velocity(self, full: np.ndarray) -> None:
        self._sent = full
        self._pub.publish(self._Float64MultiArray(data=full.tolist()))

    def _send_trajectory(self, points: list[segments.Point], stamped: bool = False) -> None:
        """``points`` from their arrival, or (``stamped``) from now on the node's clock: a
        velocity segment, which then ends at rest when planned whatever its flight took (one
        that arrives after its end is refused, and the last one ends by itself). Moves and stops
        start on arrival: a late stop must not be refused, leaving a move running."""
        stamp = self._node_time() if stamped else 0.0
        self._pub.publish(segments.message(*self._trajectory, self._names, points, stamp))

    def move_to(self, q: np.ndarray, blocking: bool = True) -> None:
        """Move to ``q`` (refused outside the limits) in a time set by :attr:`speed`; if
        blocking, wait until it is there and still, within :data:`SETTLE_MARGIN` of that."""
        target = self.joints.target(q, self.locked)
        self._watch()
        start = self._full_positions()  # StaleData: no move from an unknown position
        duration = move_time(target - start, self._full_limits, self.speed)
        factor, margin = SETTLE_MARGIN
        bound = factor * duration + margin
        with self._lock:
            self._velocity = None
            if self.interface == "velocity":
                self._goal, self._failure = (target, self._node_time() + bound), None
            else:
                self._moving = True
                self._send_trajectory([(duration, target, np.zeros(self.dof))])
        if blocking:
            self._settle(target, bound)

    def _watch(self) -> None:
        """Run the watches and keep their soonest deadline; the first Fault ends any command
        (the arm to rest) and is raised."""
        try:
            self._deadline = min((watch(self.stopping) for watch in self.watches), default=np.inf)
        except Fault:
            with self._lock:
                self._end()
            raise

    def _settle(self, target: np.ndarray, bound: float) -> None:
        deadline = self._now() + bound
        while True:
            self._watch()
            now_q = self._full_positions()
            with self._lock:
                qdot, goal, failure = self._states.reading.qdot, self._goal, self._failure
            if failure is not None:
                raise failure
            still = qdot is None or float(np.max(np.abs(qdot))) < STILL
            if goal is None and float(np.max(np.abs(now_q - target))) < SETTLED and still:
                self._moving = False
                return
            if self._now() > deadline:
                self.stop()
                raise DriverFault(
                    f"{self.topic}: no arrival at {np.round(target, 3).tolist()} within "
                    f"{bound:.1f} s: is {self.controller} active? ({self._activate})"
                )
            time.sleep(0.005)

    def command_velocity(self, qdot: np.ndarray) -> None:
        """Hold ``qdot`` (active joints; the others 0) until the next command or ``stop``."""
        full = self.joints.velocity(qdot)
        self._watch()
        with self._lock:
            if (stale := self._states.stale()) is not None:
                self._end()
                raise stale
            self._velocity, self._goal, self._moving = full, None, False
            self._send()

    def _send(self) -> None:
        """The command that holds, once (under the lock)."""
        if self.interface == "velocity":
            self._send_velocity(self._velocity)
        else:
            until = self._deadline - self._node_time()  # at rest when an input goes stale
            segment = segments.velocity_segment(*self._now_state(), self._velocity, until)
            self._send_trajectory(segment, stamped=True)

    def _streaming(self) -> None:
        period = 1.0 / self.rate
        while not self._closed.wait(period):
            try:
                self._tick(period)
            except Exception:  # the stream must go on (and the arm stop) whatever one tick did
                log.exception("the command stream's tick failed")

    def _tick(self, period: float) -> None:
        """Re-send the command that holds, or the next velocity of a move; once the states are
        stale, end the command (zeros to the velocity controller)."""
        with self._lock:  # publish under the lock: a stop() is never overtaken
            if self._velocity is None and self._goal is None:
                return
            if (stale := self._states.stale()) is not None:
                log.error("%s; commands stopped", stale)
                self._end()
                return
        try:
            self._watch()
        except Fault as exc:
            log.error("%s; commands stopped", exc)
            return
        with self._lock:
            if self._goal is not None:
                self._approach(period)
            elif self._velocity is not None:
                self._send()

    def _approach(self, period: float) -> None:
        """The velocity interface's move: its next velocity, zeros once settled or late."""
        target, deadline = self._goal
        q, qdot = self._now_state()
        error = target - q
        measured = self._states.reading.qdot
        moving = measured is not None and float(np.max(np.abs(measured))) >= STILL
        if float(np.max(np.abs(error))) < SETTLED and not moving:
            self._goal = None
            self._send_velocity(np.zeros(self.dof))
        elif self._node_time() > deadline:
            self._goal = None
            self._send_velocity(np.zeros(self.dof))
            self._failure = DriverFault(
                f"{self.topic}: no arrival at {np.round(target, 3).tolist()} in time: "
                f"is {self.controller} active? ({self._activate})"
            )
            log.error("%s", self._failure)
        else:
            top = self.speed * self._full_limits
            self._send_velocity(segments.approach(error, self._sent, top, period))

    def _end(self) -> None:
        """No command holds any more (under the lock): the velocity controller gets zeros, the
        trajectory controller a stop to rest from where the arm is."""
        held = self._velocity is not None or self._goal is not None or self._moving
        self._velocity = self._goal = None
        self._moving = False
        if not held:
            return
        if self.interface == "velocity":
            self._send_velocity(np.zeros(self.dof))
        elif time.monotonic() - self._states.reading.arrived <= self.stale_after:
            until = self._deadline - self._node_time()  # no later than the segments would rest
            self._send_trajectory(segments.to_rest(*self._now_state(), until))
        else:  # where it is is unknown: a segment ends at rest by itself
            log.error("no stop sent to %s: the joint states are stale", self.controller)

    def stop(self) -> None:
        """End any command or move: zero velocity, or a trajectory to rest where the arm is."""
        with self._lock:
            self._take()
            self._end()

    def close(self) -> None:
        """Stop, then leave the graph (the node stays the caller's)."""
        if self._states.reading is not None:
            self.stop()
        streamer = getattr(self, "_streamer", None)
        if streamer is not None:
            self._closed.set()
            streamer.join(timeout=1.0)
        self.node.destroy_publisher(self._pub)
        self._polled.close()
