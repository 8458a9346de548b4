"""ROS transport costs of the simulated system, and the servo over ROS against in-process.

Run: .venv/bin/python bench/ros_latency.py [--seconds 5] [--seed 0]
Starts its own rosmaster (127.0.0.1, a free port, a temp ROS_HOME) and ``uvs ros sim-wam``
(MuJoCo WAM + RealSense-like camera at 640x480x30), then measures in this process:
- image topics: latency (receive time - header stamp, stamped at publish) and rate;
- joint_states: latency and rate (500 Hz nominal);
- the same 3-DOF reach (esm tracker, seed's cube pick and goal), over ROS (``uvs ros servo``'s
  ``run_uvs``) and in-process on a MuJoCo world paced to wall time: per step, the overhead
  (wall time of a step minus its commanded duration T) and the age of the tracked frame when
  the servo reads it. Medians, with the ROS - in-process difference and ratio.
Reference (shared/reference/ros.md, this platform): Image 640x480 rgb8 at 30 Hz 2.4-2.9 ms
median latency; JointState at 500 Hz 0.14-0.24 ms.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from uvs.control.records import StepRecord
from uvs.ros.env import import_ros
from uvs.ros.launch import RosSystem, free_port
from uvs.runs.build import build
from uvs.runs.config import RunConfig


class TopicStats:
    """Latency (receive - header stamp) and arrival times of one topic."""

    def __init__(self, rospy, topic: str, kind: type):  # noqa: ANN001
        self.rospy, self.latency, self.arrivals = rospy, [], []
        self.sub = rospy.Subscriber(topic, kind, self._on, queue_size=1, buff_size=2**24)

    def _on(self, msg) -> None:  # noqa: ANN001
        self.latency.append((self.rospy.Time.now() - msg.header.stamp).to_sec())
        self.arrivals.append(time.perf_counter())

    def row(self, name: str) -> str:
        self.sub.unregister()
        rate = (len(self.arrivals) - 1) / (self.arrivals[-1] - self.arrivals[0])
        lat = np.array(self.latency) * 1e3
        return (
            f"{name:<38} {rate:8.1f} Hz  latency median {np.median(lat):6.2f} ms  "
            f"p90 {np.percentile(lat, 90):6.2f} ms  ({len(lat)} msgs)"
        )


class StepTimer:
    """Per servo step: overhead beyond the commanded duration, and the tracked frame's age."""

    def __init__(self, duration: float, frame_age):  # noqa: ANN001 (callable -> seconds)
        self.duration, self.frame_age = duration, frame_age
        self.ends, self.ages = [], []

    def on_step(self, _record: StepRecord) -> None:
        self.ends.append(time.perf_counter())
        self.ages.append(self.frame_age())

    def medians(self) -> tuple[float, float]:
        overhead = np.diff(self.ends) - self.duration
        return float(np.median(overhead)), float(np.median(self.ages))


def _timed(config: RunConfig) -> tuple[StepTimer, str]:
    """Build and execute ``config``, timing each step against the age of the tracked frame."""
    with build(config) as run:
        now = import_ros("rospy").Time.now().to_sec if config.world == "ros" else run.clock.now
        timer = StepTimer(config.servo.step_duration, lambda: now() - run.tracked.latest()[0].stamp)
        result = run.execute([timer])
    return timer, result.servo.reason


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=5.0, help="per topic measurement")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    home = Path(tempfile.mkdtemp(prefix="uvs-bench-ros-"))
    with RosSystem("127.0.0.1", free_port(), home) as system:
        os.environ.update({k: system.env[k] for k in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOSTNAME")})
        system.start_master()
        system.start_uvs("sim-wam", ["sim-wam", "--seed", str(args.seed)])
        rospy = import_ros("rospy")
        from sensor_msgs.msg import Image, JointState

        rospy.init_node("uvs_bench", disable_signals=True)
        rospy.wait_for_message("/camera/color/image_raw", Image, timeout=60)
        stats = {
            "/camera/color/image_raw (rgb8 640x480)": TopicStats(
                rospy, "/camera/color/image_raw", Image
            ),
            "/camera/aligned_depth_to_color (16UC1)": TopicStats(
                rospy, "/camera/aligned_depth_to_color/image_raw", Image
            ),
            "/wam/joint_states": TopicStats(rospy, "/wam/joint_states", JointState),
        }
        time.sleep(args.seconds)
        for name, stat in stats.items():
            print(stat.row(name), flush=True)
        ros, ros_reason = _timed(RunConfig(world="ros", seed=args.seed))
    # the same run in process, the simulation paced to wall time
    local, local_reason = _timed(RunConfig(seed=args.seed, realtime=True))
    (ros_over, ros_age), (loc_over, loc_age) = ros.medians(), local.medians()
    print(f"servo over ROS:   {len(ros.ends)} steps ({ros_reason})")
    print(f"servo in-process: {len(local.ends)} steps ({local_reason})")
    print(  # a difference: the in-process overhead can be ~0, where a ratio means nothing
        f"step overhead beyond T={RunConfig().servo.step_duration} s: "
        f"ROS {ros_over * 1e3:6.1f} ms, "
        f"in-process {loc_over * 1e3:6.1f} ms, ROS costs {(ros_over - loc_over) * 1e3:+.1f} ms"
    )
    print(
        f"tracked frame age at measure:   ROS {ros_age * 1e3:6.1f} ms, "
        f"in-process {loc_age * 1e3:6.1f} ms, ratio {ros_age / loc_age:5.2f}"
    )
    print(f"logs: {home}")


if __name__ == "__main__":
    main()
