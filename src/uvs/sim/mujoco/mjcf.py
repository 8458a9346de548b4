"""The MuJoCo model of an arm in its scene, generated from the arm's record (its description).

The DH table is the single source of truth: body ``link{i}`` sits at DH frame ``i-1`` and turns
about its z axis; the link's inertia (given in DH frame ``i``) and the visible capsules follow
from ``a``, ``d`` and ``alpha``. A site ``frame{i}`` marks DH frame ``i``, ``tool`` the tool frame
and ``marker`` the tracked point (the ball's or the box face's centre). Contacts are disabled:
the table and pipes are scenery, which keeps the physics the arm's own.

Long because the whole scene's MJCF (arm, hand objects, cameras, scenery) is generated here,
in one place, from the description.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from typing import Any

import cv2
import numpy as np

from uvs.errors import choice
from uvs.geometry import PinholeCamera, rot_x, rot_z
from uvs.robots import JointDynamics, RobotDescription
from uvs.sim.mujoco import mujoco

TIMESTEP = 0.002  # physics step = libbarrett's control period (500 Hz)
HANDS = ("ball", "box")
BALL_RADIUS = 0.033  # a tennis ball (m)
BOX_SIZE = (0.05, 0.05, 0.05)  # half sizes (m) of the textured box


def _fmt(values: Sequence[float] | np.ndarray) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def _quat(R: np.ndarray) -> str:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return _fmt(q)


def _radius(link: int) -> float:
    """Visible link radius: the shoulder/elbow links are thicker than the wrist."""
    return 0.06 if link < 4 else 0.04


def _add_link_shapes(body: ET.Element, i: int, a: float, d: float) -> None:
    r = _radius(i)
    ET.SubElement(
        body,
        "geom",
        type="cylinder",
        fromto=_fmt([0, 0, -r, 0, 0, r]),
        size=_fmt([r]),
        material="joint",
    )
    if d:
        ET.SubElement(
            body,
            "geom",
            type="capsule",
            fromto=_fmt([0, 0, 0, 0, 0, d]),
            size=_fmt([0.8 * r]),
            material="link",
        )
    if a:
        ET.SubElement(
            body,
            "geom",
            type="capsule",
            fromto=_fmt([0, 0, d, a, 0, d]),
            size=_fmt([0.8 * r]),
            material="link",
        )


def _add_hand(tool: ET.Element, marker: np.ndarray, hand: str, hand_rotation: np.ndarray) -> None:
    """A palm on the flange and the tracked object at ``marker`` (tool frame), turned by
    ``hand_rotation`` (the box's axes in the tool frame)."""
    palm_end = max(0.02, float(marker[2]) - 0.05)
    ET.SubElement(
        tool,
        "geom",
        type="cylinder",
        fromto=_fmt([0, 0, 0, 0, 0, palm_end]),
        size="0.04",
        material="joint",
    )
    ET.SubElement(
        tool,
        "geom",
        type="capsule",
        fromto=_fmt([0, 0, palm_end, *marker]),
        size="0.008",
        material="link",
    )
    if hand == "ball":
        ET.SubElement(
            tool,
            "geom",
            name="object",
            type="sphere",
            pos=_fmt(marker),
            size=_fmt([BALL_RADIUS]),
            material="ball",
        )
    else:
        ET.SubElement(
            tool,
            "geom",
            name="object",
            type="box",
            pos=_fmt(marker),
            quat=_quat(hand_rotation),
            size=_fmt(BOX_SIZE),
            material="pattern",
        )
    ET.SubElement(tool, "site", name="marker", pos=_fmt(marker), size="0.005")


def _joint_range(robot: RobotDescription, i: int) -> tuple[float, float]:
    """The joint's limits, widened to include home (the WAM's J4 home, 3.13, is 0.03 rad past
    the published 3.1 limit: the arm rests against its stop there)."""
    return min(robot.lower[i], robot.home[i]), max(robot.upper[i], robot.home[i])


def _add_robot(
    parent: ET.Element,
    robot: RobotDescription,
    dynamics: JointDynamics,
    marker: np.ndarray,
    hand: str,
    hand_rotation: np.ndarray,
) -> None:
    ET.SubElement(
        parent, "geom", type="cylinder", fromto="0 0 -0.8 0 0 -0.12", size="0.09", material="joint"
    )
    body = parent
    pos, R_prev = np.zeros(3), np.eye(3)
    if robot.mount is not None:  # a fixed frame between the base and joint 1
        m = robot.mount
        pos, R_prev = rot_z(m.offset) @ [m.a, 0.0, m.d], rot_z(m.offset) @ rot_x(m.alpha)
    for i, link in enumerate(robot.links):
        body = ET.SubElement(
            body,
            "body",
            name=f"link{i + 1}",
            pos=_fmt(pos),
            quat=_quat(R_prev @ rot_z(link.offset)),
        )
        ET.SubElement(
            body,
            "joint",
            name=robot.names[i],
            axis="0 0 1",
            range=_fmt(_joint_range(robot, i)),
            armature=_fmt([dynamics.armature[i]]),
            damping=_fmt([dynamics.damping[i]]),
            frictionloss=_fmt([dynamics.frictionloss[i]]),
        )
        pos, R_prev = np.array([link.a, 0.0, link.d]), rot_x(link.alpha)
        if robot.inertia:
            inertia = robot.inertia[i]
            ET.SubElement(
                body,
                "inertial",
                pos=_fmt(pos + R_prev @ np.asarray(inertia.com)),
                quat=_quat(R_prev),
                mass=_fmt([inertia.mass]),
                diaginertia=_fmt(inertia.inertia),
            )
        ET.SubElement(
            body, "site", name=f"frame{i + 1}", pos=_fmt(pos), quat=_quat(R_prev), size="0.01"
        )
        _add_link_shapes(body, i, link.a, link.d)
    tool_pos = pos + R_prev[:, 2] * robot.tool_offset
    if robot.tool_offset:  # the 4-DOF WAM's outer link, out to its tool plate
        ET.SubElement(
            body,
            "geom",
            type="capsule",
            fromto=_fmt([*pos, *tool_pos]),
            size=_fmt([0.8 * _radius(robot.dof)]),
            material="link",
        )
    tool = ET.SubElement(
        body,
        "body",
        name="tool",
        pos=_fmt(tool_pos),
        quat=_quat(R_prev),
    )
    ET.SubElement(tool, "site", name="tool", size="0.01")
    _add_hand(tool, marker, hand, hand_rotation)


def _add_props(world: ET.Element) -> None:
    """Floor, table, the seed's mock-industrial pipe set-up, and a (mocap) target marker."""
    ET.SubElement(
        world, "geom", name="floor", type="plane", pos="0 0 -0.8", size="4 4 0.1", material="floor"
    )
    table_top = -0.3
    ET.SubElement(
        world,
        "geom",
        name="table",
        type="box",
        pos=_fmt([1.0, 0.0, table_top - 0.02]),
        size="0.4 0.6 0.02",
        material="table",
    )
    for x, y in ((0.65, -0.55), (1.35, -0.55), (0.65, 0.55), (1.35, 0.55)):
        ET.SubElement(
            world,
            "geom",
            type="cylinder",
            size="0.025",
            fromto=_fmt([x, y, -0.8, x, y, table_top - 0.04]),
            material="table",
        )
    pipes = (  # (from, to, radius): two risers, a header between them, an elbow run
        ((0.85, -0.35, table_top), (0.85, -0.35, 0.15), 0.04),
        ((0.85, 0.35, table_top), (0.85, 0.35, 0.15), 0.04),
        ((0.85, -0.35, 0.15), (0.85, 0.35, 0.15), 0.035),
        ((1.15, -0.4, table_top + 0.05), (1.15, 0.4, table_top + 0.05), 0.05),
        ((1.15, 0.1, table_top + 0.05), (1.15, 0.1, 0.0), 0.03),
    )
    for start, end, radius in pipes:
        ET.SubElement(
            world,
            "geom",
            type="cylinder",
            fromto=_fmt([*start, *end]),
            size=_fmt([radius]),
            material="pipe",
        )
    for x in (0.85,):
        for y in (-0.35, 0.35):
            ET.SubElement(
                world,
                "geom",
                type="cylinder",
                size="0.055",
                fromto=_fmt([x, y, 0.1, x, y, 0.13]),
                material="flange",
            )
    target = ET.SubElement(world, "body", name="target", mocap="true", pos="0.85 0 0.2")
    ET.SubElement(target, "geom", name="target", type="sphere", size="0.02", material="target")


def _add_occluder(world: ET.Element, radius: float, half_length: float) -> None:
    """A vertical pole on a mocap body ``occluder`` (the world moves it on the clock)."""
    body = ET.SubElement(world, "body", name="occluder", mocap="true", pos="0 0 -10")
    ET.SubElement(
        body,
        "geom",
        name="occluder",
        type="cylinder",
        size=_fmt([radius, half_length]),
        material="occluder",
    )


def _camera_attributes(camera: PinholeCamera) -> dict[str, str]:
    """MJCF camera at ``camera``'s pose and intrinsics (MuJoCo looks along -z, y up)."""
    k = camera.intrinsics
    R = camera.R
    offset = ((k.width - 1) / 2.0 - k.cx, (k.height - 1) / 2.0 - k.cy)
    return {
        "pos": _fmt(camera.C),
        "xyaxes": _fmt([*R[0], *(-R[1])]),
        "resolution": f"{k.width} {k.height}",
        "sensorsize": _fmt([k.width, k.height]),  # 1 length unit per pixel
        "focalpixel": _fmt([k.fx, k.fy]),
        "principalpixel": _fmt(offset),
    }


def _assets(root: ET.Element) -> None:
    asset = ET.SubElement(root, "asset")
    ET.SubElement(
        asset,
        "texture",
        name="floor",
        type="2d",
        builtin="checker",
        width="256",
        height="256",
        rgb1="0.45 0.45 0.48",
        rgb2="0.35 0.35 0.38",
    )
    faces = dict(zip(CUBE_FACES, PATTERN_FILES, strict=True))
    ET.SubElement(asset, "texture", name="pattern", type="cube", **faces)
    ET.SubElement(asset, "material", name="floor", texture="floor", texrepeat="8 8")
    # lit evenly (a printed pattern under lab lights): its look barely changes as it turns
    ET.SubElement(
        asset, "material", name="pattern", texture="pattern", emission="0.6", specular="0"
    )
    for name, rgba in (
        ("link", "0.85 0.85 0.83 1"),
        ("joint", "0.15 0.15 0.17 1"),
        ("ball", "0.8 0.95 0.2 1"),
        ("table", "0.55 0.42 0.3 1"),
        ("pipe", "0.6 0.62 0.65 1"),
        ("flange", "0.75 0.45 0.1 1"),
        ("target", "1 0 0 1"),
        ("occluder", "0.25 0.3 0.45 1"),
    ):
        ET.SubElement(
            asset,
            "material",
            name=name,
            rgba=rgba,
            specular="0.2",
            reflectance="0",
            emission="1" if name == "target" else "0",
        )


def mjcf(
    robot: RobotDescription,
    *,
    marker: Sequence[float] = (0.0, 0.0, 0.1),
    hand: str = "ball",
    hand_rotation: np.ndarray | None = None,
    cameras: Mapping[str, PinholeCamera] | None = None,
    dynamics: JointDynamics | None = None,
    props: bool = True,
    occluder: tuple[float, float] | None = None,
) -> str:
    """MJCF text of ``robot`` holding the ``hand`` object at ``marker`` (tool frame, its axes
    turned by ``hand_rotation``), with fixed ``cameras`` by name, (with ``props``) the table,
    pipes and target marker, and an ``occluder`` pole (radius, half length) if given; the
    joints' ``dynamics`` are the robot record's unless given."""
    choice("hand", hand, HANDS)
    dynamics = dynamics or robot.need("dynamics")
    dynamics.check(robot.dof)
    marker = np.asarray(marker, float)
    cameras = dict(cameras or {})
    size = max([(c.width, c.height) for c in cameras.values()] or [(640, 480)])
    root = ET.Element("mujoco", model=robot.name)
    ET.SubElement(root, "compiler", angle="radian", autolimits="true", inertiafromgeom="false")
    option = ET.SubElement(root, "option", timestep=_fmt([TIMESTEP]), integrator="implicitfast")
    ET.SubElement(option, "flag", contact="disable")
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "global", offwidth=str(size[0]), offheight=str(size[1]))
    ET.SubElement(visual, "quality", shadowsize="0", offsamples="0")
    ET.SubElement(visual, "map", znear="0.01", zfar="20")
    ET.SubElement(root, "statistic", extent="2", center="0.5 0 0")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0", group="1")
    ET.SubElement(default, "site", group="5")
    _assets(root)
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(
        world,
        "light",
        name="top",
        pos="0.5 0 3",
        dir="0 0 -1",
        directional="true",
        castshadow="false",
        diffuse="0.7 0.7 0.7",
    )
    if props:
        _add_props(world)
    if occluder is not None:
        _add_occluder(world, *occluder)
    for name, camera in cameras.items():
        ET.SubElement(world, "camera", name=name, **_camera_attributes(camera))
    hand_rotation = np.eye(3) if hand_rotation is None else np.asarray(hand_rotation, float)
    _add_robot(world, robot, dynamics, marker, hand, hand_rotation)
    actuator = ET.SubElement(root, "actuator")
    for i, name in enumerate(robot.names):
        peak = dynamics.peak_torque[i]
        ET.SubElement(actuator, "motor", name=name, joint=name, ctrlrange=_fmt([-peak, peak]))
    return ET.tostring(root, encoding="unicode")


