"""What a user would click in a simulated camera: the hand object's face that looks at it.

Privileged (it reads the model), so the headless demo and the benches can pick the tracked
region and a reachable target the way a person at the GUI would.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from uvs.geometry import PinholeCamera
from uvs.robots import ActiveSubset
from uvs.sim.base import PointSensor
from uvs.sim.mujoco import mujoco
from uvs.sim.mujoco.world import MujocoWorld


@dataclass(frozen=True)
class FacePick:
    """The object's face seen by a camera: its corners in the image and its centre on the tool."""

    corners: np.ndarray  # (4, 2) pixels, in cyclic order
    tool_point: np.ndarray  # (3,) face centre in the tool frame (m)


def facing_face(world: MujocoWorld, camera: str) -> FacePick:
    """The face of the box held in the hand that points most directly at ``camera``."""
    model, data = world.arm.model, world.arm.data
    mujoco.mj_forward(model, data)
    geom = model.geom("object")
    if geom.type[0] != mujoco.mjtGeom.mjGEOM_BOX:
        raise ValueError("picking a face needs the box hand (MujocoWorld.build(..., hand='box'))")
    centre, R, half = data.geom_xpos[geom.id], data.geom_xmat[geom.id].reshape(3, 3), geom.size
    pinhole: PinholeCamera = world.pinholes[camera]
    best = None
    for axis in range(3):
        for sign in (1.0, -1.0):
            normal = sign * R[:, axis]
            face = centre + half[axis] * normal
            toward = pinhole.C - face
            score = float(normal @ toward / np.linalg.norm(toward))
            if best is None or score > best[0]:
                best = (score, axis, face)
    _, axis, face = best
    a, b = (k for k in range(3) if k != axis)
    ea, eb = half[a] * R[:, a], half[b] * R[:, b]
    corners_world = np.array([face + ea + eb, face - ea + eb, face - ea - eb, face + ea - eb])
    corners, _ = pinhole.project(corners_world)
    subset = world.scene.subset()
    T = subset.chain.fk(subset.expand(world.arm.joint_positions()))
    return FacePick(corners, T[:3, :3].T @ (face - T[:3, 3]))


def point_sensor(world: MujocoWorld, tool_point: np.ndarray, **kwargs: Any) -> PointSensor:
    """True projections of a point fixed on the tool (noise and depth as in ``PointSensor``)."""
    scene = world.scene
    subset = ActiveSubset(scene.robot(), scene.active, locked=scene.start, marker=tool_point)
    return PointSensor(world.arm, world.sensor.cameras, point=subset.marker_position, **kwargs)
