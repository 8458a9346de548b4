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
from uvs.cli.options import HelpFormatter, Number, OutputPath, add_set
from uvs.cli.ros_options import (
    ADDRESS_HELP,
    add_sim_fields,
    address,
    check_display,
    interrupt_on_signals,
    node_name,
    sim_config,
)
from uvs.errors import ParameterError, validated
from uvs.runs.sim_side import SimWamConfig, arguments
from uvs.tracking import DEFAULT_TRACKER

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
    add_sim_fields(sim, SimWamConfig, node_name={"type": node_name})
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
    add_sim_fields(up, SimWamConfig, only=("seed",))  # the sim's episode
    up.add_argument("--tracker", default=DEFAULT_TRACKER, help="the UVS node's tracker")
    up.add_argument("--gui", action="store_true", help="the UVS node picks the task in a window")
    up.add_argument("--no-servo", dest="servo", action="store_false", help="master + sim only")
    up.add_argument(
        "--out",
        type=OutputPath(folder=True),
        default=None,
        help="where the UVS node's run folder goes (default: runs)",
    )
    add_sim_fields(up, SimWamConfig, only=("real_time",))  # the sim's
    up.add_argument("--duration", type=DURATION, default=None, help="stop after SECONDS")
    add_set(up)  # the UVS node's run configuration (checked before anything starts)
    up.set_defaults(func=run_up)


def run_sim_wam(args: argparse.Namespace) -> int:
    import logging

    from uvs.ros.env import check_master, init_node, use_address
    from uvs.ros.launch import use_sim_time
    from uvs.runs.sim_side import sim_wam

    config = sim_config(SimWamConfig, args)  # every input checked before anything starts
    use_address(args.address)
    check_master()
    interrupt_on_signals()
    use_sim_time(config.sim_time)  # before this node starts: it follows its own /clock
    rospy = init_node(config.node_name)
    # the real-time factor and dropped frames on the console too (rospy logs to a file)
    console = logging.StreamHandler()
    console.setFormatter(logging.Formatter("uvs ros sim-wam: %(message)s"))
    logging.getLogger("uvs.sim.pacing").setLevel(logging.INFO)
    for name in ("uvs.sim.pacing", "uvs.ros.sim_mujoco"):
        logging.getLogger(name).addHandler(console)
    node = sim_wam(config)
    camera = ""
    if config.physics == "mujoco":
        camera = f"; camera on {config.camera_namespace} at {config.camera_rate:g} Hz"
    time_note = "/clock" if config.sim_time else "wall-clock stamps"
    pace = ", real time" if config.real_time else ""
    print(
        f"uvs ros sim-wam: {config.robot} ({config.physics}) on {config.namespace}{camera}; "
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
    run = load_config(None, {**overrides(args), "world": "ros"})  # the UVS node's, checked now
    # the sim: the run's arm and scene, the episode and pace of the flags
    args.sim = validated(
        SimWamConfig,
        robot=run.arm.robot,
        scene=run.scene,
        seed=args.seed,
        real_time=args.real_time,
    )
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
    sim = system.start_uvs("sim-wam", ["sim-wam", *arguments(args.sim)])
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
