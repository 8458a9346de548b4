"""What the joint states' subscription costs the servo thread: its wake-ups with and without it.

Run: .venv/bin/python bench/ros2_polled.py [--seconds 10] [--rate 100] [--repeat 3]
A probe process publishes a 7-joint sensor_msgs/JointState at ``--rate`` Hz (as
joint_state_broadcaster does) in a private domain on loopback. This process, on its own graph,
alternates (``--repeat`` times each, so a changing load weighs on both alike) between no
subscription (the baseline: what a subscription no executor serves, the former private
``take_message`` poll, costs between takes) and :class:`uvs.ros2.polled.Polled` (a depth-1
subscription whose callback keeps the newest message), while a "servo" thread sleeps 5 ms at a
time as the servo's waits do. Printed per case: the servo thread's oversleep (median / p99 /
max, ms) and this process' CPU time per wall second.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import threading
import time

import numpy as np

PROBE = """
import sys, time
from sensor_msgs.msg import JointState
from uvs.ros2.env import Graph
graph = Graph()
pub = graph.node("probe").create_publisher(JointState, "/bench/joint_states", 10)
msg = JointState(name=[f"j{i}" for i in range(7)], position=[0.1] * 7, velocity=[0.0] * 7)
period, due = 1.0 / float(sys.argv[1]), time.monotonic()
while True:
    due += period
    pub.publish(msg)
    time.sleep(max(0.0, due - time.monotonic()))
"""
NAP = 0.005  # s the servo thread sleeps at a time


def servo_wakeups(seconds: float) -> tuple[np.ndarray, float]:
    """Oversleeps (s) of a thread sleeping :data:`NAP` at a time for ``seconds``, and the
    process' CPU seconds per wall second meanwhile."""
    late: list[float] = []

    def run() -> None:
        end = time.monotonic() + seconds
        while (asked := time.monotonic()) < end:
            time.sleep(NAP)
            late.append(time.monotonic() - asked - NAP)

    cpu, wall = time.process_time(), time.monotonic()
    thread = threading.Thread(target=run)
    thread.start()
    thread.join()
    return np.array(late), (time.process_time() - cpu) / (time.monotonic() - wall)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=10.0, help="per case and repetition")
    parser.add_argument("--rate", type=float, default=100.0, help="Hz of joint states")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    from sensor_msgs.msg import JointState

    from uvs.ros2.env import Graph, loopback_environment, private_domain
    from uvs.ros2.polled import Polled

    env = {**os.environ, **loopback_environment(private_domain())}
    env.pop("ROS_LOCALHOST_ONLY", None)
    os.environ.update(env)
    probe = subprocess.Popen([sys.executable, "-c", PROBE, str(args.rate)], env=env)
    load = os.getloadavg()[0]
    results: dict[str, list] = {"no subscription": [], "Polled (callback)": []}
    try:
        with Graph() as graph:
            node = graph.node("bench_reader")
            polled = Polled(node, JointState, "/bench/joint_states")
            deadline = time.monotonic() + 60.0
            while polled.take() is None:
                if time.monotonic() > deadline:
                    raise SystemExit("no joint states from the probe within 60 s")
                time.sleep(0.05)
            polled.close()
            for _ in range(args.repeat):
                results["no subscription"].append(servo_wakeups(args.seconds))
                polled = Polled(node, JointState, "/bench/joint_states")
                taken = 0
                results["Polled (callback)"].append(servo_wakeups(args.seconds))
                while polled.take() is not None:
                    taken += 1
                polled.close()
                assert taken == 1, "the newest message only"
    finally:
        probe.kill()
        probe.wait()
    print(f"joint states at {args.rate:g} Hz, {args.repeat} x {args.seconds:g} s per case")
    print(f"{'':<20}{'oversleep median / p99 / max (ms)':>36}{'CPU s per s':>14}")
    for case, runs in results.items():
        late = np.concatenate([r[0] for r in runs]) * 1e3
        cpu = np.median([r[1] for r in runs])
        cells = f"{np.median(late):.3f} / {np.percentile(late, 99):.3f} / {late.max():.2f}"
        print(f"{case:<20}{cells:>36}{cpu:>14.3f}")
    print(f"1-min load average: {load:.2f} at start, {os.getloadavg()[0]:.2f} at end")


if __name__ == "__main__":
    main()
