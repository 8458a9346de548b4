"""What a simulated robot's driver sees of a MuJoCo world: its arm with every joint active (a
wam_node or a ros2_control hardware interface drives every joint; a run chooses its own)."""

from __future__ import annotations

from uvs.robots import ActiveSubset
from uvs.sim.mujoco.world import MujocoArm, MujocoWorld


def every_joint(world: MujocoWorld) -> MujocoArm:
    """A second view of ``world``'s arm with every joint active (the world's arm steps it); the
    joints a run leaves alone start at the scene's start."""
    robot = world.scene.robot()
    subset = ActiveSubset(robot, range(robot.dof), locked=world.scene.start)
    return MujocoArm(subset, world.arm.controller, world.clock, steps=False)
