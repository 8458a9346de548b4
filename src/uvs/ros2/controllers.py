"""Which ros2_control controllers, joints and topics a lab's driver runs: configuration, with
presets.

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


def _numbered(prefix: str, n: int) -> tuple[str, ...]:
    return tuple(f"{prefix}{i}" for i in range(1, n + 1))


UR_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
PRESETS = {
    "ur": Controllers(UR_JOINTS, trajectory="scaled_joint_trajectory_controller"),
    "fr3": Controllers(_numbered("fr3_joint", 7), trajectory="fr3_arm_controller"),
    "panda": Controllers(_numbered("panda_joint", 7), trajectory="panda_arm_controller"),
    "kortex": Controllers(_numbered("joint_", 7)),
    "wam7": Controllers(_numbered("wam_j", 7)),  # the simulated system
    "wam4": Controllers(_numbered("wam_j", 4)),
}


def preset(name: str, **overrides: object) -> Controllers:
    """Preset ``name`` (one of :data:`PRESETS`) with any field replaced (None values kept)."""
    base = PRESETS[choice("preset", name, PRESETS)]
    given = {k: v for k, v in overrides.items() if v is not None}
    if "joints" in given:
        given["joints"] = tuple(given["joints"])
    return replace(base, **given)
