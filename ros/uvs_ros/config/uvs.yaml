# The UVS node's run configuration: the sections and keys of uvs's TOML run configuration
# (the shipped example wam_3dof_ros, src/uvs/examples/wam_3dof_ros.toml: the same values), loaded
# under /uvs_servo by launch/uvs.launch.
# The robot description (joint names, limits, speeds) comes from arm.robot; the topics from
# ros.wam_namespace and ros.camera_namespace: {wam}/joint_states, {wam}/jnt_vel_cmd,
# {wam}/joint_move; {camera}/color/image_raw, {camera}/aligned_depth_to_color/image_raw and
# their camera_info.
world: ros
scene: 3dof-near

arm:
  robot: wam7            # wam7, wam4, ur5e, panda, gen3
  active_joints: [1, 2, 4]

cameras:
  count: 1
  depth: true

tracker:
  name: esm

jacobian:
  delta: 0.15            # rad: each joint's exploratory move

ros:
  wam_namespace: /wam
  camera_namespace: /camera
  connect_timeout: 20.0  # s
  # On the real robot (real: true) give the region and the target, or run with args:="--gui":
  # real: true
  # region: [306.0, 170.2, 337.2, 140.2, 366.9, 171.8, 335.6, 201.5]  # 4 corners, pixels
# target: [292.9, 37.0, 1.512]                                         # u, v, depth (m)

servo:
  mode: velocity
  max_joint_speed: 0.5   # rad/s

safety:
  stale_after: 0.5       # s: joint_states or frames older than this stop the servo
  max_step: 0.35         # rad: largest position move from the measured position
