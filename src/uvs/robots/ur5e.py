"""The Universal Robots UR5e (6-DOF), standard DH.

Sources: the DH table, link masses and centres of mass from Universal Robots' "DH parameters
for calculations of kinematics and dynamics" (UR support article); joint ranges (+-360 deg),
speeds (+-180 deg/s on every joint) and joint torques (150 N m on the base, shoulder and
elbow, 28 N m on the wrists) from the UR5e technical specifications. UR publishes no inertia
tensors for the UR5e (negligible, it says): they are rod approximations here. Joint names are
ur_robot_driver's. Gains are simulation parameters chosen for the MuJoCo model (not UR's); its
joint dynamics are *assumed* as the WAM's are (rotor inertias and friction are not published),
the peak torques UR's. The servo scenes map the WAM's joints 1, 2, 4 to the shoulder pan, lift
and elbow; wrist 1 rolls in for joint 3.
"""

from __future__ import annotations

from math import pi

from uvs.geometry import DHLink
from uvs.robots.description import PIDGains, RobotDescription, rod_inertia
from uvs.robots.record import JointDynamics, Ros2Preset, SceneMapping

_LINKS = (
    DHLink(a=0.0, alpha=pi / 2, d=0.1625),
    DHLink(a=-0.425, alpha=0.0, d=0.0),
    DHLink(a=-0.3922, alpha=0.0, d=0.0),
    DHLink(a=0.0, alpha=pi / 2, d=0.1333),
    DHLink(a=0.0, alpha=-pi / 2, d=0.0997),
    DHLink(a=0.0, alpha=0.0, d=0.0996),
)
_MASSES = (3.761, 8.058, 2.846, 1.37, 1.3, 0.365)
_COMS = (
    (0.0, -0.02561, 0.00193),
    (0.2125, 0.0, 0.11336),
    (0.15, 0.0, 0.0265),
    (0.0, -0.0018, 0.01634),
    (0.0, 0.0018, 0.01634),
    (0.0, 0.0, -0.001159),
)
_RADII = (0.06, 0.06, 0.05, 0.045, 0.045, 0.045)
NAMES = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)


def ur5e() -> RobotDescription:
    """The UR5e; tool frame at the flange (zero configuration: tool at (-0.8172, -0.2329,
    0.0628) m, the arm stretched along -x)."""
    return RobotDescription(
        name="ur5e",
        links=_LINKS,
        lower=(-2 * pi,) * 6,
        upper=(2 * pi,) * 6,
        home=(0.0, -pi / 2, 0.0, -pi / 2, 0.0, 0.0),  # upright
        velocity_limits=(pi,) * 6,
        inertia=tuple(
            rod_inertia(link, m, r, com)
            for link, m, r, com in zip(_LINKS, _MASSES, _RADII, _COMS, strict=True)
        ),
        position_gains=PIDGains(
            kp=(1500, 3000, 1500, 200, 200, 50),
            ki=(5, 5, 5, 1, 1, 0.5),
            kd=(30, 40, 20, 4, 4, 1),
            torque_limits=(60, 60, 40, 10, 10, 5),
        ),
        velocity_gains=PIDGains(kp=(60, 60, 40, 8, 8, 3), ki=(0,) * 6, kd=(0,) * 6),
        joint_names=NAMES,
        dynamics=JointDynamics(
            armature=(0.4, 0.4, 0.2, 0.05, 0.05, 0.05),
            damping=(0.5, 0.5, 0.3, 0.1, 0.1, 0.05),
            frictionloss=(0.2, 0.2, 0.1, 0.05, 0.05, 0.02),
            peak_torque=(150.0, 150.0, 150.0, 28.0, 28.0, 28.0),  # N m (UR5e specifications)
        ),
        scenes=SceneMapping(
            (pi, -1.74, 1.84, -3.42, -1.78, 1.52), (0, 1, 3, 2, 4, 5, None), (1,) * 7
        ),
        ros2=(Ros2Preset("ur", "scaled_joint_trajectory_controller"),),
    )


RECORDS = {"ur5e": ur5e}  # the arms this file registers (uvs.robots.ROBOTS)
