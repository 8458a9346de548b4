"""``uvs demo`` and ``uvs servo --config FILE``: one servo run, recorded to its folder.

``uvs demo`` is the run with the demo's configuration (the defaults of
:class:`~uvs.runs.config.RunConfig`: the MuJoCo WAM, joints 1, 2, 4, one RGB-D camera, ESM
tracking on the rendered frames); ``uvs servo`` reads the configuration from a TOML file. Flags
and ``--set`` override single fields. Headless, the run picks the face and target itself; with
a display (or ``--gui``) the user picks them.
"""

from __future__ import annotations

import argparse
import logging
import sys

from uvs.cli.options import (
    SEED,
    HelpFormatter,
    OutputPath,
    add_field,
    add_servo_fields,
    add_set,
    check_output,
    joints_flag,
    overrides,
)
from uvs.cli.progress import Progress, report
from uvs.errors import ParameterError

log = logging.getLogger(__name__)

DEMO_EPILOG = """examples:
  uvs demo                                  the simulated WAM reaches a random target (seed 0)
  uvs demo --world geometric --seed 3       the fast geometric simulator, two cameras
  uvs demo --robot wam4 --tracker lmes      the 4-DOF WAM, the seed's LMES tracker
  uvs demo --robot ur5e                     the UR5e (or panda, gen3) in the same scene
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
    add_field(parser, "--seed", "seed", type=SEED)
    add_field(parser, "--world", "world")
    add_field(parser, "--scene", "scene")
    add_field(parser, "--robot", "arm.robot")
    joints_flag(parser)
    add_field(parser, "--cameras", "cameras.count", type=int)
    add_field(parser, "--depth", "cameras.depth", action=argparse.BooleanOptionalAction)
    add_field(parser, "--tracker", "tracker.name")
    add_field(parser, "--target", "target", type=float, nargs="+", metavar="Y")
    add_field(parser, "--out", "recording.out", type=OutputPath(folder=True))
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
    from uvs.interface.display import display_problem
    from uvs.runs.config import load_config, read_toml

    given = overrides(args)
    if args.config is None and "gui" not in given:  # the demo: a window when there is a display
        world = given.get("world", "mujoco")
        given["gui"] = world != "geometric" and display_problem() is None
    if args.config is not None and "gui" not in given and "gui" not in read_toml(args.config):
        given["gui"] = False
    return load_config(args.config, given)


def run(args: argparse.Namespace) -> int:
    from uvs.interface.display import display_problem

    config = config_from(args)
    if config.gui and (problem := display_problem()) is not None:
        raise ParameterError("gui", True, f"a display for the window: {problem}")
    if config.world == "ros":
        from uvs.cli.ros_servo import serve

        return serve(config)
    check_output("recording.out", config.recording.out, folder=True)
    return execute(config, "demo" if args.config is None else "servo")


def execute(config, name: str) -> int:  # noqa: ANN001 (RunConfig)
    """Build, run and record ``config``; print the outcome. 0 when the goal was reached, 130
    when a signal ended it (the run recorded as stopped)."""
    import numpy as np

    from uvs.cli.interrupt import EXIT_STATUS, interrupted_line, stopping_on_signals
    from uvs.runs.build import build
    from uvs.runs.record import record, record_failure, run_folder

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
                f"{sign}{jacobian.delta} rad (most distal first)",
                flush=True,
            )
        folder = run_folder(built, name)
        progress = Progress(config.servo.max_steps)
        with stopping_on_signals(built.stop) as interrupt:
            try:
                summary = record(built, folder, [progress])
            except Exception as exc:  # the run started: a failure is its outcome, not bad input
                log.debug("the run failed", exc_info=True)
                summary = record_failure(folder, config, f"{type(exc).__name__}: {exc}")
            finally:
                progress.close()
    report(summary, folder)
    if interrupt.signal is not None:
        print(interrupted_line(f"uvs {name}", interrupt, folder), file=sys.stderr)
        return EXIT_STATUS
    return 0 if summary["success"] else 1
