"""The Franka Emika Panda (7-DOF), from its modified (Craig) DH table.

Sources: the modified DH parameters, joint position limits, joint velocity limits (2.175 rad/s on
joints 1-4, 2.61 on 5-7) and joint torque limits (87 / 12 N m) from Franka's "Robot and interface
specifications" (frankaemika.github.io/docs/control_parameters.html); link masses from the
identification of Gaz, Cognetti, Oliva, Robuffo Giordano and De Luca, "Dynamic identification of the
Franka Emika Panda robot with retrieval of feasible parameters using penalty-based optimization",
IEEE RA-L 2019. Centres of mass and inertia tensors are rod approximations here. Joint names are
franka_ros2's (``fr3_joint1``... on an FR3, whose table is the Panda's). Gains are simulation
parameters chosen for the MuJoCo model (not Franka's); its joint dynamics are *assumed* as the WAM's
are, the peak torques Franka's. The servo scenes run on the WAM-like joint order; the Panda's elbow
bends the other way. The table is converted to the library's standard DH links
(:func:`~uvs.robots.description.from_modified_dh`); the tool frame is the flange.
"""

from __future__ import annotations

from math import pi

from uvs.robots.description import PIDGains, RobotDescription, from_modified_dh, rod_inertia
from uvs.robots.record import JointDynamics, Ros2Preset, SceneMapping

# (a_{i-1}, alpha_{i-1}, d_i, theta offset) per joint, then the flange (a_7, alpha_7, d_F)
MODIFIED_DH = (
    (0.0, 0.0, 0.333, 0.0),
    (0.0, -pi / 2, 0.0, 0.0),
    (0.0, pi / 2, 0.316, 0.0),
    (0.0825, pi / 2, 0.0, 0.0),
    (-0.0825, -pi / 2, 0.384, 0.0),
    (0.0, pi / 2, 0.0, 0.0),
    (0.088, pi / 2, 0.0, 0.0),
)
FLANGE = (0.0, 0.0, 0.107)
_LOWER = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)
_UPPER = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)
_MASSES = (4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522)
_RADII = (0.06, 0.06, 0.06, 0.06, 0.05, 0.05, 0.04)
_NAMES = tuple(f"panda_joint{i}" for i in range(1, 8))


def panda() -> RobotDescription:
    """The Panda; tool frame at the flange (zero configuration: flange at (0.088, 0, 0.926) m,
    pointing down)."""
    links, mount, flange = from_modified_dh(MODIFIED_DH, FLANGE)
    return RobotDescription(
        name="panda",
        links=links,
        lower=_LOWER,
        upper=_UPPER,
        home=(0.0, -pi / 4, 0.0, -3 * pi / 4, 0.0, pi / 2, pi / 4),  # Franka's "ready" pose
        velocity_limits=(2.175,) * 4 + (2.61,) * 3,
        tool_offset=flange,
        inertia=tuple(
            rod_inertia(link, m, r) for link, m, r in zip(links, _MASSES, _RADII, strict=True)
        ),
        position_gains=PIDGains(
            kp=(900, 1500, 900, 900, 100, 100, 30),
            ki=(5, 5, 5, 5, 1, 1, 0.5),
            kd=(15, 20, 15, 15, 2, 2, 0.5),
            torque_limits=(40, 40, 30, 30, 8, 8, 6),
        ),
        velocity_gains=PIDGains(kp=(40, 40, 30, 30, 6, 6, 3), ki=(0,) * 7, kd=(0,) * 7),
        joint_names=_NAMES,
        mount=mount,
        dynamics=JointDynamics(
            armature=(0.2, 0.2, 0.2, 0.2, 0.05, 0.05, 0.05),
            damping=(0.3, 0.3, 0.3, 0.3, 0.05, 0.05, 0.02),
            frictionloss=(0.1, 0.1, 0.1, 0.1, 0.02, 0.02, 0.01),
            peak_torque=(87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0),  # N m (Franka's)
        ),
        scenes=SceneMapping(
            (0.0, -0.24, 0.0, -1.54, 0.0, 1.51, 0.0), tuple(range(7)), (1, 1, 1, -1, 1, 1, 1)
        ),
        ros2=(
            Ros2Preset("panda", "panda_arm_controller"),
            Ros2Preset(
                "fr3", "fr3_arm_controller", tuple(n.replace("panda", "fr3") for n in _NAMES)
            ),
        ),
    )


RECORDS = {"panda": panda}  # the arms this file registers (uvs.robots.ROBOTS)
