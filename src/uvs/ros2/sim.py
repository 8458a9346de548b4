"""A simulated ros2_control arm and RealSense: a simulated arm behind the standard controllers'
topics, its world's camera on realsense2_camera's, paced to wall time.

:class:`SimControl` serves what a controller manager with a joint_state_broadcaster, a
``JointGroupVelocityController`` and a ``joint_trajectory_controller`` (or a forward position
controller) serves, with the real drivers' rules:

- ``joint_states``: names (with the ``tf_prefix``) in sorted order (the broadcaster's order is
  the hardware's, not the controller's);
- exactly one of the velocity and the position-side controller is *active* (ur_robot_driver
  starts the trajectory controller; position and velocity command interfaces exclude each
  other): commands to the inactive one are ignored (counted in :attr:`SimControl.ignored`,
  logged once), as a loaded but inactive ros2_control controller does;
- ``<velocity>/commands``: followed until the next command (forward controllers never time
  out: an arm whose client died goes on);
- ``<trajectory>/joint_trajectory``: the points followed in time from the arm's state on
  arrival (:mod:`uvs.ros2.sim_trajectory`), a new trajectory replacing the running one; an empty
  one, or one whose last point moves, is refused, as ros2_controllers' does (not a stop: a
  client stops the arm with a trajectory to rest). On ``sim_time`` a trajectory starts at its
  header stamp (0: on arrival), as the controller's: one that arrives late is followed from
  where it should be by now, one that ends before it arrives is refused; paced to the wall clock
  (which the simulation lags on a loaded machine: the stamps are not on its arm's clock) it
  starts on arrival.

Commands with the wrong length, NaN, unknown or missing joint names, or positions outside the
limits are refused (counted and logged). Camera frames are rendered every ``1 / camera_rate`` s
of simulated time in the loop itself, so the simulation waits for a due frame (slower than real
time on a loaded machine, never a skipped frame); with ``real_time`` a frame that falls due while
the loop is more than a frame period behind the wall clock is dropped instead (counted in
:attr:`SimControl.dropped`). Images go out reliable or best-effort (``image_reliability``:
realsense2_camera's ``SENSOR_DATA`` profile), camera_info reliable; ``std_msgs/Bool`` False on
:data:`CAMERA_SWITCH_TOPIC` stops the frames (a camera unplugged), True restarts them. The
real-time factor (simulated seconds per wall second over 5 s) goes out on :data:`FACTOR_TOPIC`
(std_msgs/Float64) every second and to the log every 5 s.

With ``sim_time`` the simulation is the graph's time, as Gazebo's: ``/clock``
(rosgraph_msgs/Clock, simulated time from 0) every control tick, joint states stamped with the
same instants, camera frames stamped with the instant they show, and the node itself on
``use_sim_time``. Its clients
must then run on ``use_sim_time`` too; without it the stamps are the node's wall clock.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable

import numpy as np

from uvs.errors import ParameterError, choice, finite_vector
from uvs.protocols import Camera, Frame
from uvs.ros2 import inputs
from uvs.ros2.camera import NAMESPACE, CameraPublisher
from uvs.ros2.controllers import Controllers
from uvs.ros2.sim_trajectory import JointPath, Waypoint, started, waypoints
from uvs.ros2.task import latched
from uvs.sim.pacing import BEHIND, REAL_TIME_BACKLOG, Pacer

log = logging.getLogger(__name__)

FACTOR_TOPIC = "/uvs/sim/real_time_factor"
CAMERA_SWITCH_TOPIC = "/uvs_sim/camera_enabled"
ACTIVE = ("trajectory", "velocity")  # the position-side controller, or the velocity one


class SimControl:
    """``arm`` (every joint active, on a :class:`~uvs.clock.SimClock`; ``follow``,
    ``command_velocity``) behind ``controllers``' topics on ``node``, the ``active``
    one of them (:data:`ACTIVE`) taking commands; :meth:`start` runs the loop in a thread,
    ``state_rate`` Hz of joint states. ``camera()`` opens the camera, ``close_camera()``
    closes it, both on the loop's thread (a renderer's GL context is that thread's). While
    :attr:`publishing` is clear no joint states go out (a driver that stalled); while
    :attr:`camera_on` is clear no frames do."""

    def __init__(
        self,
        node,  # noqa: ANN001 (a spinning rclpy Node)
        arm,  # noqa: ANN001 (SimArm or MujocoArm with every joint active)
        controllers: Controllers,
        *,
        state_rate: float = 100.0,
        camera: Callable[[], Camera] | None = None,
        close_camera: Callable[[], None] = lambda: None,
        camera_rate: float = 30.0,
        camera_namespace: str = NAMESPACE,
        image_reliability: str = "reliable",
        active: str = "trajectory",
        sim_time: bool = False,
        real_time: bool = False,
    ) -> None:
        from rclpy.parameter import Parameter
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Bool, Float64, Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory

        if len(controllers.joints) != arm.dof:
            raise ParameterError("joints", list(controllers.joints), f"{arm.dof} names")
        self.node, self.arm, self.controllers, self.clock = node, arm, controllers, arm.clock
        self.active = choice("active", active, ACTIVE)
        self.lock = threading.Lock()
        self.publishing, self.camera_on = threading.Event(), threading.Event()
        self.publishing.set()
        self.camera_on.set()
        self.refused = inputs.Refusals("controller commands")
        self.commands = 0  # accepted
        self.ignored = 0  # sent to the inactive controller
        self.frames = 0
        self.dropped = 0  # due while the loop was behind the wall clock (real time only)
        self.real_time = real_time
        self._Clock = Clock
        self._clock = node.create_publisher(Clock, "/clock", 10) if sim_time else None
        if sim_time:  # the node on the graph's time, as Gazebo's
            node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        factor = node.create_publisher(Float64, FACTOR_TOPIC, latched())
        self.pacer = Pacer(
            self.clock.period,
            lambda f: factor.publish(Float64(data=f)),
            name="ros2_control sim",
            forget=REAL_TIME_BACKLOG if real_time else BEHIND,  # real time: catch up by dropping
        )
        names = controllers.joint_names  # with the tf_prefix
        self._order = sorted(range(arm.dof), key=lambda i: names[i])
        self._names = [names[i] for i in self._order]
        self._every = max(1, round(1.0 / (state_rate * self.clock.period)))
        self._JointState = JointState
        self._states = node.create_publisher(JointState, controllers.joint_states, 10)
        node.create_subscription(
            Float64MultiArray, controllers.velocity_topic, self._on_velocity, 10
        )
        if controllers.trajectory is not None:
            node.create_subscription(
                JointTrajectory, controllers.position_topic, self._on_trajectory, 10
            )
        else:
            node.create_subscription(
                Float64MultiArray, controllers.position_topic, self._on_position, 10
            )
        self._open_camera, self._close_camera = camera, close_camera
        self.camera: Camera | None = None
        self._camera_period = 1.0 / camera_rate
        self._next_frame = self.clock.now()
        self._publisher = (
            None
            if camera is None
            else CameraPublisher(node, camera_namespace, reliability=image_reliability)
        )
        node.create_subscription(Bool, CAMERA_SWITCH_TOPIC, self._on_camera_switch, 10)
        self.on_frame: list[Callable[[Frame], None]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="sim-ros2-control", daemon=True)
        self.error: BaseException | None = None  # why the loop died

    # --- commands -------------------------------------------------------------------------
    def _command(self, controller: str, topic: str, apply: Callable[[], None]) -> None:
        if controller != self.active:
            self.ignored += 1
            if self.ignored == 1:  # as ros2_control: the inactive controller takes nothing
                log.warning("%s: the %s controller is not active: ignored", topic, controller)
            return
        try:
            with self.lock:
                apply()
            self.commands += 1
        except (ParameterError, inputs.Refused) as exc:
            self.refused(f"{topic}: {exc}")

    def _inside(self, q: np.ndarray) -> np.ndarray:
        if not self.arm.limits.contains(q):
            raise ParameterError("positions", q, "positions within the joint limits")
        return q

    def _on_velocity(self, msg) -> None:  # noqa: ANN001
        def apply() -> None:
            v = self.arm.limits.velocity
            qdot = finite_vector("velocity", msg.data, self.arm.dof)
            self.arm.command_velocity(np.clip(qdot, -v, v))

        self._command("velocity", self.controllers.velocity_topic, apply)

    def _on_position(self, msg) -> None:  # noqa: ANN001
        def apply() -> None:
            q = self._inside(finite_vector("position", msg.data, self.arm.dof))
            self.arm.move_to(q, blocking=False)  # the simulated arm's own move profile

        self._command("trajectory", self.controllers.position_topic, apply)

    def _on_trajectory(self, msg) -> None:  # noqa: ANN001
        def apply() -> None:
            points = waypoints(msg, self.controllers.joint_names)
            for p in points:
                self._inside(p.q)
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            late = self.clock.now() - stamp if stamp and self._clock is not None else 0.0
            self.arm.follow(JointPath(self._state(), started(points, late)))  # replaces the last

        self._command("trajectory", self.controllers.position_topic, apply)

    def _on_camera_switch(self, msg) -> None:  # noqa: ANN001
        if msg.data:
            self.camera_on.set()
        else:
            self.camera_on.clear()

    def _state(self) -> Waypoint:
        return Waypoint(0.0, self.arm.joint_positions(), self.arm.joint_velocities())

    # --- the loop -------------------------------------------------------------------------
    def _publish_state(self) -> None:
        q, qdot = self.arm.joint_positions(), self.arm.joint_velocities()
        msg = self._JointState(name=self._names)
        if self._clock is None:
            msg.header.stamp = self.node.get_clock().now().to_msg()
        else:
            msg.header.stamp = self._sim_stamp()
        msg.position = q[self._order].tolist()
        msg.velocity = qdot[self._order].tolist()
        self._states.publish(msg)

    def _frame_due(self) -> Frame | None:
        now = self.clock.now()
        if self.camera is None or now < self._next_frame:
            return None
        self._next_frame += self._camera_period
        if not self.camera_on.is_set():
            return None  # unplugged
        if self.real_time and self.pacer.behind(now) > self._camera_period:
            self.dropped += 1  # no time to render it
            return None
        return self.camera.read()

    def _sim_stamp(self):  # noqa: ANN202 (builtin_interfaces/Time)
        from builtin_interfaces.msg import Time

        sec, nanosec = divmod(round(self.clock.now() * 1e9), 1_000_000_000)
        return Time(sec=sec, nanosec=nanosec)

    def _run(self) -> None:
        ticks = 0
        try:
            if self._open_camera is not None:
                self.camera = self._open_camera()
            while not self._stop.is_set():
                with self.lock:
                    frame = self._frame_due()  # rendered on this thread (its GL context)
                    self.clock.tick()
                    if self._clock is not None:
                        self._clock.publish(self._Clock(clock=self._sim_stamp()))
                    if ticks % self._every == 0 and self.publishing.is_set():
                        self._publish_state()
                    now = self.clock.now()
                if frame is not None:  # on /clock: stamped with the instant it shows
                    self._publisher.publish(frame, None if self._clock is None else frame.stamp)
                    self.frames += 1
                    for listener in self.on_frame:
                        listener(frame)
                ticks += 1
                self.pacer.wait(now)
        except BaseException as exc:  # a dead loop must say why
            self.error = exc
            log.exception("the simulated ros2_control loop stopped")
        finally:
            self._close_camera()

    def start(self) -> None:
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)
