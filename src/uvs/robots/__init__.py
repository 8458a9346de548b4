"""Robot descriptions as data: the Barrett WAM (7- and 4-DOF), the UR5e, the Franka Panda, the
Kinova Gen3 7-DOF and the seed's 3-axis arm.

Each arm's file holds its whole record (a :class:`RobotDescription`: DH, limits, inertia, gains,
simulated joint dynamics, how the servo scenes start on it, its ROS 2 drivers' names);
``_template.py`` shows every entry. An arm's module registers it by name in its ``RECORDS``;
:data:`ROBOTS` collects them, so a new arm is one new file.
"""

import importlib
import pkgutil
from collections.abc import Callable

from uvs.errors import choice
from uvs.robots.description import ActiveSubset, LinkInertia, PIDGains, RobotDescription
from uvs.robots.gen3 import gen3
from uvs.robots.panda import panda
from uvs.robots.record import JointDynamics, Ros2Preset, SceneMapping
from uvs.robots.three_axis import ThreeAxisArm
from uvs.robots.ur5e import ur5e
from uvs.robots.wam import wam4, wam7


def _registered() -> dict[str, Callable[[], RobotDescription]]:
    """Every module's ``RECORDS`` in this package (``_template`` and the like are no arms)."""
    found: dict[str, Callable[[], RobotDescription]] = {}
    for module in pkgutil.iter_modules(__path__):
        if not module.name.startswith("_"):
            found.update(
                getattr(importlib.import_module(f"{__name__}.{module.name}"), "RECORDS", {})
            )
    return found


# the robots uvs knows by name (CLI, TOML, scenes): name -> record
ROBOTS = _registered()


def robot(name: str) -> RobotDescription:
    """The description of the robot called ``name`` (one of :data:`ROBOTS`)."""
    return ROBOTS[choice("robot", name, ROBOTS)]()


__all__ = [
    "ROBOTS",
    "ActiveSubset",
    "JointDynamics",
    "LinkInertia",
    "PIDGains",
    "RobotDescription",
    "Ros2Preset",
    "SceneMapping",
    "ThreeAxisArm",
    "gen3",
    "panda",
    "robot",
    "ur5e",
    "wam4",
    "wam7",
]
