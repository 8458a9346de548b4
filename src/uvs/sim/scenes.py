"""Servo scenes as data: which WAM joints move, where they start, where the cameras are.

The 2- and 3-DOF scenes are the seed's experiments (joints 2, 4 and joints 1, 2, 4, from the WAM's
``SCENE_START``); 4 and 7 DOF add joints for the benchmark; ``3dof-near-occluded`` carries a pole
across the camera's view mid-run (:class:`Occluder`). Targets are drawn in joint space inside
``target_ranges`` and projected, so every target is reachable. Every scene runs on the 7-DOF WAM
(``robot_name``) or, when its active joints are among joints 1-4, on the 4-DOF one
(``robot_name="wam4"``); on another arm (:func:`on_arm`: the UR5e, Panda, Gen3) the arm's joints
that play the WAM joints' parts move, from a start that puts the hand where the WAM's is (the arm's
record's ``scenes``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvs.errors import ParameterError, choice
from uvs.geometry import Intrinsics, OrthographicCamera, PinholeCamera, StereoRig
from uvs.robots import ActiveSubset, RobotDescription, robot
from uvs.robots.wam import SCENE_START

# A RealSense-like colour stream: 640 x 480, fx ~ fy ~ 610.
REALSENSE_640 = Intrinsics(fx=610.0, fy=610.0, cx=319.5, cy=239.5, width=640, height=480)

# The perfect-3-D sensor's views: 1 px per mm over a 2 m square around the rig's target.
PER_MM = Intrinsics(fx=1000.0, fy=1000.0, cx=999.5, cy=999.5, width=2000, height=2000)


@dataclass(frozen=True)
class Occluder:
    """A vertical pole carried across the view mid-run, between the camera and the hand.

    The pole (a cylinder of ``radius`` and ``half_length``, m) stands ``distance`` m in front of
    the rig centre on its line of sight and sweeps, at constant speed and left to right in the
    image, across the whole field of view from ``start`` to ``start + duration`` s of the run's
    clock; before and after it waits out of view. So it passes in front of the hand wherever the
    hand is in the image (at 0.6 m a 7 cm pole is ~140 px wide).
    """

    distance: float = 0.6
    radius: float = 0.07
    half_length: float = 0.5
    start: float = 12.0  # the first servo steps after the Jacobian's exploration
    duration: float = 3.0

    def __post_init__(self) -> None:
        for name in ("distance", "radius", "half_length", "duration"):
            if not getattr(self, name) > 0:
                raise ParameterError(name, getattr(self, name), "a positive number (m or s)")
        if not self.start >= 0:
            raise ParameterError("start", self.start, "a time >= 0 (s)")


@dataclass(frozen=True)
class ServoScene:
    """A servo experiment on the WAM: active joints, start, target region, cameras."""

    name: str
    active: tuple[int, ...]  # 0-based joint indices
    start: tuple[float, ...]  # full joint vector (locked joints stay here)
    target_ranges: tuple[tuple[float, float], ...]  # per active joint, absolute (rad)
    marker: tuple[float, float, float] = (0.06, 0.0, 0.15)  # a ball held in the hand
    rig_center: tuple[float, float, float] = (1.6, -1.7, 1.0)
    rig_target: tuple[float, float, float] = (0.3, 0.0, 0.55)
    baseline: float = 0.9
    occluder: Occluder | None = None

    robot_name: str = "wam7"

    def __post_init__(self) -> None:
        """Fit ``start`` to the robot: a 7-DOF start with a straight wrist (its joints 5-7 at
        zero) is the same pose on the 4-DOF WAM, whose tool frame has the 7-DOF flange's axes."""
        dof = self.robot().dof
        if max(self.active) >= dof:
            joints = ", ".join(str(i + 1) for i in self.active)
            raise ParameterError(
                "active", f"joints {joints}", f"joints 1..{dof} of the {dof}-DOF {self.robot_name}"
            )
        if len(self.start) < dof or any(self.start[dof:]):
            raise ParameterError(
                "start", self.start, f"{dof} joint angles of {self.robot_name} (more only if zero)"
            )
        object.__setattr__(self, "start", tuple(float(v) for v in self.start[:dof]))

    def robot(self) -> RobotDescription:
        return robot(self.robot_name)

    def subset(self) -> ActiveSubset:
        return ActiveSubset(self.robot(), self.active, locked=self.start, marker=self.marker)

    def start_active(self) -> np.ndarray:
        return np.asarray(self.start)[list(self.active)]

    def cameras(
        self, n: int, intrinsics: Intrinsics | Sequence[Intrinsics] = REALSENSE_640
    ) -> list[PinholeCamera]:
        """One camera at the rig centre, or two side by side (seed 4.1); ``intrinsics``: one
        for all, or each camera's, left first (the seed's pinhole + CCD pair)."""
        choice("cameras", str(n), ("1", "2"))
        own = [intrinsics] * n if isinstance(intrinsics, Intrinsics) else list(intrinsics)
        if len(own) != n:
            raise ParameterError("intrinsics", intrinsics, f"one Intrinsics, or {n}")
        if n == 1:
            return [PinholeCamera.look_at(self.rig_center, self.rig_target, own[0])]
        return StereoRig.side_by_side(self.rig_center, self.rig_target, self.baseline, own).cameras

    def perfect_3d_views(self, distance: float = 2.0) -> list[OrthographicCamera]:
        """The seed's perfect 3-D coordinates as two orthographic views of :data:`PER_MM`,
        along world y and along world x through the rig's target: (u, v) = (x, -z) and (y, -z)
        in millimetres about the target, so 1 px of image error is 1 mm in the world."""
        target = np.asarray(self.rig_target, float)
        return [
            OrthographicCamera.look_at(target + distance * axis, target, PER_MM)
            for axis in (np.array([0.0, -1.0, 0.0]), np.array([1.0, 0.0, 0.0]))
        ]

    def occluder_position(self, t: float, intrinsics: Intrinsics = REALSENSE_640) -> np.ndarray:
        """The world position of the occluder's centre at time ``t`` (s)."""
        if self.occluder is None:
            raise ParameterError(
                "occluder", None, f"a scene with an occluder ({self.name} has none)"
            )
        o = self.occluder
        centre = np.asarray(self.rig_center, float)
        ahead = np.asarray(self.rig_target, float) - centre
        ahead /= np.linalg.norm(ahead)
        right = np.cross(ahead, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        # past the image's edges by the pole's radius and a margin, on both sides
        reach = 1.2 * (intrinsics.width / 2) / intrinsics.fx * o.distance + 2 * o.radius
        phase = float(np.clip((t - o.start) / o.duration, 0.0, 1.0))
        return centre + o.distance * ahead + (2 * phase - 1) * reach * right

    def sample_joints(self, rng: np.random.Generator) -> np.ndarray:
        lows, highs = np.array(self.target_ranges).T
        return rng.uniform(lows, highs)


# With the upper arm vertical, joints 1 and 3 turn about the same axis: tilt it for 4 and 7 DOF.
_START_TILTED = (0.0, 0.4, *SCENE_START[2:])
_Q1, _Q2, _Q3, _Q4 = (-0.6, 0.6), (-0.3, 0.7), (-0.5, 0.5), (0.7, 2.0)
_WRIST = ((-0.6, 0.6), (-0.6, 0.6), (-0.8, 0.8))

SCENES = {
    "2dof": ServoScene("2dof", (1, 3), SCENE_START, (_Q2, _Q4)),
    "3dof": ServoScene("3dof", (0, 1, 3), SCENE_START, (_Q1, _Q2, _Q4)),
    # The same reach with the cameras 1.5 m from the workspace centre (the far rig's ~2.2 m
    # shrinks the hand's 10 cm marker to 30 px): the real-vision experiments and the demo.
    "3dof-near": ServoScene(
        "3dof-near",
        (0, 1, 3),
        SCENE_START,
        (_Q1, _Q2, _Q4),
        rig_center=(1.4, -1.2, 0.75),
        rig_target=(0.5, 0.0, 0.45),
    ),
    "3dof-near-occluded": ServoScene(
        "3dof-near-occluded",
        (0, 1, 3),
        SCENE_START,
        (_Q1, _Q2, _Q4),
        rig_center=(1.4, -1.2, 0.75),
        rig_target=(0.5, 0.0, 0.45),
        occluder=Occluder(),
    ),
    "4dof": ServoScene("4dof", (0, 1, 2, 3), _START_TILTED, (_Q1, _Q2, _Q3, _Q4)),
    "7dof": ServoScene("7dof", tuple(range(7)), _START_TILTED, (_Q1, _Q2, _Q3, _Q4, *_WRIST)),
}


LIMIT_MARGIN = 0.25  # rad: targets this far inside the arms' limits (the servo's path too)


def on_arm(base: ServoScene, robot_name: str) -> ServoScene:
    """The WAM scene ``base`` on ``robot_name``: the arm joints playing the active WAM joints'
    parts, the WAM's start offsets and target ranges carried over (inside the arm's limits), as
    its record's :class:`~uvs.robots.record.SceneMapping` says. The WAMs' scenes are returned
    as they are."""
    description = robot(robot_name)
    arm = description.need("scenes")
    if arm.native:
        return base
    start = np.array(arm.start)
    for i, j in enumerate(arm.joints):
        if j is not None:
            start[j] += arm.signs[i] * (base.start[i] - SCENE_START[i])
    active, ranges = [], []
    for i, (low, high) in zip(base.active, base.target_ranges, strict=True):
        j = arm.joints[i]
        if j is None:
            continue
        ends = sorted(start[j] + arm.signs[i] * (v - base.start[i]) for v in (low, high))
        active.append(j)
        low, high = description.lower[j] + LIMIT_MARGIN, description.upper[j] - LIMIT_MARGIN
        ranges.append((max(ends[0], low), min(ends[1], high)))
    lift = np.array([0.0, 0.0, arm.rig_lift])
    return dataclasses.replace(
        base,
        rig_center=tuple(map(float, base.rig_center + lift)),
        rig_target=tuple(map(float, base.rig_target + lift)),
        active=tuple(active),
        start=tuple(map(float, start)),
        target_ranges=tuple(ranges),
        robot_name=robot_name,
    )


def scene(name: str | ServoScene, robot_name: str | None = None) -> ServoScene:
    """A scene by name (one of :data:`SCENES`), on ``robot_name`` if given (:func:`on_arm`); a
    ServoScene is returned as it is."""
    if isinstance(name, ServoScene):
        return name
    base = SCENES[choice("scene", name, SCENES)]
    return base if robot_name is None else on_arm(base, robot_name)
