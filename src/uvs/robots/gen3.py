"""The Kinova Gen3 7-DOF (spherical wrist), from Kinova's classical DH table.

Sources: the classical DH parameters (with the base row ``B``: alpha = pi, the mount here),
link masses, joint ranges (joints 2, 4, 6: +-128.9, +-147.8, +-120.3 deg; joints 1, 3, 5, 7
continuous, bounded to one turn each way here), joint speeds (large actuators 1.39 rad/s,
small 1.22 rad/s) and actuator torques (large 39 N m, small 9 N m) from Kinova's "Gen3 Ultra
lightweight robot User Guide" and its specifications. Centres of mass and inertia tensors are
rod approximations here (Kinova's are given in its own actuator frames). Joint names are
ros2_kortex's. Gains are simulation parameters chosen for the MuJoCo model (not Kinova's); its
joint dynamics are *assumed* as the WAM's are, the peak torques Kinova's. The servo scenes run on
the WAM-like joint order; Kinova's base frame looks down (joint 1 turns the other way). The
tool frame is the bracelet's interface (no gripper).
"""

from __future__ import annotations

from math import pi, radians

from uvs.geometry import DHLink
from uvs.robots.description import PIDGains, RobotDescription, rod_inertia
from uvs.robots.record import JointDynamics, Ros2Preset, SceneMapping

_D = (
    -(0.1564 + 0.1284),
    -(0.0054 + 0.0064),
    -(0.2104 + 0.2104),
    -(0.0064 + 0.0064),
    -(0.2084 + 0.1059),
    0.0,
    -(0.1059 + 0.0615),
)
_LINKS = tuple(
    DHLink(a=0.0, alpha=pi if i == 6 else pi / 2, d=d, offset=0.0 if i == 0 else pi)
    for i, d in enumerate(_D)
)
_LIMITED = {1: radians(128.9), 3: radians(147.8), 5: radians(120.3)}  # 0-based joints
_UPPER = tuple(_LIMITED.get(i, 2 * pi) for i in range(7))
_MASSES = (1.377, 1.1636, 1.1636, 0.930, 0.678, 0.678, 0.364)
_RADII = (0.055, 0.055, 0.055, 0.055, 0.045, 0.045, 0.045)


def gen3() -> RobotDescription:
    """The Gen3 7-DOF; zero configuration: straight up, tool at (0, -0.0246, 1.1873) m."""
    return RobotDescription(
        name="gen3",
        links=_LINKS,
        lower=tuple(-u for u in _UPPER),
        upper=_UPPER,
        home=tuple(radians(v) for v in (0, 15, 180, -130, 0, 55, 90)),  # Kinova's Home
        velocity_limits=(1.39,) * 4 + (1.22,) * 3,
        inertia=tuple(
            rod_inertia(link, m, r) for link, m, r in zip(_LINKS, _MASSES, _RADII, strict=True)
        ),
        position_gains=PIDGains(
            kp=(600, 900, 600, 600, 80, 80, 30),
            ki=(3, 3, 3, 3, 1, 1, 0.5),
            kd=(10, 15, 10, 10, 1.5, 1.5, 0.5),
            torque_limits=(25, 25, 20, 20, 6, 6, 5),
        ),
        velocity_gains=PIDGains(kp=(30, 30, 20, 20, 5, 5, 3), ki=(0,) * 7, kd=(0,) * 7),
        joint_names=tuple(f"joint_{i}" for i in range(1, 8)),
        mount=DHLink(a=0.0, alpha=pi, d=0.0),
        dynamics=JointDynamics(
            armature=(0.15, 0.15, 0.15, 0.15, 0.03, 0.03, 0.03),
            damping=(0.3, 0.3, 0.3, 0.3, 0.05, 0.05, 0.02),
            frictionloss=(0.1, 0.1, 0.1, 0.1, 0.02, 0.02, 0.01),
            peak_torque=(39.0, 39.0, 39.0, 39.0, 9.0, 9.0, 9.0),  # N m (Kinova's)
        ),
        scenes=SceneMapping(
            (0.0, -0.19, 0.0, 1.98, 0.0, -0.40, 0.0), tuple(range(7)), (-1, 1, 1, 1, 1, 1, 1)
        ),
        ros2=(Ros2Preset("kortex", "joint_trajectory_controller"),),
    )


RECORDS = {"gen3": gen3}  # the arms this file registers (uvs.robots.ROBOTS)
