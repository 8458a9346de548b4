"""``uvs servo --config FILE``: the main job's pipeline with every choice in one TOML file."""

from __future__ import annotations

import argparse
from pathlib import Path

from uvs.cli.config import ROBOTS, RunConfig, load_config
from uvs.cli.demo import DemoOptions, add_display_arguments, run_demo


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("servo", help="run the servo pipeline from a TOML configuration")
    parser.add_argument("--config", type=Path, required=True, help="a TOML file (see examples/)")
    parser.add_argument("--out", type=Path, default=Path("runs"), help="where the run folder goes")
    add_display_arguments(parser, default=False)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    cfg = load_config(args.config)
    if cfg.world != "geometric" and cfg.tracker.name != "privileged":
        from uvs.tracking import make_tracker

        make_tracker(cfg.tracker.name)  # an unknown name fails here, before anything moves
    if cfg.world == "ros":
        return _over_ros(cfg, args.gui)
    opts = DemoOptions(
        seed=cfg.seed,
        out=args.out,
        config=cfg.servo,
        world=cfg.world,
        cameras=cfg.cameras.count,
        depth=cfg.cameras.depth,
        tracker=cfg.tracker.name,
        gui=args.gui,
        target=tuple(cfg.target) if cfg.target else None,
        scene=cfg.servo_scene(),
        delta=cfg.jacobian.delta,
    )
    return 0 if run_demo(opts)["success"] else 1


def _over_ros(cfg: RunConfig, gui: bool) -> int:
    """The UVS node on the configured topics (``uvs ros servo`` with these settings)."""
    from uvs.cli.ros import check_display, serve
    from uvs.ros.task import Task
    from uvs.ros.uvs_node import UvsSettings

    if gui:
        check_display()
    task = None if cfg.ros.region is None else Task(cfg.ros.region, cfg.target)
    settings = UvsSettings(
        robot=ROBOTS[cfg.arm.robot](),
        joints=tuple(j - 1 for j in cfg.arm.active_joints),
        wam_namespace=cfg.ros.wam_namespace,
        camera_namespace=cfg.ros.camera_namespace,
        tracker=cfg.tracker.name,
        depth=cfg.cameras.depth,
        task=None if gui else task,
        gui=gui,
        servo=cfg.servo,
        delta=cfg.jacobian.delta,
        stale_after=cfg.ros.stale_after,
        connect_timeout=cfg.ros.connect_timeout,
    )
    return serve(settings)
