"""The Barrett WAM, 7-DOF and 4-DOF (numbers from shared/reference/wam.md; the 4-DOF joint
position gains from libbarrett's wam4.conf, which damps joints 3 and 4 more than wam7w.conf).

Velocity limits are *assumed* (Barrett's URDF values); inertia tensors are diagonal (the published
products of inertia are small).

The MuJoCo joint dynamics are *assumed* (no public source gives them): ``armature`` is the
rotor inertia reflected through the transmission (motor inertia times the squared transmission
ratios of wam.md, ~1e-4 kg m^2 for the large motors); the wrist values are raised to 0.02 so
that libbarrett's wrist velocity gains (kp = 3 behind a 10-30 rad/s low-pass) are stable.
``damping`` and ``frictionloss`` are small enough for the P-only velocity loop to track within
5 %. ``peak_torque`` is the controllers' output limits of the reference (libbarrett's
``control_signal_limit``) plus the largest gravity torque.

The servo scenes (``uvs.sim.scenes``) are written for these joints and start at
:data:`SCENE_START`; over ROS 2 the simulated system names the joints ``wam_j1``...
"""

from __future__ import annotations

from dataclasses import astuple
from math import pi, radians

from uvs.geometry import DHLink
from uvs.robots.description import LinkInertia, PIDGains, RobotDescription
from uvs.robots.record import WAM_JOINTS, JointDynamics, Ros2Preset

_LINKS = (
    DHLink(a=0.0, alpha=-pi / 2, d=0.0),
    DHLink(a=0.0, alpha=pi / 2, d=0.0),
    DHLink(a=0.045, alpha=-pi / 2, d=0.55),
    DHLink(a=-0.045, alpha=pi / 2, d=0.0),
    DHLink(a=0.0, alpha=-pi / 2, d=0.30),
    DHLink(a=0.0, alpha=pi / 2, d=0.0),
    DHLink(a=0.0, alpha=0.0, d=0.0609),
)
_LOWER = (-2.6, -2.0, -2.8, -0.9, -4.76, -1.6, -3.0)
_UPPER = (2.6, 2.0, 2.8, 3.1, 1.24, 1.6, 3.0)
_HOME = (0.0, -2.0, 0.0, 3.13, 0.0, 0.0, 0.0)

_INERTIA = (
    LinkInertia(10.7677, (-0.00443, 0.12189, -0.00066), (0.13488, 0.11328, 0.09046)),
    LinkInertia(3.8749, (-0.00237, 0.03106, 0.01542), (0.02141, 0.01378, 0.01559)),
    LinkInertia(1.8023, (-0.03826, 0.20751, 0.00003), (0.05911, 0.00325, 0.05927)),
    LinkInertia(2.17266, (0.00553, 0.00007, 0.11928), (0.01067, 0.01059, 0.00282)),
    LinkInertia(0.35656, (0.00005, 0.02886, 0.00148), (3.71e-4, 1.94e-4, 3.82e-4)),
    LinkInertia(0.40916, (-0.00006, -0.01686, 0.02419), (5.49e-4, 2.38e-4, 4.51e-4)),
    LinkInertia(0.07548, (0.00015, 0.00007, -0.00335), (3.91e-5, 3.88e-5, 7.61e-5)),
)
_OUTER_LINK_4DOF = LinkInertia(1.0651, (0.01095, -0.00003, 0.14054), (0.01849, 0.01892, 0.00198))

_POSITION_GAINS = PIDGains(
    kp=(900, 2500, 600, 500, 50, 50, 8),
    ki=(2.5, 5, 2, 0.5, 0.5, 0.5, 0.1),
    kd=(10, 20, 5, 2, 0.5, 0.5, 0.05),
    torque_limits=(25, 20, 15, 15, 5, 5, 5),
)
_POSITION_GAINS_4DOF = PIDGains(
    kp=(900, 2500, 600, 500),
    ki=(2.5, 5, 2.5, 0.5),
    kd=(10, 20, 10, 2.5),
    torque_limits=(25, 20, 15, 15),
)
_VELOCITY_GAINS = PIDGains(kp=(42, 42, 18, 18, 3, 3, 3), ki=(0,) * 7, kd=(0, 0, 0, 0, 0, 0, 0.1))
_DYNAMICS = JointDynamics(
    armature=(0.18, 0.16, 0.06, 0.03, 0.02, 0.02, 0.002),
    damping=(0.3, 0.3, 0.2, 0.2, 0.05, 0.05, 0.01),
    frictionloss=(0.1, 0.1, 0.05, 0.05, 0.01, 0.01, 0.005),
    peak_torque=(50.0, 50.0, 25.0, 25.0, 8.0, 8.0, 8.0),
)
_JOINTS = tuple(f"wam_j{i}" for i in range(1, 8))  # the simulated system's ROS 2 joint names

# The seed's start: the first link about vertical, ~80 degrees between first and second link.
SCENE_START = (0.0, 0.0, 0.0, radians(80.0), 0.0, 0.0, 0.0)


def _first(gains: PIDGains, n: int) -> PIDGains:
    return PIDGains(gains.kp[:n], gains.ki[:n], gains.kd[:n], gains.torque_limits[:n])


def wam7() -> RobotDescription:
    """The 7-DOF WAM; tool frame at the flange (zero configuration: tool at z = 0.9109 m)."""
    return RobotDescription(
        name="wam7",
        links=_LINKS,
        lower=_LOWER,
        upper=_UPPER,
        home=_HOME,
        velocity_limits=(1.5,) * 7,
        inertia=_INERTIA,
        position_gains=_POSITION_GAINS,
        velocity_gains=_VELOCITY_GAINS,
        dynamics=_DYNAMICS,
        scenes=WAM_JOINTS,
        ros2=(Ros2Preset("wam7", "joint_trajectory_controller", _JOINTS),),
    )


def wam4() -> RobotDescription:
    """The 4-DOF WAM: joints 1-4 and a tool frame 0.35 m out (manual)."""
    return RobotDescription(
        name="wam4",
        links=_LINKS[:4],
        lower=_LOWER[:4],
        upper=_UPPER[:4],
        home=_HOME[:4],
        velocity_limits=(0.5,) * 4,
        tool_offset=0.35,
        inertia=_INERTIA[:3] + (_OUTER_LINK_4DOF,),
        position_gains=_POSITION_GAINS_4DOF,
        velocity_gains=_first(_VELOCITY_GAINS, 4),
        dynamics=JointDynamics(*(values[:4] for values in astuple(_DYNAMICS))),
        scenes=WAM_JOINTS,  # its joints 1-4 are the 7-DOF's (a scene's start fits it)
        ros2=(Ros2Preset("wam4", "joint_trajectory_controller", _JOINTS[:4]),),
    )


RECORDS = {"wam7": wam7, "wam4": wam4}  # the arms this file registers (uvs.robots.ROBOTS)
