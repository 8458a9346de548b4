"""The template of an arm's record: copy this file to ``robots/<arm>.py``, fill in the arm's
numbers and name it in ``RECORDS`` (this file names none, so it is no arm uvs knows).

The example is a made-up 4-DOF arm (a turning base, shoulder, elbow and wrist pitch); its numbers
are placeholders of the right size, not a real arm's. A real record says in its docstring where
each number comes from (the vendor's DH table, limits, masses; what is *assumed*). Every
registered arm must pass ``tests/test_arm_records.py`` (FK of the DH against the MuJoCo model
built from it, consistent limits, starts inside them, its ROS 2 presets' joints, a reach in the
geometric world); the example passes the checks that need no registration.
"""

from __future__ import annotations

from math import pi

from uvs.geometry import DHLink
from uvs.robots.description import PIDGains, RobotDescription, rod_inertia
from uvs.robots.record import JointDynamics, Ros2Preset, SceneMapping

# Standard DH (a, alpha, d, offset) per joint; a modified (Craig) table goes through
# description.from_modified_dh, a fixed row before joint 1 into ``mount``.
_LINKS = (
    DHLink(a=0.0, alpha=pi / 2, d=0.0),
    DHLink(a=0.55, alpha=0.0, d=0.0),
    DHLink(a=0.3, alpha=0.0, d=0.0),
    DHLink(a=0.0, alpha=pi / 2, d=0.0),
)


def example() -> RobotDescription:
    """The example arm: every entry of a record (all joint vectors have one value per joint)."""
    return RobotDescription(
        name="example",  # the key in RECORDS: --robot, arm.robot
        links=_LINKS,
        lower=(-2.6, -2.0, -2.8, -2.0),  # joint limits (rad)
        upper=(2.6, 2.0, 2.8, 2.0),
        home=(0.0, pi / 2, -pi / 2, 0.0),  # the vendor's rest or "ready" pose
        velocity_limits=(1.0,) * 4,  # rad/s
        tool_offset=0.1,  # the flange along the last joint's z axis (m)
        # mass (kg), centre of mass and inertia per link: the vendor's, or rod approximations
        inertia=tuple(
            rod_inertia(link, m, 0.05) for link, m in zip(_LINKS, (3.0, 2.5, 1.5, 0.5), strict=True)
        ),
        # the simulated libbarrett-like controller's gains (simulation parameters)
        position_gains=PIDGains(
            kp=(900, 1500, 600, 100),
            ki=(2, 4, 2, 0.5),
            kd=(10, 20, 5, 1),
            torque_limits=(25, 25, 15, 5),
        ),
        velocity_gains=PIDGains(kp=(40, 40, 20, 5), ki=(0,) * 4, kd=(0,) * 4),
        joint_names=tuple(f"joint{i}" for i in range(1, 5)),  # as its driver names them
        # the MuJoCo model: rotor inertia, viscous and Coulomb friction, the motors' peak torque
        dynamics=JointDynamics(
            armature=(0.2, 0.2, 0.1, 0.03),
            damping=(0.3, 0.3, 0.2, 0.05),
            frictionloss=(0.1, 0.1, 0.05, 0.01),
            peak_torque=(60.0, 60.0, 30.0, 10.0),
        ),
        # the servo scenes on it: the start putting the hand where the WAM's is at its scene
        # start (solved numerically once), the arm joint per WAM joint and its direction
        scenes=SceneMapping(
            start=(0.0, 1.42, -0.73, 0.21),
            joints=(0, 1, None, 2, None, None, None),
            signs=(1, -1, 1, -1, 1, 1, 1),
        ),
        # its ROS 2 drivers: the preset's name (ros2.preset), trajectory controller, joints
        ros2=(Ros2Preset("example", "joint_trajectory_controller"),),
    )
