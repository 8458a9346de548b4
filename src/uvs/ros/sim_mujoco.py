"""The MuJoCo WAM and its RealSense-like camera behind ROS (``uvs ros sim-wam --physics mujoco``).

The world is the demo's (``uvs.runs.build.demo_world``: 3-DOF scene, textured hand cube, one
RGB-D camera); the wam_node sees every joint. Frames are taken every ``1 / rate`` s of simulated
time: the control loop copies the state of a due frame into the camera's private copy (under the
node's lock, between two ticks) and the camera renders it in its own thread. By default the
simulation waits while the camera is still rendering the previous frame: on a loaded machine it
runs slower than real time rather than skip frames (a real camera never skips them because the
computer is busy; a tracker that sees the region jump between skipped frames may lose it), and
clients on ROS time (``/clock``) see a real arm's motion. The wait covers the frame's way out
(published synchronously: written to every subscriber's connection), so the simulated clock is
never more than a frame period (and the connection's buffers) ahead of the newest frame a
client has. With ``real_time`` it keeps wall-clock
pace instead: a frame that falls due while the camera is busy is dropped (counted in
:attr:`SimRealSense.dropped` and logged).
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass

from uvs.features.task import Task
from uvs.ros.camera_topics import FRAME_BUFFER, CameraPublisher
from uvs.ros.sim_wam_node import SimWamNode
from uvs.ros.task import publish_task
from uvs.sim.mujoco.camera import OffscreenRenderer, RGBDCamera
from uvs.sim.mujoco.driver_view import every_joint
from uvs.sim.mujoco.world import CAMERA_SETS, MujocoArm, MujocoWorld

log = logging.getLogger(__name__)

CAMERA = CAMERA_SETS[1][0]
FRAME_ID = "camera_color_optical_frame"


@dataclass
class MujocoWam:
    """The demo world, a view of its arm with every joint active, and the pick a user would make."""

    world: MujocoWorld
    arm: MujocoArm
    task: Task


def mujoco_wam(world: MujocoWorld, task: Task) -> MujocoWam:
    """``world`` with a view of its arm with every joint active, and the ``task`` to latch."""
    return MujocoWam(world, every_joint(world), task)


class _Snapshot:
    """The simulation time of the copied state (the private camera's clock)."""

    def __init__(self) -> None:
        self.time = 0.0

    def now(self) -> float:
        return self.time

    def sleep(self, seconds: float) -> None:
        raise NotImplementedError("a snapshot clock does not advance")


class SimRealSense:
    """Publishes ``world``'s camera on realsense2_camera's topics at ``rate`` Hz of simulated time,
    each frame stamped ``ros_time(instant)`` of the instant it shows: the simulation asks
    :meth:`ready` before each tick (under ``lock``)."""

    def __init__(
        self,
        world: MujocoWorld,
        lock: threading.Lock,
        namespace: str = "/camera",
        rate: float = 30.0,
        camera: str = CAMERA,
        real_time: bool = False,
        ros_time: Callable[[float], float] = lambda instant: instant,
    ) -> None:
        from uvs.sim.mujoco import mujoco

        self.world, self.lock, self.rate, self.camera = world, lock, rate, camera
        self.real_time, self.ros_time = real_time, ros_time
        # waiting for a frame includes its way out (not with real time: a busy camera drops)
        queue = FRAME_BUFFER if real_time else None
        self.publisher = CameraPublisher(namespace, frame_id=FRAME_ID, queue=queue)
        self.frames = 0  # published
        self.dropped = 0  # fell due while the camera was busy (real time only)
        self._next = world.clock.now()  # simulated time of the next frame
        self._data, self._time = mujoco.MjData(world.arm.model), _Snapshot()  # the copied state
        self._due = threading.Event()  # a copied state waits for its render
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="sim-realsense", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)

    def ready(self) -> bool:
        """Whether the simulation may tick: a due frame's state is copied for the camera; while
        the camera is busy, the frame waits (or, in real time, is dropped), unless the camera
        thread is gone (it must not freeze the arm)."""
        now = self.world.clock.now()
        if now < self._next:
            return True
        if self._due.is_set() and self._thread.is_alive():  # still rendering the last one
            if not self.real_time:
                return False
            self.dropped += 1
            if self.dropped in (1, 10, 100) or self.dropped % 1000 == 0:
                log.warning("the simulated camera dropped %d frames (real time)", self.dropped)
        else:
            source = self.world.arm.data
            self._data.qpos[:], self._data.mocap_pos[:] = source.qpos, source.mocap_pos
            self._time.time = now
            self._due.set()
        self._next += 1.0 / self.rate
        return True

    def _run(self) -> None:
        from uvs.sim.mujoco import mujoco

        world, data = self.world, self._data
        k = world.pinholes[self.camera].intrinsics
        renderer = OffscreenRenderer(world.arm.model, k.width, k.height)  # this thread's GL
        camera = RGBDCamera(
            renderer,
            data,
            self.camera,
            world.pinholes[self.camera],
            self._time,
            rng=world.camera_rngs[self.camera],
            **world.camera_options,
        )
        try:
            while not self._stop.is_set():
                if not self._due.wait(0.1):
                    continue
                mujoco.mj_forward(world.arm.model, data)  # camera poses too (mj_camlight)
                frame = camera.read()  # stamped with its simulated instant
                self.publisher.publish(frame, self.ros_time(frame.stamp))
                self.frames += 1
                self._due.clear()
        except Exception:  # a dead camera thread must say why
            log.exception("the simulated camera stopped")
        finally:
            renderer.close()


class MujocoWamNode:
    """The simulated wam_node over the MuJoCo WAM, its camera thread and the latched task."""

    def __init__(
        self,
        sim: MujocoWam,
        namespace: str = "/wam",
        camera_namespace: str = "/camera",
        camera_rate: float = 30.0,
        *,
        sim_time: bool = True,
        real_time: bool = False,
    ) -> None:
        self.sim = sim
        arm = self.sim.arm
        controller = arm.controller
        self.node = SimWamNode(
            arm.subset.robot,
            arm,
            namespace,
            efforts=arm.joint_torques,
            idle=controller.idle,
            gravity=lambda on: setattr(controller, "compensate_gravity", on),
            sim_time=sim_time,
        )
        self.camera = SimRealSense(
            self.sim.world,
            self.node.lock,
            camera_namespace,
            camera_rate,
            real_time=real_time,
            ros_time=self.node.ros_time,
        )
        self.node.ready = self.camera.ready
        self._task = publish_task(self.sim.task)

    def spin(self, duration: float | None = None) -> None:
        """Serve at wall-clock pace (slower when the camera cannot keep up, unless in real time)
        until ROS shuts down (or ``duration`` seconds); then clean up."""
        self.camera.start()
        try:
            self.node.spin(duration)
        finally:
            self.camera.stop()
            self.sim.world.close()
