"""The one place that assembles a run: world and arm, cameras, tracker, features, goal, servo.

``build(config) -> Run``; ``Run.execute(observers) -> RunResult`` explores and servos through
:class:`~uvs.control.servo.Servo`, the same way for the demo, ``uvs servo --config``, the
experiments, the benches and the ROS node.

Long because every world is assembled here: geometric, MuJoCo, and the ROS 1 and ROS 2 nodes.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from uvs.clock import SENSING
from uvs.errors import ParameterError
from uvs.features.layout import FeatureLayout
from uvs.features.task import Task
from uvs.features.tracked import CameraFeed, TrackedFeatures
from uvs.protocols import Clock, FeatureSource, Frame
from uvs.runs.config import MARKER, PRIVILEGED, RunConfig
from uvs.runs.run import Run
from uvs.sim.geometric import GeometricWorld, SimWorld
from uvs.tracking import make_tracker


def goal_for(world: SimWorld, seed: int) -> np.ndarray:
    """The goal of episode ``seed``: the same for every method compared on that seed."""
    return world.sample_target(np.random.default_rng([seed, 0]))[1]


def build_world(config: RunConfig) -> SimWorld:
    """The simulated world of ``config`` (sensor noise seeded apart from the goal)."""
    cams = config.cameras
    common = {
        "cameras": config.camera_count,
        "depth": config.depth,
        "pixel_noise": cams.pixel_noise,
        "depth_noise": cams.depth_noise,
        "latency": cams.latency,
        "rng": np.random.default_rng([config.seed, 1]),
    }
    if config.world == "geometric":
        perfect_3d = config.cameras.model == "perfect-3d"
        return GeometricWorld.build(config.servo_scene(), **common, perfect_3d=perfect_3d)
    if config.world != "mujoco":
        raise ParameterError("world", config.world, "a simulated world (geometric or mujoco)")
    from uvs.sim.mujoco.world import MujocoWorld

    return MujocoWorld.build(
        config.servo_scene(),
        **common,
        # the scene's marker ball is only projected; a tracker needs the textured cube
        hand="ball" if config.tracker.name == MARKER else "box",
        realtime=config.realtime,
    )


def build(
    config: RunConfig,
    world: SimWorld | None = None,
    task: Task | None = None,
    ros_args: Sequence[str] = (),
) -> Run:
    """Assemble the run of ``config`` (on ``world`` if given; with ``task`` instead of the
    automatic or GUI pick; ``ros_args``: ROS 2's ``--ros-args``, remappings and params files).
    Nothing moves."""
    if config.tracker.name not in (PRIVILEGED, MARKER) and config.world != "geometric":
        make_tracker(config.tracker.name)  # an unknown name fails here, before anything moves
    if config.world == "ros":
        return _ros(config, task)
    if config.world == "ros2":
        return _ros2(config, task, ros_args)
    world = world or build_world(config)
    close = getattr(world, "close", lambda: None)
    try:
        if config.world == "geometric" or config.tracker.name == MARKER:
            return _geometric(config, world)
        return _mujoco(config, world, task)
    except BaseException:
        close()
        raise


def _goal(config: RunConfig, layout: FeatureLayout, default: np.ndarray) -> np.ndarray:
    return layout.check_target(config.target if config.target else default, "target")


def _geometric(config: RunConfig, world: SimWorld) -> Run:
    goal = _goal(config, world.layout, goal_for(world, config.seed))
    return Run(
        config,
        world.arm,
        world.sensor,
        world.layout,
        goal,
        world.clock,
        f"{config.world} WAM ({', '.join(world.arm.joint_names)}), {config.camera_count} "
        "camera(s) seeing the marker's projection",
        world=world,
        closers=[getattr(world, "close", lambda: None)],
    )


def auto_task(world: Any, seed: int) -> tuple[Task, np.ndarray]:
    """Pick as a user would on the MuJoCo world: the cube face each camera sees, and a reachable
    goal for the centre of camera 0's face (its point in the tool frame is returned too)."""
    from uvs.sim.mujoco.picking import facing_face, point_sensor
    from uvs.sim.mujoco.world import CAMERA_SETS

    picks = [facing_face(world, name) for name in CAMERA_SETS[len(world.sensor.cameras)]]
    tool_point = picks[0].tool_point
    truth = point_sensor(world, tool_point, depth=world.layout.has_depth)
    q_goal, _ = world.sample_target(np.random.default_rng([seed, 0]))
    return Task([p.corners for p in picks], truth.true_features(q_goal)), tool_point


def demo_world(seed: int = 0, robot: str = "wam7") -> tuple[Any, Task]:
    """The demo's MuJoCo world of episode ``seed`` (on ``robot``) and the pick a user would
    make in it."""
    world = build_world(RunConfig(seed=seed, arm={"robot": robot}))
    return world, auto_task(world, seed)[0]


def _mujoco(config: RunConfig, world: Any, task: Task | None) -> Run:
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
    goal = _goal(config, layout, task.goal)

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


def _node_settings(config: RunConfig, task: Task | None) -> dict:
    """What the ROS 1 and ROS 2 UVS nodes take alike: the arm's joints (0-based), the tracker,
    the task (given, from the world's region and the target, or None: the GUI's pick or the
    simulated system's)."""
    if task is None and config.region is not None:
        task = Task([config.region], config.target)
    return {
        "robot_name": config.arm.robot,
        "joints": tuple(j - 1 for j in config.active_joints),
        "tracker": config.tracker.name,
        "redetect": config.tracker.redetect,
        "depth": config.depth,
        "gui": config.gui,
        "task": task,
        "stale_after": config.safety.stale_after,
    }


def _session_run(config: RunConfig, session: Any, where: str, **extra: Any) -> Run:
    """The run of a connected UVS node's ``session`` (ROS 1 or 2)."""
    return Run(
        config,
        session.arm,
        session.features,
        session.features.layout,
        session.goal,
        session.arm.clock,
        f"{config.arm.robot} joints {config.active_joints} {where}, tracker {config.tracker.name}",
        tracked=session.features.tracked,
        closers=[session.close],
        **extra,
    )


def _ros(config: RunConfig, task: Task | None) -> Run:
    from uvs.ros.uvs_node import UvsSettings, connect

    settings = UvsSettings(
        **_node_settings(config, task),
        wam_namespace=config.ros.wam_namespace,
        camera_namespace=config.ros.camera_namespace,
        connect_timeout=config.ros.connect_timeout,
    )
    session = connect(settings)
    where = f"on {config.ros.wam_namespace}, camera {config.ros.camera_namespace}"
    view = session.view
    run = _session_run(
        config, session, where, target=session.target, observers=[] if view is None else [view]
    )
    if view is not None:
        view.gui.stop = run.stop
    return run


def ros2_settings(  # noqa: ANN201 (Ros2Settings)
    config: RunConfig, task: Task | None = None, ros_args: Sequence[str] = ()
):
    """The ROS 2 UVS node's settings of ``config``: the lab's names (the preset's where not
    given) and the one controller the run drives."""
    from uvs.ros2.node import Ros2Settings

    ros2 = config.ros2
    names = {
        "joints": ros2.joints,
        "tf_prefix": ros2.tf_prefix,
        "velocity": ros2.velocity_controller,
        "trajectory": ros2.trajectory_controller,
        "position": ros2.position_controller,
        "joint_states": ros2.joint_states,
    }
    return Ros2Settings(
        **_node_settings(config, task),
        preset=ros2.preset,
        overrides=names,
        interface=ros2.controller,
        reach=ros2.reach,
        camera_namespace=ros2.camera_namespace,
        connect_timeout=ros2.connect_timeout,
        ros_args=tuple(ros_args),
        config=config,
    )


def _ros2(config: RunConfig, task: Task | None, ros_args: Sequence[str]) -> Run:
    from uvs.ros2.node import connect

    ros2 = config.ros2
    session = connect(ros2_settings(config, task, ros_args), ros2.domain, ros2.use_sim_time)
    view = session.view
    return _session_run(
        config,
        session,
        f"over ROS 2 ({ros2.controller} controller), camera {ros2.camera_namespace}",
        target=session.target,
        observers=[session.status] + ([] if view is None else [view]),
        stop=session.stop,  # the GUI's keys, the status node's services
    )
