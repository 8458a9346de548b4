"""``uvs servo --config FILE``: the main job's pipeline with every choice in one TOML file."""

from __future__ import annotations

import argparse
from pathlib import Path

from uvs.cli.config import load_config
from uvs.cli.demo import DemoOptions, add_display_arguments, run_demo


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("servo", help="run the servo pipeline from a TOML configuration")
    parser.add_argument("--config", type=Path, required=True, help="a TOML file (see examples/)")
    parser.add_argument("--out", type=Path, default=Path("runs"), help="where the run folder goes")
    add_display_arguments(parser, default=False)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    cfg = load_config(args.config)
    if cfg.world == "mujoco" and cfg.tracker.name != "privileged":
        from uvs.tracking import make_tracker

        make_tracker(cfg.tracker.name)  # an unknown name fails here, before anything moves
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
