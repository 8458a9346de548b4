<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uvs_ros2</name>
  <version>0.1.0</version>
  <description>
    The UVS node of uvs (uncalibrated visual servoing) for ros2 launch: a launch file that starts
    it beside a lab's ros2_control driver and realsense2_camera launches, and its run
    configuration as a params file. The node itself is uvs's (pip install 'uvs-servo[ros2]' in
    the Python that ros2 launch runs).
  </description>
  <maintainer email="uvs@example.org">uvs</maintainer>
  <license>MIT</license>

  <buildtool_depend>ament_python</buildtool_depend>

  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
