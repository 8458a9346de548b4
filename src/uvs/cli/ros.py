"""``uvs ros ...``: ROS 1 nodes (a simulated wam_node with its camera, the whole simulated system;
the UVS node is :mod:`uvs.cli.ros_servo`)."""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from uvs.cli.interrupt import EXIT_STATUS
from uvs.cli.options import SEED, HelpFormatter, Number, OutputPath, add_set
from uvs.cli.ros_options import (
    ADDRESS_HELP,
    address,
    check_display,
    interrupt_on_signals,
    node_name,
)
from uvs.errors import ParameterError
from uvs.robots import ROBOTS
from uvs.tracking import DEFAULT_TRACKER

PHYSICS = ("mujoco", "kinematic")
DURATION = Number(float, 0, 7 * 24 * 3600.0, low_open=True)  # s, at most a week
RECORD_TIMEOUT = 60.0  # s an interrupted UVS node has to end and record its run


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "ros",
        help="ROS 1 nodes",
        epilog="examples:\n  uvs ros up\n  uvs ros sim-wam & uvs ros servo --gui",
        formatter_class=HelpFormatter,
    )
    nodes = parser.add_subparsers(dest="node", required=True)
    sim = nodes.add_parser(
        "sim-wam",
        help="a simulated Barrett wam_node (and, on MuJoCo, a RealSense) on the master",
        epilog="examples:\n  uvs ros sim-wam\n  uvs ros sim-wam --robot wam4 --physics kinematic",
        formatter_class=HelpFormatter,
    )
    sim.add_argument("--robot", choices=sorted(ROBOTS), default="wam7", help="the robot")
    sim.add_argument(
        "--physics",
        choices=PHYSICS,
        default="mujoco",
        help="mujoco: WAM dynamics and a rendered RGB-D camera; kinematic: joints only",
    )
    sim.add_argument("--namespace", default="/wam", help="wam_node's namespace")
    sim.add_argument(
        "--node-name",
        type=node_name,
        default="wam_node",
        help="the node's name: two nodes of one name cannot share a master",
    )
    sim.add_argument("--camera-namespace", default="/camera", help="the camera topics' namespace")
    sim.add_argument(
        "--camera-rate",
        type=Number(float, 0, 90, low_open=True),
        default=30.0,
        help="frames per second",
    )
    sim.add_argument("--seed", type=SEED, default=0, help="the demo episode (cube pick, goal)")
    _real_time_flag(sim)
    sim.add_argument(
        "--no-sim-time",
        dest="sim_time",
        action="store_false",
        help="no /clock: stamps on the wall clock, /use_sim_time set false (for clients that "
        "use wall time; default: /clock and /use_sim_time true, as Gazebo)",
    )
    sim.add_argument("--duration", type=DURATION, default=None, help="stop after SECONDS")
    sim.add_argument("--address", type=address, default=None, help=ADDRESS_HELP)
    sim.set_defaults(func=run_sim_wam)
    from uvs.cli.ros_servo import register_servo

    register_servo(nodes)
    up = nodes.add_parser(
        "up",
        help="the whole simulated system on loopback: rosmaster, sim wam_node + camera, UVS node",
        epilog="examples:\n  uvs ros up\n  uvs ros up --gui --tracker lmes\n"
        "  uvs ros up --no-servo --port 0\n  uvs ros up --set servo.mode=position",
        formatter_class=HelpFormatter,
    )
    up.add_argument(
        "--address",
        type=address,
        default="127.0.0.1",
        help="every node binds and advertises it (ROS_IP)",
    )
    up.add_argument(
        "--port", type=Number(int, 0, 65535), default=11311, help="master port (0: a free one)"
    )
    up.add_argument(
        "--ros-home",
        type=OutputPath(folder=True),
        default=None,
        help="logs (default: a temp folder)",
    )
    up.add_argument("--seed", type=SEED, default=0, help="the demo episode (cube pick, goal)")
    up.add_argument("--tracker", default=DEFAULT_TRACKER, help="the UVS node's tracker")
    up.add_argument("--gui", action="store_true", help="the UVS node picks the task in a window")
    up.add_argument("--no-servo", dest="servo", action="store_false", help="master + sim only")
    up.add_argument(
        "--out",
        type=OutputPath(folder=True),
        default=None,
        help="where the UVS node's run folder goes (default: runs)",
    )
    _real_time_flag(up)
    up.add_argument("--duration", type=DURATION, default=None, help="stop after SECONDS")
    add_set(up)  # the UVS node's run configuration (checked before anything starts)
    up.set_defaults(func=run_up)


def _real_time_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--real-time",
        action="store_true",
        help="keep wall-clock pace, dropping camera frames that cannot be rendered in time "
        "(default: wait for every frame, slower than real time on a loaded machine)",
    )


