"""Robot descriptions as data: the Barrett WAM (7- and 4-DOF) and the seed's 3-axis arm."""

from uvs.errors import choice
from uvs.robots.description import ActiveSubset, LinkInertia, PIDGains, RobotDescription
from uvs.robots.three_axis import ThreeAxisArm
from uvs.robots.wam import wam4, wam7

ROBOTS = {"wam7": wam7, "wam4": wam4}  # the robots uvs knows by name (CLI, TOML, scenes)


def robot(name: str) -> RobotDescription:
    """The description of the robot called ``name`` (one of :data:`ROBOTS`)."""
    return ROBOTS[choice("robot", name, ROBOTS)]()


__all__ = [
    "ROBOTS",
    "ActiveSubset",
    "LinkInertia",
    "PIDGains",
    "RobotDescription",
    "ThreeAxisArm",
    "robot",
    "wam4",
    "wam7",
]
