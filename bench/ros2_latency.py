"""ROS 2 transport costs of the simulated system beside ROS 1's and in-process, on one episode.

Run: .venv/bin/python bench/ros2_latency.py [--seconds 5] [--seed 0] [--stale-after 2] [--repeat 3]
A process speaks one ROS, so each part runs in a process of its own, one after the other, and
this one prints them side by side; the ROS 1 and ROS 2 parts run ``--repeat`` times each,
alternating (ROS 1, ROS 2, ROS 1, ...), so a machine whose load changes during the bench weighs
on both alike, and each cell is the median over those runs (a reach is ~17 steps: one run's
median step overhead alone moves by a millisecond on a shared machine). The parts:
- in-process and ROS 1: ``bench/ros_latency.py``'s parts (``uvs ros sim-wam`` behind its own
  rosmaster);
- ROS 2: ``uvs ros2 sim`` (the same MuJoCo WAM and 640x480x30 RealSense-like camera behind
  ros2_control's and realsense2_camera's topics; joint_states at 100 Hz nominal, ROS 1's wam_node
  at 500 Hz) in a private domain on loopback, its colour, aligned depth and joint_states topics
  (latency = receive time - header stamp, stamped at publish; rate), then the same reach over
  ROS 2 (``uvs ros2 servo``'s run).
Per transport: the topics' latency median / p90 and rate; the reach's step overhead (wall time
of a step minus its commanded duration T) and the tracked frame's age at measure, medians; each
run's step overhead and load; and the ROS 2 / ROS 1 ratio of the step overhead (issue 14's
target: at most 1.2).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from ros_latency import (
    STALE_AFTER,
    TOPICS,
    TopicStats,
    bench_config,
    inprocess_part,
    listen,
    ros1_part,
    table,
    timed,
)

PARTS = ("in-process", "ROS 1", "ROS 2")
RESULT = "RESULT "  # the line a part's process prints its measurements on
PART_TIMEOUT = 900.0  # s


def ros2_part(seconds: float, seed: int, stale_after: float = STALE_AFTER) -> dict:
    """ROS 2: ``uvs ros2 sim``'s topics and the reach over ROS 2 (a private domain)."""
    from sensor_msgs.msg import Image, JointState

    from uvs.cli.ros2 import stop
    from uvs.ros2.camera import COLOR, DEPTH, NAMESPACE
    from uvs.ros2.camera import seconds as stamp_seconds
    from uvs.ros2.env import Graph, loopback_environment, private_domain

    domain, home = private_domain(), Path(tempfile.mkdtemp(prefix="uvs-bench-ros2-"))
    env = {**os.environ, **loopback_environment(domain)}
    env.pop("ROS_LOCALHOST_ONLY", None)
    argv = [sys.executable, "-m", "uvs.cli.ros2", "sim", "--seed", str(seed)]
    with (home / "sim.log").open("w") as log:
        sim = subprocess.Popen(argv, env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        with Graph(domain) as graph:
            node = graph.node("uvs_bench")
            clock = node.get_clock()
            first = threading.Event()
            waiting = node.create_subscription(
                Image, f"{NAMESPACE}/{COLOR}", lambda _m: first.set(), 1
            )
            if not first.wait(90.0):
                raise SystemExit(f"no ROS 2 image within 90 s; see {home / 'sim.log'}")
            node.destroy_subscription(waiting)
            stats = {name: TopicStats(lambda: clock.now().nanoseconds * 1e-9) for name in TOPICS}
            for name, topic, kind in (
                ("colour", f"{NAMESPACE}/{COLOR}", Image),
                ("depth", f"{NAMESPACE}/{DEPTH}", Image),
                ("joint_states", "/joint_states", JointState),
            ):
                add = stats[name].add
                node.create_subscription(
                    kind, topic, lambda m, add=add: add(stamp_seconds(m.header.stamp)), 10
                )
            topics = listen(stats, seconds)
        config = bench_config(seed, stale_after, world="ros2", ros2={"domain": domain})
        servo = timed(config, time.time)
    finally:
        stop(sim)
    return {"transport": "ROS 2", "topics": topics, "servo": servo, "logs": str(home)}


def run_part(name: str, seconds: float, seed: int, stale_after: float) -> dict:
    if name == "in-process":
        return inprocess_part(seed, stale_after)
    part = ros1_part if name == "ROS 1" else ros2_part
    return part(seconds, seed, stale_after)


def combined(runs: list[dict]) -> dict:
    """One transport's runs as one part: every number the median over the runs."""

    def median(values: list[dict]) -> dict:
        return {k: statistics.median(v[k] for v in values) for k in values[0]}

    topics = {name: median([r["topics"][name] for r in runs]) for name in runs[0]["topics"]}
    servo = [r["servo"] for r in runs]
    reasons = sorted({s["reason"] for s in servo})
    servo = median([{k: s[k] for k in ("steps", "overhead", "age")} for s in servo])
    servo["reason"] = ", ".join(reasons)
    return {**runs[0], "topics": topics, "servo": servo, "logs": runs[-1].get("logs", "")}


def run_in_process(name: str, args: argparse.Namespace) -> dict:
    """``name``'s part in a process of its own; its result with the load average at its start."""
    load = os.getloadavg()[0]
    argv = [sys.executable, __file__, "--part", name]
    argv += ["--seconds", str(args.seconds), "--seed", str(args.seed)]
    argv += ["--stale-after", str(args.stale_after)]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=PART_TIMEOUT)
    lines = [x for x in done.stdout.splitlines() if x.startswith(RESULT)]
    if done.returncode != 0 or not lines:
        raise SystemExit(f"the {name} part failed ({done.returncode}):\n{done.stderr[-3000:]}")
    result = json.loads(lines[-1][len(RESULT) :])
    overhead = result["servo"]["overhead"] * 1e3
    print(f"{name}: done, step overhead {overhead:.1f} ms (load {load:.2f})", flush=True)
    return result


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=5.0, help="per topic measurement")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--stale-after", type=float, default=STALE_AFTER, help="s")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each ROS part, alternating")
    parser.add_argument("--part", choices=PARTS, default=None, help="only this part (JSON)")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error(f"--repeat {args.repeat}: at least 1")
    if args.part is not None:
        result = run_part(args.part, args.seconds, args.seed, args.stale_after)
        print(RESULT + json.dumps(result), flush=True)
        return
    load = os.getloadavg()[0]
    runs: dict[str, list[dict]] = {name: [] for name in PARTS}
    runs["in-process"].append(run_in_process("in-process", args))
    for _ in range(args.repeat):
        for name in PARTS[1:]:
            runs[name].append(run_in_process(name, args))
    parts = [combined(runs[name]) for name in PARTS]
    print(table(parts))
    ros1, ros2 = (p["servo"]["overhead"] for p in parts[1:])
    each = ", ".join(
        f"{b['servo']['overhead'] / a['servo']['overhead']:.2f}"
        for a, b in zip(runs["ROS 1"], runs["ROS 2"], strict=True)
    )
    print(f"step overhead ROS 2 / ROS 1: {ros2 / ros1:.2f} (target <= 1.2; run by run: {each})")
    print(f"1-min load average: {load:.2f} at start, {os.getloadavg()[0]:.2f} at end (2 cores)")
    print("logs: " + ", ".join(r["logs"] for name in PARTS[1:] for r in runs[name]))


if __name__ == "__main__":
    main()
