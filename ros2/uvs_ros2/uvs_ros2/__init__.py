"""uvs_ros2: the UVS node's ROS 2 package (its launch file and params file; the node is uvs's)."""
