"""``uvs ros ...``: ROS 1 nodes (a simulated wam_node with its camera)."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import tempfile
import time
from pathlib import Path

from uvs.errors import ParameterError
from uvs.robots import ROBOTS

PHYSICS = ("mujoco", "kinematic")


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("ros", help="ROS 1 nodes")
    nodes = parser.add_subparsers(dest="node", required=True)
    sim = nodes.add_parser(
        "sim-wam", help="a simulated Barrett wam_node (and, on MuJoCo, a RealSense) on the master"
    )
    sim.add_argument("--robot", choices=sorted(ROBOTS), default="wam7")
    sim.add_argument(
        "--physics",
        choices=PHYSICS,
        default="mujoco",
        help="mujoco: WAM dynamics and a rendered RGB-D camera; kinematic: joints only",
    )
    sim.add_argument("--namespace", default="/wam")
    sim.add_argument("--camera-namespace", default="/camera")
    sim.add_argument("--camera-rate", type=float, default=30.0, help="frames per second")
    sim.add_argument("--seed", type=int, default=0, help="the demo episode (cube pick, goal)")
    sim.add_argument("--duration", type=float, default=None, help="stop after SECONDS")
    sim.set_defaults(func=run_sim_wam)
    _register_servo(nodes)
    up = nodes.add_parser(
        "up",
        help="the whole simulated system on loopback: rosmaster, sim wam_node + camera, UVS node",
    )
    up.add_argument("--address", default="127.0.0.1", help="bind and advertise (ROS_IP)")
    up.add_argument("--port", type=int, default=11311, help="master port (0: a free one)")
    up.add_argument("--ros-home", type=Path, default=None, help="logs (default: a temp folder)")
    up.add_argument("--seed", type=int, default=0, help="the demo episode (cube pick, goal)")
    up.add_argument("--tracker", default="esm")
    up.add_argument("--gui", action="store_true", help="the UVS node picks the task in a window")
    up.add_argument("--no-servo", dest="servo", action="store_false", help="master + sim only")
    up.add_argument("--duration", type=float, default=None, help="stop after SECONDS")
    up.set_defaults(func=run_up)


def _register_servo(nodes: argparse._SubParsersAction) -> None:
    from uvs.cli.demo import add_servo_arguments

    servo = nodes.add_parser(
        "servo",
        help="the UVS node: track on the camera topics, explore, servo the WAM",
        description="With --gui the user picks the region and target in a window on the camera "
        "topics, which then shows the run. Otherwise, without --real, they default to the pick "
        "the simulated system latches on /uvs_sim/task; with --real (a real wam_node and "
        "realsense2_camera, nothing privileged) give --region and --target.",
    )
    servo.add_argument("--real", action="store_true", help="a real robot: no simulated pick")
    servo.add_argument(
        "--gui",
        action="store_true",
        help="pick the region (p: a point, c: 4 corners) and the target in a window, then watch "
        "the run there (space pause, s stop, q quit)",
    )
    servo.add_argument("--robot", choices=sorted(ROBOTS), default="wam7")
    servo.add_argument("--joints", type=int, nargs="+", default=[0, 1, 3], help="0-based")
    servo.add_argument("--namespace", default="/wam")
    servo.add_argument("--camera-namespace", default="/camera")
    servo.add_argument("--tracker", default="esm", help="a uvs tracker name (esm, lmes, ic, ...)")
    servo.add_argument("--depth", action=argparse.BooleanOptionalAction, default=True)
    servo.add_argument(
        "--region", type=float, nargs="+", metavar="PX", help="u v, or 4 corners u1 v1 ... u4 v4"
    )
    servo.add_argument("--target", type=float, nargs="+", metavar="Y", help="goal u v [z]")
    servo.add_argument("--delta", type=float, default=0.15, help="exploratory motion (rad)")
    servo.add_argument("--stale-after", type=float, default=0.5, help="data age limit (s)")
    servo.add_argument("--connect-timeout", type=float, default=20.0, help="seconds")
    add_servo_arguments(servo)
    servo.set_defaults(func=run_servo)


def _interrupt_on_signals() -> None:
    """SIGINT and SIGTERM end a node as Ctrl-C does, even when started in the background (where
    SIGINT is ignored): its ``finally`` blocks stop the arm and the threads."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.default_int_handler)


def run_sim_wam(args: argparse.Namespace) -> int:
    from uvs.ros.env import check_master, import_ros
    from uvs.ros.sim_wam_node import SimWamNode, simulated_wam

    if args.physics == "mujoco" and args.robot != "wam7":
        raise ParameterError("robot", args.robot, "wam7 with --physics mujoco")
    if not 0 < args.camera_rate <= 90:
        raise ParameterError("camera-rate", args.camera_rate, "0 < rate <= 90 frames per second")
    check_master()
    _interrupt_on_signals()
    rospy = import_ros("rospy")
    rospy.init_node("wam_node", disable_signals=True)
    robot = ROBOTS[args.robot]()
    if args.physics == "kinematic":
        node = SimWamNode(robot, simulated_wam(robot), args.namespace)
        camera = ""
    else:
        from uvs.ros.sim_mujoco import MujocoWamNode

        node = MujocoWamNode(args.seed, args.namespace, args.camera_namespace, args.camera_rate)
        camera = f"; camera on {args.camera_namespace} at {args.camera_rate:g} Hz"
    print(f"uvs ros sim-wam: {robot.name} ({args.physics}) on {args.namespace}{camera}", flush=True)
    try:
        node.spin(args.duration)
    except KeyboardInterrupt:
        pass
    finally:
        rospy.signal_shutdown("done")
    return 0


