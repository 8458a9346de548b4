# The UVS node's run configuration as ROS 2 parameters: the sections and keys of uvs's TOML run
# configuration (uvs.runs.config.RunConfig; `ros2 param describe /uvs_servo servo.alpha` gives
# each one's type, range and meaning), for a UR5e behind ur_robot_driver and a RealSense behind
# realsense2_camera. Loaded by launch/uvs.launch.py (or `uvs ros2 servo --ros-args --params-file
# params.yaml`); flags override it. Arrays hold one type: write 306.0, not 306.
#
# Topics: the joint states on ros2.joint_states; the controllers' <velocity_controller>/commands
# and <trajectory_controller>/joint_trajectory (node-relative: a namespace or --ros-args -r
# remaps them); the camera's <camera_namespace>/color/image_raw,
# <camera_namespace>/aligned_depth_to_color/image_raw and their camera_info.
uvs_servo:
  ros__parameters:
    world: ros2
    arm:
      robot: ur5e              # ur5e, panda, gen3, wam7, wam4: joint limits and speeds
      active_joints: [1, 2, 3] # numbered from 1: shoulder pan, shoulder lift, elbow

    cameras:
      count: 1
      depth: true

    tracker:
      name: esm

    jacobian:
      delta: 0.15              # rad: each joint's exploratory move

    ros2:
      preset: ur               # joint names and controllers of ur_robot_driver
      # the one controller the run drives, the one active in the driver: trajectory
      # (scaled_joint_trajectory_controller; short segments that end at rest) or velocity
      # (forward_velocity_controller: it keeps its last command, it has no timeout)
      controller: trajectory
      tf_prefix: ""            # ur_robot_driver's tf_prefix, e.g. left_
      joint_states: joint_states
      camera_namespace: /camera/camera
      connect_timeout: 30.0    # s
      # Instead of the GUI (uvs_args:="--gui"), the region and the target:
      # region: [306.0, 170.2, 337.2, 140.2, 366.9, 171.8, 335.6, 201.5]  # 4 corners, pixels
    # target: [292.9, 37.0, 1.512]                                         # u, v, depth (m)

    servo:
      mode: velocity
      max_joint_speed: 0.5     # rad/s

    safety:
      stale_after: 0.5         # s: joint states or frames older than this stop the servo
      max_step: 0.35           # rad: largest position move from the measured position
