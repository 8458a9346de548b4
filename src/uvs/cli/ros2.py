"""``uvs ros2 ...``: ROS 2 nodes (a simulated ros2_control arm with its RealSense; the UVS node).

``sim`` and ``servo`` join the user's graph: their RMW, DDS profile and ``ROS_DOMAIN_ID`` when
they set them, else loopback only (a Fast DDS profile without multicast); ``--domain`` over the
environment's. ``uvs ros2 up`` starts a graph of its own: loopback, a private domain. Arguments
after ``--ros-args`` (remappings, ``--params-file``, ``-p``) go to rclpy; the servo reads its
run configuration from the parameters they give ``uvs_servo`` (flags override them).

Long because it is three commands (the sim, the servo, both in a graph of their own) with their
flags, and the process ``up`` starts and stops.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from uvs.cli.options import SEED, HelpFormatter, Number, OutputPath
from uvs.cli.ros_options import add_sim_fields, interrupt_on_signals, sim_config
from uvs.errors import validated
from uvs.robots import ROBOTS
from uvs.ros2.controllers import PRESETS
from uvs.runs.sim_side import Ros2SimConfig, arguments
from uvs.runs.worlds.ros2 import CONTROLLERS

DURATION = Number(float, 0, 7 * 24 * 3600.0, low_open=True)  # s, at most a week
DOMAIN = Number(int, 0, 101)
STOP_TIMEOUT = 5.0  # s for the simulated system to stop before it is killed
HELP = "ROS 2 nodes: a simulated ros2_control arm + RealSense, the UVS node"


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "ros2",
        help=HELP,
        epilog="examples:\n  uvs ros2 up\n  uvs ros2 sim --domain 7 & uvs ros2 servo --domain 7",
        formatter_class=HelpFormatter,
    )
    nodes = parser.add_subparsers(dest="node", required=True)
    sim = nodes.add_parser(
        "sim",
        help="the MuJoCo WAM behind ros2_control's topics, its camera on realsense2_camera's",
        epilog="examples:\n  uvs ros2 sim\n  uvs ros2 sim --domain 7 --duration 60",
        formatter_class=HelpFormatter,
    )
    add_sim_fields(sim, Ros2SimConfig, preset={"choices": sorted(PRESETS)})
    sim.add_argument("--domain", type=DOMAIN, default=None, help="ROS_DOMAIN_ID")
    sim.add_argument("--duration", type=DURATION, default=None, help="stop after SECONDS")
    _ros_args(sim)
    sim.set_defaults(func=run_sim)
    servo = nodes.add_parser(
        "servo",
        help="the UVS node: track on the camera topics, explore, servo the arm",
        description="With --gui the user picks the region and target in a window on the camera, "
        "which then shows the run. Otherwise, without --region/--target, the task is the pick "
        "the simulated system latches on /uvs_sim/task. The run is recorded to a run folder "
        "under --out as the demo's; the annotated overlay goes out on /uvs/overlay/image_raw, "
        "the run's status on /uvs_servo/status; /uvs_servo/stop (std_srvs/Trigger) and "
        "/uvs_servo/pause (std_srvs/SetBool) stop and pause it. --ros-args comes last.",
        epilog="examples:\n  uvs ros2 servo --domain 7\n"
        "  uvs ros2 servo --joints 1 2 4 --out runs\n"
        "  uvs ros2 servo --robot ur5e --gui --ros-args --params-file params.yaml\n"
        "  uvs ros2 servo --robot ur5e --set ros2.tf_prefix=left_ --ros-args "
        "-r joint_states:=/left/joint_states",
        formatter_class=HelpFormatter,
    )
    _servo_flags(servo)
    servo.set_defaults(func=run_servo)
    up = nodes.add_parser(
        "up",
        help="the simulated system and the UVS node on loopback, in a private ROS domain",
        epilog="examples:\n  uvs ros2 up\n  uvs ros2 up --robot wam4 --joints 2 4",
        formatter_class=HelpFormatter,
    )
    _servo_flags(up)
    up.add_argument(
        "--logs", type=OutputPath(), default=None, help="the sim's log file (none: a temp folder)"
    )
    add_sim_fields(up, Ros2SimConfig, only=("real_time",))  # the sim's
    # the graph up starts is on the simulation's time, as Gazebo's launch files set it; a lone
    # sim and servo are on wall time unless both are given --sim-time (a real arm has no /clock)
    up.set_defaults(func=run_up, simulated=True)


def _ros_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--ros-args",
        nargs=argparse.REMAINDER,
        default=[],
        metavar="ARG",
        help="the rest of the command line goes to rclpy, as a ROS 2 node's (-r from:=to, "
        "--params-file FILE, -p name:=value)",
    )


def _servo_flags(parser: argparse.ArgumentParser) -> None:
    """The run's fields (bound to ``RunConfig``, as ``uvs ros servo``'s: set only when given, so
    a params file's values hold otherwise), and ``--ros-args``."""
    from uvs.cli.options import add_field, add_servo_fields, add_set, gui_flag, joints_flag

    add_field(parser, "--robot", "arm.robot", choices=sorted(ROBOTS))
    add_field(parser, "--seed", "seed", type=SEED)
    joints_flag(parser)
    add_field(parser, "--preset", "ros2.preset", choices=sorted(PRESETS))
    add_field(parser, "--controller", "ros2.controller", choices=CONTROLLERS)
    add_field(parser, "--camera-namespace", "ros2.camera_namespace")
    add_field(parser, "--domain", "ros2.domain", type=DOMAIN)
    gui_flag(parser)
    add_field(parser, "--region", "ros2.region", type=float, nargs="+", metavar="PX")
    add_field(parser, "--target", "target", type=float, nargs="+", metavar="Y")
    add_field(parser, "--tracker", "tracker.name")
    add_field(parser, "--depth", "cameras.depth", action=argparse.BooleanOptionalAction)
    add_field(parser, "--stale-after", "safety.stale_after", type=float)
    add_field(parser, "--connect-timeout", "ros2.connect_timeout", type=float)
    add_field(parser, "--out", "recording.out", type=OutputPath(folder=True))
    add_field(
        parser,
        "--sim-time",
        "ros2.use_sim_time",
        action=argparse.BooleanOptionalAction,
        help="the UVS node on ROS time from /clock (uvs ros2 sim --sim-time; up: the sim's too)",
    )
    add_servo_fields(parser)
    add_set(parser)
    _ros_args(parser)