def servo_settings(args: argparse.Namespace):  # noqa: ANN201 (uvs.ros.uvs_node.UvsSettings)
    """Validated settings of ``uvs ros servo`` (nothing connects or moves before)."""
    from uvs.cli.demo import servo_config
    from uvs.errors import positive
    from uvs.ros.task import Task
    from uvs.ros.uvs_node import UvsSettings
    from uvs.tracking import make_tracker

    if (args.region is None) != (args.target is None):
        raise ParameterError("region", args.region, "--region and --target together")
    if args.gui:
        check_display()
        if args.region is not None:
            raise ParameterError("region", args.region, "no --region/--target with --gui")
    elif args.real and args.region is None:
        raise ParameterError("region", None, "--region and --target (or --gui) with --real")
    make_tracker(args.tracker)  # an unknown name fails here
    robot = ROBOTS[args.robot]()
    if not args.joints or any(not 0 <= j < robot.dof for j in args.joints):
        raise ParameterError("joints", args.joints, f"joint indices in 0..{robot.dof - 1}")
    return UvsSettings(
        robot=robot,
        joints=tuple(args.joints),
        wam_namespace=args.namespace,
        camera_namespace=args.camera_namespace,
        tracker=args.tracker,
        depth=args.depth,
        task=None if args.region is None else Task(args.region, args.target),
        gui=args.gui,
        servo=servo_config(args),
        delta=positive("delta", args.delta),
        stale_after=positive("stale-after", args.stale_after),
        connect_timeout=positive("connect-timeout", args.connect_timeout),
    )


def check_display() -> None:
    if not os.environ.get("DISPLAY"):
        raise ParameterError("gui", True, "a display (DISPLAY is not set)")


def run_servo(args: argparse.Namespace) -> int:
    return serve(servo_settings(args))


def serve(settings) -> int:  # noqa: ANN001 (uvs.ros.uvs_node.UvsSettings)
    """Run the UVS node with validated ``settings``; 0 when it reached the goal."""
    from uvs.cli.demo import ProgressLine
    from uvs.ros.uvs_node import STOPS, run_uvs

    _interrupt_on_signals()
    print(
        f"uvs ros servo: {settings.robot.name} joints {list(settings.joints)} on "
        f"{settings.wam_namespace}, camera {settings.camera_namespace}, tracker "
        f"{settings.tracker}",
        flush=True,
    )
    progress = ProgressLine(settings.servo.max_steps)
    try:
        result = run_uvs(settings, [progress])
    except STOPS as exc:
        print(f"uvs ros servo: stopped: {exc}", flush=True)
        return 1
    except KeyboardInterrupt:
        print("uvs ros servo: interrupted", flush=True)
        return 1
    finally:
        progress.close()
    status = "reached" if result.success else f"FAILED ({result.reason})"
    depth = result.final_depth_error
    print(
        f"uvs ros servo: {status} in {result.steps} steps, final error "
        f"{result.final_image_error:.2f} px"
        + ("" if depth is None else f", {depth * 1e3:.1f} mm in depth"),
        flush=True,
    )
    return 0 if result.success else 1


def run_up(args: argparse.Namespace) -> int:
    from uvs.ros.launch import RosSystem, free_port
    from uvs.tracking import make_tracker

    make_tracker(args.tracker)
    if args.gui:
        check_display()
    if not 0 <= args.port <= 65535:
        raise ParameterError("port", args.port, "0 .. 65535")
    port = args.port or free_port(args.address)
    home = args.ros_home or Path(tempfile.mkdtemp(prefix="uvs-ros-"))
    _interrupt_on_signals()
    deadline = None if args.duration is None else time.monotonic() + args.duration
    with RosSystem(args.address, port, home) as system:
        try:
            return _up(system, args, deadline)
        except KeyboardInterrupt:
            print("uvs ros up: interrupted; stopping", flush=True)
            return 130
        finally:
            print(f"uvs ros up: stopped; logs in {home}", flush=True)


def _up(system, args: argparse.Namespace, deadline: float | None) -> int:  # noqa: ANN001
    system.start_master()
    print(f"uvs ros up: master {system.uri} (ROS_IP={system.address}), logs in {system.home}")
    sim = system.start_uvs("sim-wam", ["sim-wam", "--seed", str(args.seed)])
    nodes = {"sim-wam": sim}
    ready = "/camera/color/image_raw"
    if args.servo:
        servo = ["servo", "--tracker", args.tracker] + (["--gui"] if args.gui else [])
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
