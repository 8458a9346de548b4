<?xml version="1.0"?>
<package format="2">
  <name>uvs_ros</name>
  <version>0.1.0</version>
  <description>
    The UVS node of uvs (uncalibrated visual servoing) for roslaunch: a launch file that starts
    it beside a lab's wam_node and realsense2_camera launches, and its run configuration as a
    parameter file. The node itself is uvs's: in the Python that roslaunch runs,
    pip install 'uvs-servo[headless]' (or 'uvs-servo[gui]' for the task window). The PyPI
    project named "uvs" is another one.
  </description>
  <maintainer email="uvs@example.org">uvs</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
</package>
