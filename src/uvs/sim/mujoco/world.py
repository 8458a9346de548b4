"""The MuJoCo world: the WAM under the libbarrett-like controller, a privileged point sensor and
rendered RGB-D cameras, all on one simulation clock.

``MujocoWorld.build`` takes the same arguments as ``GeometricWorld.build`` (plus MuJoCo's own),
so the servo loop and the experiments run on it unchanged.

Long because the arm (an ``ArmDriver`` on the controller), the site kinematics, the model's point
sensor, the occluder's motion and the world that builds them share one model and one clock.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from uvs.clock import RealtimeClock, SimClock
from uvs.errors import ParameterError, choice, finite_vector
from uvs.geometry import Intrinsics, PinholeCamera
from uvs.protocols import JointLimits
from uvs.robots import ActiveSubset
from uvs.sim.base import PointSensor, SimWorld
from uvs.sim.mujoco import mujoco
from uvs.sim.mujoco.camera import (
    REALSENSE_DEPTH,
    DepthModel,
    OffscreenRenderer,
    RGBDCamera,
    check_intrinsics,
)
from uvs.sim.mujoco.controller import WamController
from uvs.sim.mujoco.mjcf import TIMESTEP, JointDynamics, build_model
from uvs.sim.scenes import REALSENSE_640, ServoScene

# The model's cameras: one at the rig centre, or two side by side (ServoScene.cameras).
CAMERA_SETS = {1: ("center",), 2: ("left", "right")}


class SiteKinematics:
    """World position of a model site at any joint configuration (a private MjData)."""

    def __init__(self, model: mujoco.MjModel, site: str) -> None:
        self.model, self._data, self._site = model, mujoco.MjData(model), model.site(site).id

    def __call__(self, q_full: np.ndarray) -> np.ndarray:
        self._data.qpos[:] = q_full
        mujoco.mj_kinematics(self.model, self._data)
        return self._data.site_xpos[self._site].copy()


def facing_rotation(scene: ServoScene, toward: np.ndarray) -> np.ndarray:
    """The hand box's axes (tool frame) that turn its +x face to the world point ``toward`` at
    the scene's start, as a lab mounts its marker facing the camera."""
    subset = scene.subset()
    T = subset.chain.fk(np.asarray(scene.start, float))
    direction = T[:3, :3].T @ (np.asarray(toward, float) - T[:3, 3]) - subset.marker
    rotation, _ = Rotation.align_vectors([direction], [[1.0, 0.0, 0.0]])
    return rotation.as_matrix()


def _move_occluder(
    scene: ServoScene,
    intrinsics: Intrinsics,
    model: mujoco.MjModel,
    data: mujoco.MjData,
    clock: SimClock,
) -> None:
    """Keep the scene's occluder where :meth:`ServoScene.occluder_position` says, every tick."""
    index = int(model.body("occluder").mocapid[0])

    def place(dt: float = 0.0) -> None:
        data.mocap_pos[index] = scene.occluder_position(clock.now() + dt, intrinsics)

    place()
    clock.subscribe(place)


