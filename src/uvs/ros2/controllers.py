"""Which ros2_control controllers, joints and topics a lab's driver runs: configuration, with
presets (each arm's record names its drivers' joints and trajectory controller: ``uvs.robots``).

A preset names the arm's joints as its driver's ``joint_states`` does and the two controllers a
run may command: a ``JointGroupVelocityController`` (``forward_command_controller`` with the
velocity interface, ``<velocity>/commands``) and a ``joint_trajectory_controller``
(``<trajectory>/joint_trajectory``), or, without one, a forward position controller
(``<position>/commands``). ur_robot_driver's ``ur_controllers.yaml`` defines
``forward_velocity_controller`` and ``scaled_joint_trajectory_controller``; franka_ros2 and
ros2_kortex ship a trajectory controller (``fr3_arm_controller`` / ``joint_trajectory_controller``)
and the velocity controller is one the lab loads under the name given here. A run drives one of
them (:class:`~uvs.ros2.arm.Ros2Arm`'s ``interface``): position and velocity command interfaces
exclude each other on real hardware, so only one is active; switching them is the lab's
(``ros2 control switch_controllers``, :func:`activation`).

Topics are node-relative, so a namespace or ``--ros-args -r joint_states:=...`` remaps them;
``tf_prefix`` prefixes every joint name, as ur_robot_driver's ``tf_prefix`` launch argument does.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from uvs.errors import ParameterError, choice
from uvs.robots import ROBOTS, RobotDescription, Ros2Preset, robot


@dataclass(frozen=True)
class Controllers:
    """Joint names (the controllers' order, without ``tf_prefix``), the controllers' names and
    the joint states' topic."""

    joints: tuple[str, ...]
    velocity: str = "forward_velocity_controller"
    trajectory: str | None = "joint_trajectory_controller"
    position: str | None = None  # a forward position controller, when there is no trajectory
    joint_states: str = "joint_states"
    tf_prefix: str = ""

    def __post_init__(self) -> None:
        if not self.joints or len(set(self.joints)) != len(self.joints):
            raise ParameterError("joints", list(self.joints), "distinct joint names")
        if (self.trajectory is None) == (self.position is None):
            raise ParameterError(
                "trajectory", self.trajectory, "one of a trajectory or a position controller"
            )
        for name in ("velocity", "trajectory", "position", "joint_states"):
            value = getattr(self, name)
            if value is not None and (not value or value.startswith("/") or " " in value):
                raise ParameterError(name, value, "a node-relative ROS name (no leading /)")

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The joints as the driver names them: ``tf_prefix`` + each of :attr:`joints`."""
        return tuple(self.tf_prefix + j for j in self.joints)

    @property
    def velocity_topic(self) -> str:
        return f"{self.velocity}/commands"

    @property
    def position_topic(self) -> str:
        """The trajectory controller's topic, or the forward position controller's."""
        if self.trajectory is not None:
            return f"{self.trajectory}/joint_trajectory"
        return f"{self.position}/commands"


def activation(active: str, inactive: str | None) -> str:
    """The command that makes ``active`` the one running controller."""
    off = f" --deactivate {inactive}" if inactive else ""
    return f"`ros2 control switch_controllers --activate {active}{off}`"


def _controllers(arm: RobotDescription, given: Ros2Preset) -> Controllers:
    return Controllers(given.joints or arm.names, trajectory=given.trajectory)


# every arm record's presets by name (uvs.robots: each arm's ``ros2``)
PRESETS = {
    given.name: _controllers(arm, given) for arm in map(robot, ROBOTS) for given in arm.need("ros2")
}


def robot_preset(robot_name: str) -> str:
    """The name of the default preset of the robot ``robot_name`` (the first of its record's)."""
    return robot(robot_name).need("ros2")[0].name


def preset(name: str, **overrides: object) -> Controllers:
    """Preset ``name`` (one of :data:`PRESETS`) with any field replaced (None values kept)."""
    base = PRESETS[choice("preset", name, PRESETS)]
    given = {k: v for k, v in overrides.items() if v is not None}
    if "joints" in given:
        given["joints"] = tuple(given["joints"])
    return replace(base, **given)