def _config(args: argparse.Namespace):  # noqa: ANN202 (RunConfig)
    """The run configuration: the parameters ``--ros-args`` gives ``uvs_servo`` (a params
    file), then the flags (``up``: the sim's time unless ``--no-sim-time``)."""
    from uvs.cli.options import overrides
    from uvs.ros2.node import NODE_NAME
    from uvs.ros2.params import from_arguments
    from uvs.runs.config import load_config, merge

    base = {"world": "ros2"}
    if getattr(args, "simulated", False):
        base["ros2"] = {"use_sim_time": True}
    given = merge(from_arguments(args.ros_args, NODE_NAME), base)
    return load_config(None, merge(given, overrides(args)))


def run_sim(args: argparse.Namespace) -> int:
    import logging

    from uvs.ros2.env import Graph
    from uvs.runs.sim_side import ros2_sim

    config = sim_config(Ros2SimConfig, args)  # every input checked before anything starts
    controllers = config.controllers()
    interrupt_on_signals()
    logging.getLogger("uvs.sim.pacing").setLevel(logging.INFO)  # the real-time factor
    with Graph(args.domain, private=False, args=args.ros_args) as graph:
        system = ros2_sim(config, graph.node("uvs_sim"))
        system.start()
        print(
            f"uvs ros2 sim: {config.robot} on {controllers.joint_states}, "
            f"{controllers.velocity_topic}, {controllers.position_topic} "
            f"({config.active_controller} controller active); camera on "
            f"{config.camera_namespace} ({config.image_qos}; "
            f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')})",
            flush=True,
        )
        try:
            end = None if args.duration is None else time.monotonic() + args.duration
            while end is None or time.monotonic() < end:
                if system.control.error is not None:
                    print(f"uvs ros2 sim: stopped: {system.control.error}", flush=True)
                    return 1
                time.sleep(0.1)
        except KeyboardInterrupt:
            pass
        finally:
            system.close()
    return 0


