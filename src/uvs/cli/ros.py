"""``uvs ros ...``: ROS 1 nodes (a simulated wam_node with its camera)."""

from __future__ import annotations

import argparse

from uvs.errors import ParameterError
from uvs.robots import wam4, wam7

ROBOTS = {"wam7": wam7, "wam4": wam4}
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


def run_sim_wam(args: argparse.Namespace) -> int:
    from uvs.ros.env import check_master, import_ros
    from uvs.ros.sim_wam_node import SimWamNode, simulated_wam

    if args.physics == "mujoco" and args.robot != "wam7":
        raise ParameterError("robot", args.robot, "wam7 with --physics mujoco")
    if not 0 < args.camera_rate <= 90:
        raise ParameterError("camera-rate", args.camera_rate, "0 < rate <= 90 frames per second")
    check_master()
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
