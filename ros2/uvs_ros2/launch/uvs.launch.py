"""The UVS node beside a lab's ros2_control driver and camera: explore the Jacobian, then servo
the tracked region to the target. The run folder goes to recording.out, the annotated overlay
to /uvs/overlay/image_raw (rqt_image_view), the run's status to /uvs_servo/status; the services
/uvs_servo/stop and /uvs_servo/pause stop and pause it. For a UR5e and a RealSense:

  ros2 launch uvs_ros2 uvs.launch.py
    driver_launch:=$(ros2 pkg prefix --share ur_robot_driver)/launch/ur_control.launch.py
    ur_type:=ur5e robot_ip:=192.168.56.101
    camera_launch:=$(ros2 pkg prefix --share realsense2_camera)/launch/rs_launch.py
    align_depth.enable:=true uvs_args:="--gui"

An empty driver_launch or camera_launch starts nothing (that driver already runs); the other
arguments (ur_type, robot_ip, tf_prefix, ...) reach the included launches too. robot,
controller, tf_prefix and camera override the params file's values when given. The one
controller the run drives must be the active one: with controller:=velocity start
ur_robot_driver with initial_joint_controller:=forward_velocity_controller. The Python that
runs uvs_servo must have uvs installed (pip install 'uvs-servo[ros2]').
"""

import shlex

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription, OpaqueFunction
from launch.conditions import IfCondition
from launch.launch_description_sources import AnyLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

ARGUMENTS = {
    "driver_launch": ("", "the lab's arm driver launch file (empty: already running)"),
    "camera_launch": ("", "the lab's realsense2_camera launch file (empty: already running)"),
    "robot": ("", "uvs's robot: ur5e, panda, gen3, wam7, wam4 (empty: the params file's)"),
    "controller": (
        "",
        "the one controller the run drives: trajectory or velocity (empty: the params file's)",
    ),
    "tf_prefix": ("", "the driver's tf_prefix of every joint name (empty: the params file's)"),
    "camera": ("", "the camera's topic namespace, e.g. /camera/camera (empty: the params file's)"),
    "params_file": (
        "",
        "the run configuration as parameters (empty: this package's config/params.yaml)",
    ),
    "uvs_args": (
        "",
        "more uvs ros2 servo flags, e.g. --gui or --out DIR (they override the parameters)",
    ),
}


def servo_arguments(robot, controller, tf_prefix, camera, uvs_args):
    """The uvs ros2 servo flags of the launch arguments given (not empty)."""
    flags = ["--robot", robot] if robot else []
    flags += ["--controller", controller] if controller else []
    flags += ["--set", f"ros2.tf_prefix={tf_prefix}"] if tf_prefix else []
    flags += ["--camera-namespace", camera] if camera else []
    return flags + shlex.split(uvs_args)


def _servo(context):
    value = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    params = value["params_file"] or PathJoinSubstitution(
        [FindPackageShare("uvs_ros2"), "config", "params.yaml"]
    ).perform(context)
    flags = servo_arguments(
        value["robot"], value["controller"], value["tf_prefix"], value["camera"], value["uvs_args"]
    )
    # no node name: a __node remapping would rename every node of the UVS process
    return [
        Node(
            package="uvs_ros2",
            executable="uvs_servo",
            arguments=flags,
            parameters=[params],
            output="screen",
        )
    ]


def _included(argument):
    path = LaunchConfiguration(argument)
    given = IfCondition(PythonExpression(["'", path, "' != ''"]))
    return IncludeLaunchDescription(AnyLaunchDescriptionSource(path), condition=given)


def generate_launch_description():
    declared = [
        DeclareLaunchArgument(name, default_value=default, description=text)
        for name, (default, text) in ARGUMENTS.items()
    ]
    included = [_included("driver_launch"), _included("camera_launch")]
    return LaunchDescription([*declared, *included, OpaqueFunction(function=_servo)])