def serve(config, ros_args: list[str]) -> int:  # noqa: ANN001 (RunConfig)
    """Connect to the arm and camera, run the servo recorded to its run folder (as
    ``uvs ros servo``'s) with the overlay on ROS 2, print how it ended; 0 when it reached."""
    from uvs.cli import ros_servo
    from uvs.ros2.overlay_topic import ros2_overlay
    from uvs.ros2.status import status_of

    return ros_servo.serve(
        config,
        lambda run: ros2_overlay(status_of(run).node, run.layout, run.goal),  # uvs_servo's
        "uvs ros2 servo",
        ros_args,
    )


def run_servo(args: argparse.Namespace) -> int:
    interrupt_on_signals()
    return serve(_config(args), args.ros_args)


def run_up(args: argparse.Namespace) -> int:
    from uvs.ros.launch import _die_with_parent
    from uvs.ros2.env import loopback_environment, private_domain, use_loopback

    config = _config(args)  # every input checked before anything starts
    sim = sim_of(config, args.real_time)
    domain = private_domain() if config.ros2.domain is None else config.ros2.domain
    config = config.model_copy(update={"ros2": config.ros2.model_copy(update={"domain": domain})})
    use_loopback(domain)  # this process and the sim: a graph of uvs's own
    env = {**os.environ, **loopback_environment(domain)}
    logs = args.logs or Path(tempfile.mkdtemp(prefix="uvs-ros2-")) / "sim.log"
    logs.parent.mkdir(parents=True, exist_ok=True)
    argv = [sys.executable, "-m", "uvs.cli.ros2", "sim", *arguments(sim)]
    argv += ["--ros-args", *args.ros_args] if args.ros_args else []
    interrupt_on_signals()
    # the sim stays in this session: Linux's autogroup scheduling then shares the CPU between
    # the two as one group (in a session of its own it starved the tracker on a loaded machine);
    # in a process group of its own, so Ctrl-C reaches only this process: the UVS node ends and
    # records its run on the running sim, then stop() ends the sim (or, on Linux, this
    # process's death: _die_with_parent)
    with logs.open("w") as log:
        sim = subprocess.Popen(
            argv,
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            process_group=0,
            preexec_fn=_die_with_parent,
        )
    print(f"uvs ros2 up: sim (PID {sim.pid}) in ROS domain {domain}, log {logs}", flush=True)
    try:
        return serve(config, args.ros_args)
    finally:
        stop(sim)
        print(f"uvs ros2 up: sim exited ({sim.returncode})", flush=True)


def sim_of(config, real_time: bool) -> Ros2SimConfig:  # noqa: ANN001 (RunConfig)
    """The simulated system a run of ``config`` drives in ``up``: its robot, episode, scene,
    camera topics, preset and time, with the one controller the run drives active."""
    ros2 = config.ros2
    return validated(
        Ros2SimConfig,
        robot=config.arm.robot,
        seed=config.seed,
        scene=config.scene,
        preset=ros2.preset,
        camera_namespace=ros2.camera_namespace,
        active_controller=ros2.controller,
        sim_time=ros2.use_sim_time,
        real_time=real_time,
    )


def stop(process: subprocess.Popen) -> None:
    """SIGINT, then SIGKILL after :data:`STOP_TIMEOUT` s."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout=STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def standalone(argv: list[str]) -> int:
    """``python -m uvs.cli.ros2 ...``: this command alone (how ``up`` starts the sim)."""
    import logging

    from uvs.cli.main import Parser, exit_status
    from uvs.ros2.env import Ros2Unavailable

    parser = Parser(prog="uvs")
    register(parser.add_subparsers(dest="command", required=True))
    try:
        args = parser.parse_args(["ros2", *argv])
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 2
    logging.basicConfig(level=logging.WARNING)
    try:
        return args.func(args)
    except Ros2Unavailable as exc:
        print(f"uvs: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:
        status = exit_status(exc)
        if status is None:
            raise
        return status


if __name__ == "__main__":
    sys.exit(standalone(sys.argv[1:]))
