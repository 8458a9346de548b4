"""``uvs servo --config FILE``: the main job's run with every choice in one TOML file."""

from __future__ import annotations

import argparse
from pathlib import Path

from uvs.cli.demo import add_run_arguments, run
from uvs.cli.options import HelpFormatter

EPILOG = """examples:
  uvs servo --config examples/wam_3dof.toml
  uvs servo --config examples/wam_2dof.toml --seed 4 --set servo.mode=velocity
  uvs servo --config examples/wam_3dof_ros.toml        (world = "ros": the UVS node)
"""


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "servo",
        help="run the servo pipeline from a TOML configuration",
        description="The pipeline with every choice in one TOML file (see examples/); flags and "
        "--set override single fields.",
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--config", type=Path, required=True, help="a TOML run configuration")
    add_run_arguments(parser)
    parser.set_defaults(func=run)
