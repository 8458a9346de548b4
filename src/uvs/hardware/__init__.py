"""Real cameras without ROS: Intel RealSense (pyrealsense2) and webcams (OpenCV)."""


class HardwareUnavailable(RuntimeError):
    """A device or its driver is missing; the message says what to install or plug in."""
