"""``ros2 run uvs_ros2 uvs_servo ARGS`` (how the launch file starts the node): ``uvs ros2 servo
ARGS``; the ``--ros-args`` that ros2 launch appends (params file, remappings) go to rclpy."""

import sys


def main() -> int:
    from uvs.cli.main import main as uvs

    return uvs(["ros2", "servo", *sys.argv[1:]])


if __name__ == "__main__":
    sys.exit(main())
