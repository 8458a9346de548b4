"""``uvs demo``: the main job, in simulation.

Default: the MuJoCo WAM (3-DOF task: joints 1, 2, 4) seen by one RealSense-like RGB-D camera;
the rendered frames go through a registration tracker (ESM + NCC + homography) to image and depth
features; the Jacobian comes from exploratory motions; Bezier waypoints, Broyden-updated velocity
steps and convergence steps bring the tracked cube face to a reachable target. Headless it picks
the face and the target itself; with a display (or ``--gui``) the user picks them.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from uvs.control.jacobian import explore_jacobian
from uvs.control.records import StepRecord
from uvs.control.servo import Servo, ServoConfig, ServoResult, StopRequested
from uvs.errors import ParameterError, validated
from uvs.experiments.episode import EpisodeSpec, goal_for
from uvs.interface.recorder import RunRecorder
from uvs.interface.trace import JointTrace
from uvs.protocols import FeatureLost
from uvs.sim.scenes import ServoScene

WORLDS = ("mujoco", "geometric")
VIDEO, GIF = "run.mp4", "run.gif"


class ProgressLine:
    """One line per sub-reach above a progress bar (an observer)."""

    def __init__(self, total: int):
        self.bar = tqdm(total=total, unit="step", desc="servo", leave=False)

    def on_step(self, record: StepRecord) -> None:
        self.bar.update(1)
        self.bar.write(
            f"step {record.step:3d}  {record.phase:<11} waypoint {record.waypoint_index:2d}  "
            f"error {record.image_error:7.2f} px"
            + ("" if record.depth_error is None else f"  depth {record.depth_error * 1e3:6.1f} mm")
            + f"  |dq| {np.linalg.norm(record.dq):.3f} rad  cond {record.condition:8.1f}"
        )

    def close(self) -> None:
        self.bar.close()


@dataclass(frozen=True)
class DemoOptions:
    """The demo's choices, validated before anything moves."""

    seed: int
    out: Path
    config: ServoConfig
    world: str = "mujoco"
    cameras: int = 1
    depth: bool = True
    tracker: str = "esm"
    gui: bool = False
    target: tuple[float, ...] | None = None
    scene: str | ServoScene = "3dof-near"
    delta: float = 0.15


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("demo", help="reach a target with the simulated WAM (the main job)")
    parser.add_argument("--seed", type=int, default=0, help="same seed, same run")
    parser.add_argument("--out", type=Path, default=Path("runs"), help="where the run folder goes")
    parser.add_argument(
        "--world",
        choices=WORLDS,
        default="mujoco",
        help="mujoco: rendered frames and a tracker; geometric: projected points",
    )
    parser.add_argument(
        "--cameras",
        type=int,
        choices=(1, 2),
        default=None,
        help="1 (default on mujoco) or 2 side by side (default on geometric)",
    )
    parser.add_argument(
        "--depth",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="depth features (u, v, z); default on with one camera",
    )
    parser.add_argument(
        "--tracker",
        default="esm",
        help="a uvs tracker name (esm, lmes, ic, pffc, lk, ...) or 'privileged'",
    )
    add_display_arguments(parser, default=None)
    parser.add_argument(
        "--target",
        type=float,
        nargs="+",
        metavar="Y",
        help="goal features (u v [z] per camera); default: a random reachable one",
    )
    add_servo_arguments(parser)
    parser.set_defaults(func=run)


def add_display_arguments(parser: argparse.ArgumentParser, default: bool | None) -> None:
    """``--gui`` / ``--headless`` (default None: a GUI when a display is there)."""
    display = parser.add_mutually_exclusive_group()
    display.add_argument(
        "--gui",
        dest="gui",
        action="store_true",
        default=default,
        help="pick the tracked region and target in a window (mujoco and ros worlds)",
    )
    display.add_argument("--headless", dest="gui", action="store_false")


