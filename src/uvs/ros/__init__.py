"""ROS 1: a WAM client speaking Barrett's wam_node interface, a simulated wam_node, camera topics.

rospy comes from Debian's packages (see ``uvs.ros.env``); nothing here is imported by the rest
of the library.
"""