def run_sim_wam(args: argparse.Namespace) -> int:
    import logging

    from uvs.ros.env import check_master, init_node, use_address
    from uvs.ros.launch import use_sim_time
    from uvs.ros.sim_wam_node import SimWamNode, simulated_wam

    use_address(args.address)
    check_master()
    interrupt_on_signals()
    use_sim_time(args.sim_time)  # before this node starts: it follows its own /clock
    rospy = init_node(args.node_name)
    # the real-time factor and dropped frames on the console too (rospy logs to a file)
    console = logging.StreamHandler()
    console.setFormatter(logging.Formatter("uvs ros sim-wam: %(message)s"))
    logging.getLogger("uvs.sim.pacing").setLevel(logging.INFO)
    for name in ("uvs.sim.pacing", "uvs.ros.sim_mujoco"):
        logging.getLogger(name).addHandler(console)
    robot = ROBOTS[args.robot]()
    if args.physics == "kinematic":
        node = SimWamNode(robot, simulated_wam(robot), args.namespace, sim_time=args.sim_time)
        camera = ""
    else:
        from uvs.ros.sim_mujoco import MujocoWamNode, mujoco_wam
        from uvs.runs.build import demo_world

        sim = mujoco_wam(*demo_world(args.seed, args.robot))
        node = MujocoWamNode(
            sim,
            args.namespace,
            args.camera_namespace,
            args.camera_rate,
            sim_time=args.sim_time,
            real_time=args.real_time,
        )
        camera = f"; camera on {args.camera_namespace} at {args.camera_rate:g} Hz"
    time_note = "/clock" if args.sim_time else "wall-clock stamps"
    pace = ", real time" if args.real_time else ""
    print(
        f"uvs ros sim-wam: {robot.name} ({args.physics}) on {args.namespace}{camera}; "
        f"{time_note}{pace}",
        flush=True,
    )
    try:
        node.spin(args.duration)
    except KeyboardInterrupt:
        pass
    finally:
        rospy.signal_shutdown("done")
    return 0


def run_up(args: argparse.Namespace) -> int:
    from uvs.cli.options import overrides
    from uvs.ros.launch import RosSystem, free_port
    from uvs.runs.config import load_config
    from uvs.tracking import make_tracker

    make_tracker(args.tracker)
    load_config(None, {**overrides(args), "world": "ros"})  # the UVS node's --set, checked now
    if args.gui:
        check_display()
    try:
        port = free_port(args.address) if args.port == 0 else args.port
    except OSError as exc:
        raise ParameterError(
            "--address", args.address, f"an address of this machine ({exc.strerror})"
        ) from None
    home = args.ros_home or Path(tempfile.mkdtemp(prefix="uvs-ros-"))
    interrupt_on_signals()
    deadline = None if args.duration is None else time.monotonic() + args.duration
    with RosSystem(args.address, port, home) as system:
        try:
            return _up(system, args, deadline)
        except KeyboardInterrupt:
            print("uvs ros up: interrupted; the UVS node ends its run, then the rest stops")
            ended = _end_servo(system)
            note = ": the UVS node stopped the arm and recorded its run (its folder above)"
            print(f"uvs ros up: interrupted{note if ended else ''}", file=sys.stderr)
            return EXIT_STATUS
        finally:
            print(f"uvs ros up: stopped; logs in {home}", flush=True)


def _end_servo(system) -> bool:  # noqa: ANN001 (RosSystem)
    """Interrupt the UVS node first and let it record its run (it ends as stopped, exit 130);
    a second interrupt here interrupts it again: it exits at once, the arm stopped. True when
    it recorded its run."""
    for name, process in system.processes:
        if name == "servo" and process.poll() is None:
            process.send_signal(signal.SIGINT)
            try:
                return process.wait(timeout=RECORD_TIMEOUT) == EXIT_STATUS
            except KeyboardInterrupt:
                process.send_signal(signal.SIGINT)
                raise
            except subprocess.TimeoutExpired:  # RosSystem's close kills it
                return False
    return False


def _up(system, args: argparse.Namespace, deadline: float | None) -> int:  # noqa: ANN001
    system.start_master()
    print(f"uvs ros up: master {system.uri} (ROS_IP={system.address}), logs in {system.home}")
    sim_args = ["sim-wam", "--seed", str(args.seed)] + (["--real-time"] if args.real_time else [])
    sim = system.start_uvs("sim-wam", sim_args)
    nodes = {"sim-wam": sim}
    ready = "/camera/color/image_raw"
    if args.servo:
        servo = ["servo", "--tracker", args.tracker] + (["--gui"] if args.gui else [])
        servo += [] if args.out is None else ["--out", str(args.out)]
        servo += [arg for pair in args.overrides for arg in ("--set", pair)]
        nodes["servo"] = system.start_uvs("servo", servo, sys.stdout)
        ready = "/uvs/tracked_point"  # advertised once the UVS node has its camera
    shown = False
    while deadline is None or time.monotonic() < deadline:
        for name, process in nodes.items():
            if process.poll() is not None:
                if name == "servo":
                    return process.returncode
                print(f"uvs ros up: {name} exited ({process.returncode}); see {system.home}")
                return 1
        if not shown and system.advertised(ready):
            print(system.graph(), flush=True)
            shown = True
        time.sleep(0.2)
    return 0