class MujocoArm:
    """The :class:`~uvs.protocols.Arm` over :class:`WamController`, in active-joint space.

    Locked joints are held at the scene's values by the position PID. ``violations`` counts
    velocity commands above a joint's speed limit (clipped) and ticks in which the controller
    had to brake a joint before its limit, as ``SimArm`` counts its own limit events. With
    ``steps=False`` the arm is a second view (other active joints) of a controller that another
    arm already steps on the clock.
    """

    def __init__(
        self,
        subset: ActiveSubset,
        controller: WamController,
        clock: SimClock,
        *,
        steps: bool = True,
    ) -> None:
        self.subset, self.controller, self.clock = subset, controller, clock
        self.model, self.data = controller.model, controller.data
        self.dof = subset.dof
        self.active_joints = subset.active
        self.joint_names = subset.names
        self.limits = JointLimits(subset.lower, subset.upper, subset.velocity_limits)
        self._mask = np.zeros(subset.robot.dof, bool)
        self._mask[list(subset.active)] = True
        self._clipped = 0
        self._history: deque[tuple[float, np.ndarray]] = deque(maxlen=int(2.0 / clock.period) + 2)
        self._history.append((clock.now(), self.data.qpos.copy()))
        if steps:
            clock.subscribe(self._step)

    @property
    def violations(self) -> int:
        return self._clipped + self.controller.limit_interventions

    def joint_positions(self) -> np.ndarray:
        return self.data.qpos[list(self.active_joints)].copy()

    def joint_velocities(self) -> np.ndarray:
        return self.data.qvel[list(self.active_joints)].copy()

    def joint_torques(self) -> np.ndarray:
        """This tick's commanded torques (gravity compensation included), as wam_node's effort."""
        return self.data.ctrl[list(self.active_joints)].copy()

    def position_at(self, t: float) -> np.ndarray:
        """Active joint positions at an earlier time ``t`` (as ``SimArm.position_at``)."""
        return self.subset.reduce(self.configuration_at(t))

    def configuration_at(self, t: float) -> np.ndarray:
        """All joint positions at an earlier time ``t`` (for sensor latency), interpolated."""
        times = [h[0] for h in self._history]
        if t >= times[-1]:
            return self._history[-1][1].copy()
        if t <= times[0]:
            return self._history[0][1].copy()
        i = int(np.searchsorted(times, t))
        (t0, q0), (t1, q1) = self._history[i - 1], self._history[i]
        return q0 + (q1 - q0) * (t - t0) / (t1 - t0)

    def move_to(self, q: np.ndarray, blocking: bool = True) -> None:
        """libbarrett ``moveTo``: trapezoid from the current set-point; refused outside limits."""
        q = finite_vector("q", q, self.dof)
        if not self.limits.contains(q):
            raise ParameterError(
                "q", q, f"joint positions within {self.limits.lower} .. {self.limits.upper}"
            )
        self.controller.move_to(self.subset.expand(q))
        while blocking and self.controller.moving:
            self.clock.tick()

    def follow(self, path) -> None:  # noqa: ANN001 (at(t) -> (q, qdot), duration)
        """The controller's position set-points along ``path`` (active joints; ``path.at(t)``,
        ``t`` s from now, up to ``path.duration``), then its end held; locked joints hold."""
        subset, mask = self.subset, self._mask

        class Full:
            duration = path.duration

            @staticmethod
            def at(t: float) -> tuple[np.ndarray, np.ndarray]:
                q, qdot = path.at(t)
                full = np.zeros(mask.size)
                full[mask] = qdot
                return subset.expand(q), full

        self.controller.follow(Full)

    def command_velocity(self, qdot: np.ndarray) -> None:
        """wam_node's ``jnt_vel_cmd``: followed until 0.3 s pass without a new command."""
        qdot = finite_vector("qdot", qdot, self.dof)
        if np.any(np.abs(qdot) > self.limits.velocity + 1e-9):
            self._clipped += 1
            qdot = np.clip(qdot, -self.limits.velocity, self.limits.velocity)
        full = np.zeros(self.subset.robot.dof)
        full[self._mask] = qdot
        self.controller.track_velocity(full, self._mask)

    def stop(self) -> None:
        """Cancel any move or velocity command and hold the active joints where they are."""
        here = np.clip(self.joint_positions(), self.limits.lower, self.limits.upper)
        self.controller.hold(self.subset.expand(here))

    def _step(self, dt: float) -> None:
        self.controller.update()
        mujoco.mj_step(self.model, self.data)
        self._history.append((self.clock.now() + dt, self.data.qpos.copy()))


class ModelPointSensor(PointSensor):
    """The privileged point source: the tracked site of the simulated arm, projected.

    ``measure`` sees the site where the physics put it (locked joints' small deviations
    included), ``latency`` seconds ago, with the configured pixel/depth noise. ``point(q)`` and
    ``true_features(q)`` use the model at active joints ``q``; ``true_jacobian`` is the DH
    chain's, equal to the model's (tests/test_mujoco_model.py).
    """

    def __init__(
        self, arm: MujocoArm, cameras: Sequence[PinholeCamera], site: str = "marker", **kwargs: Any
    ) -> None:
        self._site = SiteKinematics(arm.model, site)
        super().__init__(arm, cameras, point=lambda q: self._site(arm.subset.expand(q)), **kwargs)

    def observed_point(self) -> np.ndarray:
        return self._site(self.arm.configuration_at(self.arm.clock.now() - self.latency))


