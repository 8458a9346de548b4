"""``uvs ros servo``: the UVS node on wam_node's and realsense2_camera's topics, its run
recorded to a run folder as the demo's and its overlay published as an image topic."""

from __future__ import annotations

import argparse
import logging
import sys

from uvs.cli.options import HelpFormatter, OutputPath
from uvs.cli.ros_options import ADDRESS_HELP, address, check_display, interrupt_on_signals

log = logging.getLogger(__name__)


def register_servo(nodes: argparse._SubParsersAction) -> None:
    from uvs.cli.options import add_field, add_servo_fields, add_set, gui_flag, joints_flag

    servo = nodes.add_parser(
        "servo",
        help="the UVS node: track on the camera topics, explore, servo the WAM",
        description="With --gui the user picks the region and target in a window on the camera "
        "topics, which then shows the run. Otherwise, without --real, they default to the pick "
        "the simulated system latches on /uvs_sim/task; with --real (a real wam_node and "
        "realsense2_camera, nothing privileged) give --region and --target.",
        epilog="examples:\n  uvs ros servo                      (after uvs ros sim-wam)\n"
        "  uvs ros servo --real --joints 1 2 4 --region 306 170 337 140 367 172 336 202 "
        "--target 293 37 1.51\n  uvs ros servo --gui --tracker lmes",
        formatter_class=HelpFormatter,
    )
    add_field(servo, "--real", "ros.real", action="store_const", const=True)
    gui_flag(servo)
    add_field(servo, "--robot", "arm.robot")
    joints_flag(servo)
    add_field(servo, "--namespace", "ros.wam_namespace")
    add_field(servo, "--camera-namespace", "ros.camera_namespace")
    add_field(servo, "--tracker", "tracker.name")
    add_field(servo, "--depth", "cameras.depth", action=argparse.BooleanOptionalAction)
    add_field(servo, "--region", "ros.region", type=float, nargs="+", metavar="PX")
    add_field(servo, "--target", "target", type=float, nargs="+", metavar="Y")
    add_field(servo, "--stale-after", "safety.stale_after", type=float)
    add_field(servo, "--connect-timeout", "ros.connect_timeout", type=float)
    add_field(servo, "--out", "recording.out", type=OutputPath(folder=True))
    add_servo_fields(servo)
    add_set(servo)
    servo.add_argument("--address", type=address, default=None, help=ADDRESS_HELP)
    servo.add_argument(
        "--rosparam",
        metavar="NAMESPACE",
        default=None,
        help="read the run configuration from this parameter namespace (laid out as the TOML "
        "file: ros/uvs_ros/config/uvs.yaml, loaded by its launch file); flags override it",
    )
    servo.set_defaults(func=run_servo)


def run_servo(args: argparse.Namespace) -> int:
    from uvs.cli.options import overrides
    from uvs.ros.env import use_address
    from uvs.runs.config import load_config, merge

    use_address(args.address)
    given = {**overrides(args), "world": "ros"}
    if args.rosparam is not None:
        from uvs.ros.params import read_parameters

        given = merge(read_parameters(args.rosparam), given)
    return serve(load_config(None, given))


def serve(config, overlay=None, name: str = "uvs ros servo", ros_args=()) -> int:  # noqa: ANN001
    """Run the UVS node of ``config`` (validated; world ``ros`` or ``ros2``), recorded to its run
    folder as the demo's (under ``recording.out``), its overlay on ``/uvs/overlay/image_raw``;
    0 when it reached the goal, 130 when a signal ended it (recorded as stopped; a signal while
    connecting ends the command at once). ``overlay(run)`` makes the overlay's publisher
    (default: ROS 1's, :func:`uvs.ros.overlay_topic.ros1_overlay`; a ROS 2 node passes its own);
    ``name`` opens every line printed and names the run folder's kind; ``ros_args``: a ROS 2
    node's ``--ros-args`` (:func:`uvs.runs.build.build`)."""
    from uvs.cli.interrupt import EXIT_STATUS, interrupted_line, stopping_on_signals
    from uvs.cli.options import check_output
    from uvs.cli.progress import Progress, report
    from uvs.ros.uvs_node import STOPS
    from uvs.runs.build import build
    from uvs.runs.record import record, record_failure, run_folder

    if config.gui:
        check_display()
    check_output("recording.out", config.recording.out, folder=True)
    interrupt_on_signals()
    if config.world == "ros2":
        where = f"camera {config.ros2.camera_namespace}"
    else:
        where = f"on {config.ros.wam_namespace}, camera {config.ros.camera_namespace}"
    print(
        f"{name}: {config.arm.robot} joints {config.active_joints} {where}, tracker "
        f"{config.tracker.name}",
        flush=True,
    )
    progress = Progress(config.servo.max_steps)
    try:
        with build(config, ros_args=ros_args) as run:
            folder = run_folder(run, name.removeprefix("uvs ").replace(" ", "-"))
            frames = (overlay or _ros1_overlay)(run)
            run.tracked.subscribe(frames)
            run.closers.append(frames.close)
            with stopping_on_signals(run.stop) as interrupt:
                try:
                    summary = record(run, folder, [progress, frames])
                except Exception as exc:  # the run started: a failure is its outcome
                    log.debug("the run failed", exc_info=True)
                    summary = record_failure(folder, config, f"{type(exc).__name__}: {exc}")
                finally:
                    progress.close()
    except STOPS as exc:
        print(f"{name}: stopped: {exc}", flush=True)
        return 1
    report(summary, folder, f"{name}: ")
    if interrupt.signal is not None:
        print(interrupted_line(name, interrupt, folder), file=sys.stderr)
        return EXIT_STATUS
    return 0 if summary["success"] else 1


def _ros1_overlay(run):  # noqa: ANN001, ANN202 (a Run; OverlayFrames)
    from uvs.ros.overlay_topic import ros1_overlay

    return ros1_overlay(run.layout, run.goal)
