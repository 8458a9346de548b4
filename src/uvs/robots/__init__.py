"""Robot descriptions as data: the Barrett WAM (7- and 4-DOF) and the seed's 3-axis arm."""

from uvs.robots.description import ActiveSubset, LinkInertia, PIDGains, RobotDescription
from uvs.robots.three_axis import ThreeAxisArm
from uvs.robots.wam import wam4, wam7

__all__ = [
    "ActiveSubset",
    "LinkInertia",
    "PIDGains",
    "RobotDescription",
    "ThreeAxisArm",
    "wam4",
    "wam7",
]
