"""``uvs servo --config FILE``: the main job's run with every choice in one TOML file."""

from __future__ import annotations

import argparse
from pathlib import Path

from uvs.cli.demo import add_run_arguments, run
from uvs.cli.options import HelpFormatter
from uvs.runs import examples

EPILOG = """examples:
  uvs servo --config wam_3dof
  uvs servo --config wam_2dof --seed 4 --set servo.mode=velocity
  uvs servo --config wam_3dof_ros        (world = "ros": the UVS node)
  uvs servo --config my_run.toml         (a file: start from uvs config show --config wam_3dof)
"""


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "servo",
        help="run the servo pipeline from a TOML configuration",
        description="The pipeline with every choice in one TOML file, or an example shipped with "
        "uvs by name; flags and --set override single fields.",
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "--config",
        type=Path,
        required=True,
        help="a TOML run configuration, or an example's name: "
        + ", ".join(examples.names(grids=False)),
    )
    add_run_arguments(parser)
    parser.set_defaults(func=run)
