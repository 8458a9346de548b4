"""``world = "mujoco"``: the scene on the MuJoCo arm, its RGB-D cameras rendered and tracked
(:mod:`uvs.sim.mujoco`), the task picked automatically, in the GUI or given; with the ``marker``
tracker the scene's marker ball is only projected, as on the geometric world."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from uvs.clock import SENSING
from uvs.features.task import Task
from uvs.features.tracked import CameraFeed, TrackedFeatures
from uvs.protocols import Clock, FeatureSource, Frame
from uvs.runs.run import Run
from uvs.runs.schema import MARKER, PRIVILEGED
from uvs.runs.worlds.geometric import checked_goal, projected, refuse_task, sensor_options
from uvs.tracking import make_tracker

if TYPE_CHECKING:
    from uvs.runs.config import RunConfig
    from uvs.sim.mujoco.world import MujocoWorld

SECTION = None  # no section of its own


def not_taken(config: RunConfig) -> list[str]:
    """The fields this world's feature source ignores (they must stay at their defaults)."""
    name = config.tracker.name
    if name == MARKER:  # projected, as on the geometric world
        return ["gui", "tracker.redetect"]
    if name == PRIVILEGED:  # the face centre's projection with pixel noise only
        return ["tracker.redetect", "cameras.depth_noise", "cameras.latency"]
    return ["cameras.pixel_noise", "cameras.depth_noise", "cameras.latency"]  # a tracker


def check(config: RunConfig) -> None:
    """This world's cross-field checks: none beyond the configuration's own."""


def build(config: RunConfig) -> MujocoWorld:
    """The MuJoCo world of ``config``."""
    from uvs.sim.mujoco.world import MujocoWorld

    return MujocoWorld.build(
        config.servo_scene(),
        **sensor_options(config),
        # the scene's marker ball is only projected; a tracker needs the textured cube
        hand="ball" if config.tracker.name == MARKER else "box",
        realtime=config.realtime,
    )


def auto_task(world: MujocoWorld, seed: int) -> tuple[Task, np.ndarray]:
    """Pick as a user would on the MuJoCo world: the cube face each camera sees, and a reachable
    goal for the centre of camera 0's face (its point in the tool frame is returned too)."""
    from uvs.sim.mujoco.picking import facing_face, point_sensor
    from uvs.sim.mujoco.world import CAMERA_SETS

    picks = [facing_face(world, name) for name in CAMERA_SETS[len(world.sensor.cameras)]]
    tool_point = picks[0].tool_point
    truth = point_sensor(world, tool_point, depth=world.layout.has_depth)
    q_goal, _ = world.sample_target(np.random.default_rng([seed, 0]))
    return Task([p.corners for p in picks], truth.true_features(q_goal)), tool_point


def open(config: RunConfig, task: Task | None = None, world: MujocoWorld | None = None) -> Run:
    """The run of ``config`` on ``world`` (default: :func:`build`'s; closed with the run, or
    here if building the run fails), tracking ``task`` (default: the GUI's pick with ``gui``,
    else the automatic one)."""
    if config.tracker.name not in (PRIVILEGED, MARKER):
        make_tracker(config.tracker.name)  # an unknown name fails here, before the world is built
    world = world or build(config)
    try:
        if config.tracker.name == MARKER:
            refuse_task(task, "the projected marker")
            return projected(config, world)
        return _tracked(config, world, task)
    except BaseException:
        world.close()
        raise


def _tracked(config: RunConfig, world: MujocoWorld, task: Task | None) -> Run:
    from uvs.sim.mujoco.picking import point_sensor
    from uvs.sim.mujoco.world import CAMERA_SETS

    names = CAMERA_SETS[config.camera_count]
    auto, tool_point = auto_task(world, config.seed)
    gui = None
    if task is None and config.gui:
        from uvs.interface.selection import pick_selection

        cameras = {name: world.camera(name) for name in names}
        gui, regions, goal, target_regions = pick_selection(cameras, config.depth, "uvs")
        task = Task(regions, goal, target_regions)
    picked = task is not None or bool(config.target)
    task = task or auto
    truth_source = point_sensor(world, tool_point, depth=config.depth)
    tracked = target = None
    if config.tracker.name == PRIVILEGED:
        source: FeatureSource = point_sensor(
            world,
            tool_point,
            depth=config.depth,
            pixel_noise=config.cameras.pixel_noise,
            rng=np.random.default_rng([config.seed, 2]),
        )
    else:
        cameras = [world.camera(name) for name in names]
        feed = CameraFeed(cameras, [])
        frames = feed.read()  # the frames every tracker starts on
        tracked = _track(config, frames, task.regions, world.clock)
        feed.features.append(tracked)
        if task.target_regions is not None:
            target = _track(config, frames, task.target_regions, world.clock)
            feed.features.append(target)
        world.clock.subscribe(feed, SENSING)
        source = tracked
    layout = source.layout
    goal = checked_goal(config, layout, task.goal)

    def true_errors() -> tuple[float, float | None]:
        e = goal - truth_source.true_features(world.arm.joint_positions())
        return layout.image_error(e), layout.depth_error(e)

    run = Run(
        config,
        world.arm,
        source,
        layout,
        goal,
        world.clock,
        f"MuJoCo WAM ({', '.join(world.arm.joint_names)}), {config.camera_count} "
        f"RGB{'-D' if config.depth else ''} camera(s), tracker {config.tracker.name}",
        target=target,
        tracked=tracked,
        world=world,
        truth=None if picked else true_errors,
        gui=gui,
        closers=[world.close],
    )
    if gui is not None:
        gui.stop = run.stop
        run.closers.append(gui.close)
    return run


def _track(
    config: RunConfig, frames: Sequence[Frame], regions: Sequence[np.ndarray], clock: Clock
) -> TrackedFeatures:
    """One tracker per camera, started on ``regions`` in the cameras' ``frames`` (frames older
    than ``safety.stale_after`` on ``clock`` are lost features)."""
    tracked = TrackedFeatures(
        [f.intrinsics for f in frames],
        [make_tracker(config.tracker.name, redetect=config.tracker.redetect) for _ in frames],
        depth=config.depth,
        clock=clock,
        stale_after=config.safety.stale_after,
    )
    tracked.initialize(frames, regions)
    return tracked