def add_servo_arguments(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("servo")
    g.add_argument("--mode", default="velocity", help="position or velocity")
    g.add_argument("--solver", default="svd", help="pinv, qr, svd or dls")
    g.add_argument("--trajectory", default="bezier", help="line or bezier")
    g.add_argument("--waypoints", type=int, default=15)
    g.add_argument("--alpha", type=float, default=0.5, help="Broyden update scale, (0, 1]")
    g.add_argument("--step-duration", type=float, default=0.3, help="T of a velocity step (s)")
    g.add_argument("--max-joint-speed", type=float, default=0.5, help="velocity norm (rad/s)")
    g.add_argument("--max-steps", type=int, default=100)


def servo_config(args: argparse.Namespace) -> ServoConfig:
    """The validated servo configuration from the command line (every bad field at once)."""
    return validated(
        ServoConfig,
        mode=args.mode,
        solver=args.solver,
        trajectory=args.trajectory,
        waypoints=args.waypoints,
        alpha=args.alpha,
        step_duration=args.step_duration,
        max_joint_speed=args.max_joint_speed,
        max_steps=args.max_steps,
    )


def options_from(args: argparse.Namespace) -> DemoOptions:
    cameras = args.cameras or (1 if args.world == "mujoco" else 2)
    depth = args.depth if args.depth is not None else cameras == 1
    gui = args.gui if args.gui is not None else bool(os.environ.get("DISPLAY"))
    if gui and args.world != "mujoco":
        raise ParameterError("gui", gui, "the mujoco world (the geometric one has no images)")
    if args.world == "mujoco" and args.tracker != "privileged":
        from uvs.tracking import make_tracker

        make_tracker(args.tracker)  # an unknown name fails here, before anything moves
    target = tuple(args.target) if args.target else None
    return DemoOptions(
        args.seed,
        args.out,
        servo_config(args),
        args.world,
        cameras,
        depth,
        args.tracker,
        gui,
        target,
    )


def run(args: argparse.Namespace) -> int:
    summary = run_demo(options_from(args))
    return 0 if summary["success"] else 1


def run_demo(opts: DemoOptions) -> dict:
    """Run the demo and write its run folder; returns the summary."""
    if opts.world == "geometric":
        return _geometric(opts)
    return _mujoco(opts)


def _run_dir(opts: DemoOptions) -> Path:
    return opts.out / f"demo-seed{opts.seed}-{time.strftime('%Y%m%d-%H%M%S')}"


def _explore_and_servo(arm, source, layout, opts, observers, goal):  # noqa: ANN001, ANN202
    """Exploratory Jacobian, then the servo; a lost feature during exploration ends the run."""
    print(
        f"exploring: each of {', '.join(arm.joint_names)} moved +-{opts.delta} rad "
        "(most distal first)"
    )
    try:
        J0 = explore_jacobian(arm, source, opts.delta)
    except (FeatureLost, StopRequested) as exc:
        arm.stop()
        return (
            None,
            f"{'stopped' if isinstance(exc, StopRequested) else 'features lost'} "
            f"while exploring: {exc}",
        )
    print(f"initial Jacobian:\n{np.array2string(J0, precision=2, suppress_small=True)}")
    return Servo(arm, source, layout, opts.config, observers).run(goal, J0), None


def _plan(result: ServoResult | None, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints and start of the run (just the goal when it never started)."""
    return (goal[None], goal) if result is None else (result.waypoints, result.start)


def _summary(
    opts: DemoOptions,
    result: ServoResult | None,
    failure: str | None,
    arm,
    layout,  # noqa: ANN001
    goal: np.ndarray,
    clock,
) -> dict:  # noqa: ANN001
    reached = result is not None and result.success and arm.violations == 0
    return {
        "success": bool(reached),
        "reason": failure or result.reason,
        "steps": 0 if result is None else result.steps,
        "final_error_px": None if result is None else result.final_image_error,
        "final_depth_error_m": None if result is None else result.final_depth_error,
        "limit_violations": arm.violations,
        "sim_time_s": clock.now(),
        "seed": opts.seed,
        "world": opts.world,
        "scene": opts.scene if isinstance(opts.scene, str) else opts.scene.name,
        "cameras": opts.cameras,
        "depth": opts.depth,
        "tracker": opts.tracker if opts.world == "mujoco" else "projected points",
        "goal": goal.tolist(),
        "final_jacobian": None if result is None else result.jacobian.tolist(),
        "config": opts.config.model_dump(),
    }


def _report(summary: dict, run_dir: Path) -> dict:
    status = "reached" if summary["success"] else f"FAILED ({summary['reason']})"
    error = summary["final_error_px"]
    print(
        f"{status} in {summary['steps']} steps"
        + ("" if error is None else f", final error {error:.2f} px")
        + f", {summary['sim_time_s']:.1f} s simulated"
    )
    print(f"run folder: {run_dir}")
    return json.loads((run_dir / "summary.json").read_text())


def _record(
    opts: DemoOptions,
    world,
    source,
    layout,
    goal: np.ndarray,  # noqa: ANN001
    observers=(),
    video=None,
    truth=None,
    target=None,
) -> dict:  # noqa: ANN001
    """Explore, servo to ``goal`` (or follow the ``target`` source) and write the run folder
    (log, plots, video); returns the summary."""
    run_dir = _run_dir(opts)
    run_dir.mkdir(parents=True, exist_ok=True)
    trace = JointTrace(world.arm)
    world.clock.subscribe(trace)
    if video is not None:
        video.path = run_dir / VIDEO
        world.clock.subscribe(video)
    progress = ProgressLine(opts.config.max_steps)
    with RunRecorder(run_dir, layout) as recorder:
        result, failure = _explore_and_servo(
            world.arm,
            source,
            layout,
            opts,
            [recorder, progress, *observers],
            goal if target is None else target,
        )
        progress.close()
        goal = goal if result is None else result.goal
        summary = _summary(opts, result, failure, world.arm, layout, goal, world.clock)
        if truth is not None:  # the automatic pick knows where the tracked point truly is
            summary["true_final_error_px"], summary["true_final_depth_error_m"] = truth()
        extra = []
        if video is not None:
            video.close(run_dir / GIF)
            extra = [VIDEO, GIF] if video.frames_written else []
        recorder.finish(summary, *_plan(result, goal), goal, trace, extra)
    return _report(summary, run_dir)


def _geometric(opts: DemoOptions) -> dict:
    spec = EpisodeSpec(
        scene=opts.scene,
        cameras=opts.cameras,
        depth=opts.depth,
        servo=opts.config,
        delta=opts.delta,
    )
    world = spec.world(opts.seed)
    goal = (
        world.layout.check_target(opts.target, "target")
        if opts.target
        else goal_for(world, opts.seed)
    )
    print(
        f"uvs demo: geometric WAM ({', '.join(world.arm.joint_names)}), {opts.cameras} "
        f"camera(s), seed {opts.seed}, goal {np.round(goal, 1).tolist()}"
    )
    return _record(opts, world, world.sensor, world.layout, goal)


def _mujoco(opts: DemoOptions) -> dict:
    from uvs.experiments.vision import VisionSpec, build_vision_run, vision_world
    from uvs.interface.video import VideoRecorder

    spec = VisionSpec(
        scene=opts.scene,
        cameras=opts.cameras,
        depth=opts.depth,
        tracker=opts.tracker,
        servo=opts.config,
    )
    world = vision_world(spec, opts.seed)
    gui, selection = _gui_selection(world, spec) if opts.gui else (None, None)
    run = build_vision_run(spec, opts.seed, world, selection)
    if opts.target:
        run.goal = run.source.layout.check_target(opts.target, "target")
    layout = run.source.layout
    print(
        f"uvs demo: MuJoCo WAM ({', '.join(world.arm.joint_names)}), {opts.cameras} "
        f"RGB{'-D' if opts.depth else ''} camera(s), tracker {opts.tracker}, seed {opts.seed},"
        f" goal {np.round(run.goal, 3).tolist()}"
    )
    observers: list = [] if gui is None else [gui]
    video = None
    if opts.tracker != "privileged":
        video = VideoRecorder(Path(VIDEO), run.source, layout, gui=gui)
        observers.append(video)
    truth = run.true_errors if selection is None and not opts.target else None
    try:
        return _record(
            opts, world, run.source, layout, run.goal, observers, video, truth, run.target
        )
    finally:
        world.close()


def _gui_selection(world, spec):  # noqa: ANN001, ANN202
    """Ask the user, in a window per camera, what to track and where to go; the first camera's
    window then shows the run."""
    from uvs.experiments.vision import Selection
    from uvs.interface.selection import pick_selection
    from uvs.sim.mujoco.world import CAMERA_SETS

    cameras = {name: world.camera(name) for name in CAMERA_SETS[spec.cameras]}
    gui, regions, goal, target_regions = pick_selection(cameras, spec.depth, "uvs demo")
    return gui, Selection(regions, goal, target_regions)
