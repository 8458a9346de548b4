"""Servo episodes with real vision on the MuJoCo WAM: rendered frames -> tracker -> servo.

The same targets can be run with the privileged point source (the true projection of the same
tool point, with pixel noise), so the cost of real vision shows. Errors are reported both as the
servo measured them and against the true projection of the tracked point.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from uvs.control.jacobian import explore_jacobian
from uvs.control.records import Observer
from uvs.control.servo import Servo, ServoConfig, ServoResult
from uvs.features.tracked import TrackedFeatures
from uvs.protocols import FeatureSource
from uvs.sim.mujoco.picking import facing_face, point_sensor
from uvs.sim.mujoco.world import CAMERA_SETS, MujocoWorld
from uvs.sim.scenes import ServoScene, scene
from uvs.tracking import make_tracker


@dataclass(frozen=True)
class VisionSpec:
    """A 3-DOF reach seen by ``cameras`` rendered cameras (with depth features if ``depth``)."""

    scene: str | ServoScene = "3dof-near"
    cameras: int = 1
    depth: bool = True
    tracker: str = "lmes"  # or "privileged": the true projection with pixel noise
    pixel_noise: float = 0.5
    servo: ServoConfig = field(default_factory=ServoConfig)


@dataclass
class VisionRun:
    """A built episode: world, feature source, goal; ``run`` explores and servos."""

    world: MujocoWorld
    source: FeatureSource
    truth: FeatureSource  # true projections of the tracked point (no noise)
    goal: np.ndarray
    regions: list[np.ndarray]
    camera_names: tuple[str, ...]
    target: FeatureSource | None = None  # trackers on the target regions: a goal that follows

    def run(self, config: ServoConfig, observers: Sequence[Observer] = ()) -> ServoResult:
        J0 = explore_jacobian(self.world.arm, self.source)
        servo = Servo(self.world.arm, self.source, self.source.layout, config, observers)
        return servo.run(self.goal if self.target is None else self.target, J0)

    def true_errors(self) -> tuple[float, float | None]:
        """Image (px) and depth (m) error of the true tracked point against the goal."""
        e = self.goal - self.truth.true_features(self.world.arm.joint_positions())
        return self.source.layout.image_error(e), self.source.layout.depth_error(e)


@dataclass(frozen=True)
class Selection:
    """What to track in each camera (a point or 4 corners) and the goal feature vector; with
    ``target_regions`` (4 corners per camera) the goal is tracked too."""

    regions: list[np.ndarray]
    goal: np.ndarray
    target_regions: list[np.ndarray] | None = None


def vision_world(spec: VisionSpec, seed: int) -> MujocoWorld:
    """The MuJoCo 3-DOF world of episode ``seed`` with the textured hand cube."""
    return MujocoWorld.build(
        scene(spec.scene),
        cameras=spec.cameras,
        depth=spec.depth,
        hand="box",
        pixel_noise=spec.pixel_noise,
        rng=np.random.default_rng([seed, 1]),
    )


def auto_selection(world: MujocoWorld, seed: int) -> tuple[Selection, np.ndarray]:
    """Pick as a user would: the cube face each camera sees, and a reachable goal for the
    centre of camera 0's face (its tool-frame point is returned too)."""
    names = CAMERA_SETS[len(world.sensor.cameras)]
    picks = [facing_face(world, name) for name in names]
    tool_point = picks[0].tool_point
    truth = point_sensor(world, tool_point, depth=world.layout.has_depth)
    q_goal, _ = world.sample_target(np.random.default_rng([seed, 0]))
    return Selection([p.corners for p in picks], truth.true_features(q_goal)), tool_point


def build_vision_run(
    spec: VisionSpec,
    seed: int,
    world: MujocoWorld | None = None,
    selection: Selection | None = None,
) -> VisionRun:
    """Trackers started on the selection (default: :func:`auto_selection`), ready to run."""
    world = world or vision_world(spec, seed)
    names = CAMERA_SETS[spec.cameras]
    auto, tool_point = auto_selection(world, seed)
    selection = selection or auto
    truth = point_sensor(world, tool_point, depth=spec.depth)
    if spec.tracker == "privileged":
        source: FeatureSource = point_sensor(
            world,
            tool_point,
            depth=spec.depth,
            pixel_noise=spec.pixel_noise,
            rng=np.random.default_rng([seed, 2]),
        )
    else:
        source = _tracked(world, names, spec, selection.regions)
    target = None
    if selection.target_regions is not None:
        target = _tracked(world, names, spec, selection.target_regions)
    goal = source.layout.check_target(selection.goal, "target")
    return VisionRun(world, source, truth, goal, selection.regions, names, target)


def _tracked(
    world: MujocoWorld, names: Sequence[str], spec: VisionSpec, regions: Sequence[np.ndarray]
) -> TrackedFeatures:
    """One ``spec.tracker`` per camera started on ``regions``, tracking every rendered frame."""
    cameras = [world.camera(name) for name in names]
    tracked = TrackedFeatures(
        cameras, [make_tracker(spec.tracker) for _ in names], depth=spec.depth
    )
    tracked.initialize(regions)
    world.clock.subscribe(tracked.poll)
    return tracked
