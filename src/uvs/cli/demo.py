"""``uvs demo`` and ``uvs servo --config FILE``: one servo run, recorded to its folder.

``uvs demo`` is the run with the demo's configuration (the defaults of
:class:`~uvs.runs.config.RunConfig`: the MuJoCo WAM, joints 1, 2, 4, one RGB-D camera, ESM
tracking on the rendered frames); ``uvs servo`` reads the configuration from a TOML file. Flags
and ``--set`` override single fields. Headless, the run picks the face and target itself; with
a display (or ``--gui``) the user picks them.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from uvs.cli.options import (
    HelpFormatter,
    add_field,
    add_servo_fields,
    add_set,
    joints_flag,
    overrides,
)
from uvs.cli.progress import ProgressLine, status_line

DEMO_EPILOG = """examples:
  uvs demo                                  the simulated WAM reaches a random target (seed 0)
  uvs demo --world geometric --seed 3       the fast geometric simulator, two cameras
  uvs demo --robot wam4 --tracker lmes      the 4-DOF WAM, the seed's LMES tracker
  uvs demo --set servo.solver=dls --set jacobian.order=forward
"""


def register(sub: argparse._SubParsersAction) -> None:
    demo = sub.add_parser(
        "demo",
        help="reach a target with the simulated WAM (the main job)",
        description="The main job: the simulated WAM explores its Jacobian and servos a tracked "
        "cube face to a target; writes a run folder (video, plots, step log, summary).",
        epilog=DEMO_EPILOG,
        formatter_class=HelpFormatter,
    )
    add_run_arguments(demo)
    demo.set_defaults(func=run, config=None)


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    add_field(parser, "--seed", "seed", type=int)
    add_field(parser, "--world", "world")
    add_field(parser, "--scene", "scene")
    add_field(parser, "--robot", "arm.robot")
    joints_flag(parser)
    add_field(parser, "--cameras", "cameras.count", type=int)
    add_field(parser, "--depth", "cameras.depth", action=argparse.BooleanOptionalAction)
    add_field(parser, "--tracker", "tracker.name")
    add_field(parser, "--target", "target", type=float, nargs="+", metavar="Y")
    add_field(parser, "--out", "recording.out", type=Path)
    display = parser.add_mutually_exclusive_group()
    add_field(
        display,
        "--gui",
        "gui",
        action="store_const",
        const=True,
        default_text="on when a display is there (demo)",
    )
    add_field(display, "--headless", "gui", action="store_const", const=False, help="no window")
    add_servo_fields(parser)
    add_set(parser)


def config_from(args: argparse.Namespace):  # noqa: ANN201 (RunConfig)
    """The validated run configuration: the file (if any), the flags, then ``--set``."""
    from uvs.runs.config import load_config, read_toml

    given = overrides(args)
    if args.config is None and "gui" not in given:  # the demo: a window when there is a display
        world = given.get("world", "mujoco")
        given["gui"] = bool(os.environ.get("DISPLAY")) and world != "geometric"
    if args.config is not None and "gui" not in given and "gui" not in read_toml(args.config):
        given["gui"] = False
    return load_config(args.config, given)


def run(args: argparse.Namespace) -> int:
    config = config_from(args)
    if config.world == "ros":
        from uvs.cli.ros import serve

        return serve(config)
    return execute(config, "demo" if args.config is None else "servo")


def execute(config, name: str) -> int:  # noqa: ANN001 (RunConfig)
    """Build, run and record ``config``; print the outcome. 0 when the goal was reached."""
    import numpy as np

    from uvs.runs.build import build
    from uvs.runs.record import record, run_folder

    with build(config) as built:
        print(
            f"uvs {name}: {built.description}, seed {config.seed}, "
            f"goal {np.round(built.goal, 3).tolist()}"
        )
        jacobian = config.jacobian
        if not jacobian.model_based:
            sign = "+-" if jacobian.order == "central" else "+"
            print(
                f"exploring: each of {', '.join(built.arm.joint_names)} moved "
                f"{sign}{jacobian.delta} rad (most distal first)"
            )
        folder = run_folder(built, name)
        progress = ProgressLine(config.servo.max_steps)
        try:
            summary = record(built, folder, [progress])
        finally:
            progress.close()
    report(summary, folder)
    return 0 if summary["success"] else 1


def report(summary: dict, folder: Path) -> None:
    status = status_line(summary["success"], summary["outcome"], summary["reason"])
    error = summary["final_error_px"]
    print(
        f"{status} in {summary['steps']} steps"
        + ("" if error is None else f", final error {error:.2f} px")
        + f", {summary.get('sim_time_s', summary.get('time_s', 0.0)):.1f} s simulated"
    )
    print(f"run folder: {folder}")
