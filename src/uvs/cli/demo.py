"""``uvs demo``: the main job: reach a target with the 3-DOF WAM and two cameras, in simulation."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from uvs.control.jacobian import explore_jacobian
from uvs.control.records import StepRecord
from uvs.control.servo import Servo, ServoConfig
from uvs.errors import validated
from uvs.experiments.episode import EpisodeSpec, goal_for
from uvs.interface.recorder import RunRecorder


class ProgressLine:
    """Prints one line per sub-reach (an observer)."""

    def on_step(self, record: StepRecord) -> None:
        print(
            f"step {record.step:3d}  {record.phase:<11} waypoint {record.waypoint_index:2d}  "
            f"error {record.image_error:7.2f} px  |dq| {np.linalg.norm(record.dq):.3f} rad  "
            f"cond {record.condition:8.1f}"
        )


def run_demo(
    seed: int,
    out: Path,
    config: ServoConfig,
    *,
    cameras: int = 2,
    depth: bool = False,
    target: list[float] | None = None,
    world_name: str = "geometric",
) -> dict:
    """Run the demo on ``world_name`` and write its run folder; returns the summary."""
    spec = EpisodeSpec(
        scene="3dof", cameras=cameras, depth=depth, servo=config, world_name=world_name
    )
    world = spec.world(seed)
    goal = world.layout.check_target(target, "target") if target else goal_for(world, seed)
    run_dir = out / f"demo-seed{seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    print(
        f"uvs demo: 3-DOF WAM (J1, J2, J4), {cameras} camera(s), seed {seed}, goal "
        f"{np.round(goal, 1).tolist()}"
    )
    with RunRecorder(run_dir, world.layout) as recorder:
        J0 = explore_jacobian(world.arm, world.sensor, spec.delta)
        print(
            f"initial Jacobian from {2 * world.arm.subset.dof} exploratory motions "
            f"(delta {spec.delta} rad):\n{np.array2string(J0, precision=1)}"
        )
        servo = Servo(world.arm, world.sensor, world.layout, config, [recorder, ProgressLine()])
        result = servo.run(goal, J0)
        summary = {
            "success": bool(result.success and world.arm.violations == 0),
            "reason": result.reason,
            "steps": result.steps,
            "final_error_px": result.final_image_error,
            "final_depth_error_m": result.final_depth_error,
            "limit_violations": world.arm.violations,
            "sim_time_s": world.clock.now(),
            "seed": seed,
            "world": world_name,
            "scene": "3dof",
            "cameras": cameras,
            "depth": depth,
            "goal": goal.tolist(),
            "initial_jacobian": J0.tolist(),
            "final_jacobian": result.jacobian.tolist(),
            "config": config.model_dump(),
        }
        recorder.finish(summary, result.waypoints, result.start, goal)
    status = "reached" if summary["success"] else f"FAILED ({result.reason})"
    print(
        f"{status} in {result.steps} steps, final error {result.final_image_error:.2f} px, "
        f"{world.clock.now():.1f} s simulated"
    )
    print(f"run folder: {run_dir}")
    return json.loads((run_dir / "summary.json").read_text())


WORLDS = ("geometric", "mujoco")  # ros comes with its issue


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("demo", help="reach a target with the simulated 3-DOF WAM")
    parser.add_argument("--seed", type=int, default=0, help="same seed, same run")
    parser.add_argument("--out", type=Path, default=Path("runs"), help="where the run folder goes")
    parser.add_argument("--world", choices=WORLDS, default="geometric")
    parser.add_argument("--cameras", type=int, choices=(1, 2), default=2)
    parser.add_argument("--depth", action="store_true", help="add depth features (u, v, z)")
    parser.add_argument(
        "--target",
        type=float,
        nargs="+",
        metavar="Y",
        help="goal features (u v [z] per camera); default: a random reachable one",
    )
    add_servo_arguments(parser)
    parser.set_defaults(func=run)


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


def run(args: argparse.Namespace) -> int:
    summary = run_demo(
        args.seed,
        args.out,
        servo_config(args),
        cameras=args.cameras,
        depth=args.depth,
        target=args.target,
        world_name=args.world,
    )
    return 0 if summary["success"] else 1
