<?xml version="1.0"?>
<!--
  The UVS node on a lab's WAM and RealSense: explore the Jacobian, then servo the tracked region
  to the target. The run folder goes to recording.out and the annotated overlay to
  /uvs/overlay/image_raw (rqt_image_view). For example:

    roslaunch uvs_ros uvs.launch
      wam_launch:=$(rospack find wam_node)/launch/wam_node.launch
      camera_launch:=$(rospack find realsense2_camera)/launch/rs_aligned_depth.launch

  An empty wam_launch or camera_launch starts nothing (that driver already runs, e.g. on the
  WAM's own PC); "args" passes more uvs ros servo flags (the GUI, an output folder). The Python
  that runs uvs_servo (python3 on PATH) must have uvs installed:
  pip install 'uvs-servo[headless]' (or 'uvs-servo[gui]' for the window; "uvs" on PyPI is another
  project).
-->
<launch>
  <arg name="wam_launch" default="" doc="the lab's wam_node launch file (empty: already running)"/>
  <arg name="camera_launch" default=""
       doc="the lab's realsense2_camera launch file, with depth aligned to colour (empty: already running)"/>
  <arg name="params" default="$(find uvs_ros)/config/uvs.yaml"
       doc="the run configuration (the TOML file's sections as parameters)"/>
  <arg name="args" default="" doc="more uvs ros servo flags, e.g. --gui or --out DIR (they override the parameters)"/>

  <include if="$(eval wam_launch != '')" file="$(arg wam_launch)"/>
  <include if="$(eval camera_launch != '')" file="$(arg camera_launch)"/>

  <node name="uvs_servo" pkg="uvs_ros" type="uvs_servo" output="screen"
        args="--rosparam /uvs_servo $(arg args)">
    <rosparam command="load" file="$(arg params)"/>
  </node>
</launch>
