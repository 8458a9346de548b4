"""The parts of an arm's record beyond its kinematics: its simulated joint dynamics, how the
servo scenes start on it and the ROS 2 drivers' names for it (plain data; the sim and ros2
packages turn them into a MuJoCo model, scenes and ros2_control presets)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvs.errors import ParameterError


@dataclass(frozen=True)
class JointDynamics:
    """Per-joint simulation parameters of the MuJoCo model.

    ``armature`` is the rotor inertia reflected through the transmission (kg m^2), ``damping``
    viscous friction (N m s/rad), ``frictionloss`` Coulomb friction (N m), ``peak_torque`` (N m)
    what a joint's motors deliver (the actuators' range).
    """

    armature: tuple[float, ...]
    damping: tuple[float, ...]
    frictionloss: tuple[float, ...]
    peak_torque: tuple[float, ...]

    def check(self, dof: int) -> None:
        for name in ("armature", "damping", "frictionloss", "peak_torque"):
            values = np.asarray(getattr(self, name), float)
            if values.ndim != 1 or values.size < dof:
                raise ParameterError(name, values, f"at least {dof} values")
            if not np.all(np.isfinite(values) & (values >= 0)):
                raise ParameterError(name, values, "finite numbers >= 0")


@dataclass(frozen=True)
class SceneMapping:
    """How the servo scenes, written for the 7-DOF WAM's joints, run on this arm.

    ``start`` is the arm's configuration that puts the hand where the WAM's is at the scenes' start
    (``uvs.robots.wam.SCENE_START``; solved numerically once), ``joints`` per WAM joint the arm
    joint playing its part (None: none) and ``signs`` whether it turns the same way (+1) or the
    other (-1); ``rig_lift`` (m) raises the cameras and where they look. :data:`WAM_JOINTS` (no
    start, no joints) says the arm's joints are the WAM's own: the scenes run as they are written.
    """

    start: tuple[float, ...]
    joints: tuple[int | None, ...]
    signs: tuple[int, ...]
    rig_lift: float = 0.12

    def __post_init__(self) -> None:
        if len(self.signs) != len(self.joints) or not set(self.signs) <= {1, -1}:
            raise ParameterError("signs", self.signs, f"{len(self.joints)} values of +1 or -1")
        if bool(self.start) != bool(self.joints):
            raise ParameterError("start", self.start, "a start with the joints (or neither)")

    @property
    def native(self) -> bool:
        """The scenes run as they are written (the arm's joints are the WAM's)."""
        return not self.joints


WAM_JOINTS = SceneMapping(start=(), joints=(), signs=(), rig_lift=0.0)


@dataclass(frozen=True)
class Ros2Preset:
    """A ROS 2 driver's names for the arm: the preset's ``name`` (``ros2.preset``), its
    ``trajectory`` controller and the joints as its ``joint_states`` names them (empty: the
    arm's joint names)."""

    name: str
    trajectory: str
    joints: tuple[str, ...] = ()