@dataclass
class MujocoWorld(SimWorld):
    """A scene on the MuJoCo WAM: arm, privileged sensor and RGB-D cameras on one clock."""

    scene: ServoScene
    clock: SimClock
    arm: MujocoArm
    sensor: ModelPointSensor
    pinholes: dict[str, PinholeCamera]
    camera_options: dict
    camera_rngs: dict[str, np.random.Generator]
    _cameras: dict[str, RGBDCamera] = field(default_factory=dict)
    _renderer: OffscreenRenderer | None = None

    @classmethod
    def build(
        cls,
        scene: ServoScene,
        *,
        cameras: int = 2,
        depth: bool = False,
        pixel_noise: float = 0.5,
        depth_noise: float = 0.001,
        latency: float = 0.0,
        rng: np.random.Generator | None = None,
        hand: str = "ball",
        intrinsics: Intrinsics = REALSENSE_640,
        dynamics: JointDynamics | None = None,
        realtime: bool = False,
        camera_rate: float = 30.0,
        depth_model: DepthModel | None = REALSENSE_DEPTH,
        rgb_noise: float = 0.0,
    ) -> MujocoWorld:
        """The scene's WAM at its start, holding; sensor and cameras as in ``GeometricWorld``."""
        names = CAMERA_SETS[int(choice("cameras", str(cameras), ("1", "2")))]
        check_intrinsics(intrinsics)
        pinholes = {
            name: camera
            for n, group in CAMERA_SETS.items()
            for name, camera in zip(group, scene.cameras(n, intrinsics), strict=True)
        }
        robot, o = scene.robot(), scene.occluder
        model = build_model(
            robot,
            marker=scene.marker,
            hand=hand,
            hand_rotation=facing_rotation(scene, scene.rig_center),
            cameras=pinholes,
            dynamics=dynamics,
            occluder=None if o is None else (o.radius, o.half_length),
        )
        data = mujoco.MjData(model)
        data.qpos[:] = scene.start
        clock = RealtimeClock(TIMESTEP) if realtime else SimClock(TIMESTEP)
        if o is not None:
            _move_occluder(scene, intrinsics, model, data, clock)
        mujoco.mj_forward(model, data)
        arm = MujocoArm(scene.subset(), WamController(model, data, robot), clock)
        rng = rng or np.random.default_rng(0)
        sensor = ModelPointSensor(
            arm,
            [pinholes[n] for n in names],
            depth=depth,
            pixel_noise=pixel_noise,
            depth_noise=depth_noise,
            latency=latency,
            rng=rng,
        )
        options = {"rate": camera_rate, "depth": depth_model, "rgb_noise": rgb_noise}
        children = rng.spawn(len(pinholes))
        return cls(
            scene, clock, arm, sensor, pinholes, options, dict(zip(pinholes, children, strict=True))
        )

    @property
    def camera_names(self) -> tuple[str, ...]:
        """Names of every model camera (``center``, ``left``, ``right``)."""
        return tuple(self.pinholes)

    def camera(self, name: str) -> RGBDCamera:
        """The RGB-D camera ``name`` (the renderer starts on the first request)."""
        choice("camera", name, self.pinholes)
        if name not in self._cameras:
            if self._renderer is None:
                k = next(iter(self.pinholes.values())).intrinsics
                self._renderer = OffscreenRenderer(self.arm.model, k.width, k.height)
            self._cameras[name] = RGBDCamera(
                self._renderer,
                self.arm.data,
                name,
                self.pinholes[name],
                self.clock,
                rng=self.camera_rngs[name],
                **self.camera_options,
            )
        return self._cameras[name]

    def show_target(self, point: np.ndarray) -> None:
        """Put the red target marker at world ``point``."""
        self.arm.data.mocap_pos[0] = finite_vector("point", point, 3)

    def close(self) -> None:
        """Release the renderer (if any)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
            self._cameras.clear()