CUBE_FACES = ("fileright", "fileleft", "fileup", "filedown", "filefront", "fileback")
PATTERN_FILES = tuple(f"pattern_{i}.png" for i in range(6))


def pattern_image(seed: int, size: int = 128) -> np.ndarray:
    """A rich, non-repeating colour texture (multi-scale blurred noise, full contrast): each
    face of the hand's box gets its own, so registration trackers cannot slide between faces."""
    rng = np.random.default_rng(seed)
    image = np.zeros((size, size, 3))
    for sigma, weight in ((1.5, 0.5), (4.0, 1.0), (10.0, 1.0)):
        noise = rng.normal(size=(size, size, 3))
        image += weight * cv2.GaussianBlur(noise, (0, 0), sigma) * sigma
    low, high = np.percentile(image, (2, 98))
    return np.clip((image - low) / (high - low) * 255, 0, 255).astype(np.uint8)


def texture_assets() -> dict[str, bytes]:
    """The PNG files the model's textures name, made in memory."""
    return {
        name: cv2.imencode(".png", pattern_image(i))[1].tobytes()
        for i, name in enumerate(PATTERN_FILES)
    }


def build_model(robot: RobotDescription, **kwargs: Any) -> mujoco.MjModel:
    """Compile :func:`mjcf` (same keyword arguments)."""
    return mujoco.MjModel.from_xml_string(mjcf(robot, **kwargs), assets=texture_assets())
