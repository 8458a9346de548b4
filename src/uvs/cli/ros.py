"""``uvs ros ...``: ROS 1 nodes (a simulated wam_node)."""

from __future__ import annotations

import argparse

from uvs.robots import wam4, wam7

ROBOTS = {"wam7": wam7, "wam4": wam4}


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("ros", help="ROS 1 nodes")
    nodes = parser.add_subparsers(dest="node", required=True)
    sim = nodes.add_parser("sim-wam", help="a simulated Barrett wam_node on the ROS master")
    sim.add_argument("--robot", choices=sorted(ROBOTS), default="wam7")
    sim.add_argument("--namespace", default="/wam")
    sim.add_argument("--duration", type=float, default=None, help="stop after SECONDS")
    sim.set_defaults(func=run_sim_wam)


def run_sim_wam(args: argparse.Namespace) -> int:
    from uvs.ros.env import check_master, import_ros
    from uvs.ros.sim_wam_node import SimWamNode, simulated_wam

    check_master()
    rospy = import_ros("rospy")
    rospy.init_node("wam_node", disable_signals=True)
    robot = ROBOTS[args.robot]()
    node = SimWamNode(robot, simulated_wam(robot), args.namespace)
    print(f"uvs ros sim-wam: {robot.name} on {args.namespace}, 500 Hz", flush=True)
    node.spin(args.duration)
    rospy.signal_shutdown("done")
    return 0
