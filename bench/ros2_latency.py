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

ROS 1's wam_node stamps its messages with their simulated instants (behind the wall clock when
the simulation lags), so its latencies above are the simulation's lag, not the transport's.
Transport alone (parts "ROS 1 transport", "ROS 2 transport", in each repetition): a probe process
publishes what the simulations do (640x480 rgb8 and 16UC1 images at 30 Hz, a 7-joint JointState
at 100 Hz, on ``/uvs_probe/*``), each stamped with the wall clock as it is published, to this
process on each ROS (ROS 1: its own rosmaster; ROS 2: a private domain on loopback), nothing else
running; latency = arrival in the subscriber's callback - stamp (both subscribers keep the
newest message only).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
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
ROSES = PARTS[1:]
PROBE = "/uvs_probe"
PROBE_RATES = {"colour": 30.0, "depth": 30.0, "joint_states": 100.0}  # Hz
PROBE_TIMEOUT = 60.0  # s for the probe's first messages
WARM_UP = 1.0  # s of probe messages after the first ones, before the measurement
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


def ros_api(name: str) -> dict:
    """What the probe and its listener need of ROS ``name`` (in a process that speaks it):
    ``publisher(topic, kind)`` -> publish, ``subscribe(topic, kind, callback)``, ``stamp(s)``,
    ``seconds(stamp)``, the message kinds, ``image(array, encoding)`` and ``close()``."""
    if name == "ROS 1":
        from uvs.ros.env import import_ros

        rospy = import_ros("rospy")
        from sensor_msgs.msg import Image, JointState

        from uvs.ros.camera_topics import image_message

        rospy.init_node(f"uvs_probe_{os.getpid()}", disable_signals=True)
        return {
            "publisher": lambda t, k: rospy.Publisher(t, k, queue_size=10).publish,
            "subscribe": lambda t, k, cb: rospy.Subscriber(t, k, cb, queue_size=1, buff_size=2**24),
            "stamp": rospy.Time.from_sec,
            "seconds": lambda stamp: stamp.to_sec(),
            "Image": Image,
            "JointState": JointState,
            "image": lambda a, e: image_message(a, e, rospy.Time(), "probe"),
            "close": lambda: rospy.signal_shutdown("done"),
        }
    from rclpy.time import Time
    from sensor_msgs.msg import Image, JointState
    from std_msgs.msg import Header

    from uvs.ros2.camera import image_message
    from uvs.ros2.camera import seconds as stamp_seconds
    from uvs.ros2.env import Graph

    graph = Graph()  # the domain of ROS_DOMAIN_ID
    node = graph.node(f"uvs_probe_{os.getpid()}")
    return {
        "publisher": lambda t, k: node.create_publisher(k, t, 10).publish,
        "subscribe": lambda t, k, cb: node.create_subscription(k, t, cb, 1),
        "stamp": lambda s: Time(nanoseconds=round(s * 1e9)).to_msg(),
        "seconds": stamp_seconds,
        "Image": Image,
        "JointState": JointState,
        "image": lambda a, e: image_message(a, e, Header(frame_id="probe")),
        "close": graph.close,
    }


def probe(name: str, seconds: float) -> None:
    """Publish :data:`PROBE_RATES`' messages on ROS ``name`` for ``seconds``, each stamped with
    the wall clock as it is published."""
    ros = ros_api(name)
    rng = np.random.default_rng(0)
    messages = {
        "colour": ros["image"](rng.integers(0, 256, (480, 640, 3), np.uint8), "rgb8"),
        "depth": ros["image"](rng.integers(300, 3000, (480, 640), np.uint16), "16UC1"),
        "joint_states": ros["JointState"](
            name=[f"j{i}" for i in range(7)], position=[0.1] * 7, velocity=[0.0] * 7
        ),
    }
    kinds = {"colour": "Image", "depth": "Image", "joint_states": "JointState"}
    send = {t: ros["publisher"](f"{PROBE}/{t}", ros[kinds[t]]) for t in messages}
    start = time.monotonic()
    due = dict.fromkeys(messages, start)
    try:
        while time.monotonic() < start + seconds:
            for topic, rate in PROBE_RATES.items():
                if time.monotonic() >= due[topic]:
                    due[topic] += 1.0 / rate
                    msg = messages[topic]
                    msg.header.stamp = ros["stamp"](time.time())
                    send[topic](msg)
            time.sleep(max(0.0, min(due.values()) - time.monotonic()))
    except KeyboardInterrupt:  # the listener is done
        pass
    finally:
        ros["close"]()


def transport_part(name: str, seconds: float) -> dict:
    """ROS ``name``'s transport alone: :func:`probe` in a process of its own, this one listening."""
    home = Path(tempfile.mkdtemp(prefix="uvs-bench-probe-"))
    env = dict(os.environ)
    system = None
    if name == "ROS 1":
        from uvs.ros.launch import RosSystem, free_port, use_sim_time

        system = RosSystem("127.0.0.1", free_port(), home)
        system.start_master()
        use_sim_time(False, system.uri)  # stamps and arrivals on the wall clock
        env = system.env
        os.environ.update({k: env[k] for k in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOSTNAME")})
    else:
        from uvs.ros2.env import loopback_environment, private_domain

        env = {**env, **loopback_environment(private_domain())}
        env.pop("ROS_LOCALHOST_ONLY", None)
        os.environ.update(env)
    argv = [sys.executable, __file__, "--probe", name, "--seconds", str(seconds + 60.0)]
    with (home / "probe.log").open("w") as log:
        publisher = subprocess.Popen(argv, env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        ros = ros_api(name)
        stats: dict[str, TopicStats] = {}
        heard: set[str] = set()
        kinds = {"colour": "Image", "depth": "Image", "joint_states": "JointState"}
        for topic in PROBE_RATES:

            def arrived(msg, topic=topic) -> None:
                heard.add(topic)
                if topic in stats:
                    stats[topic].add(ros["seconds"](msg.header.stamp))

            ros["subscribe"](f"{PROBE}/{topic}", ros[kinds[topic]], arrived)
        deadline = time.monotonic() + PROBE_TIMEOUT
        while len(heard) < len(PROBE_RATES):
            if time.monotonic() > deadline:
                raise SystemExit(f"no probe messages within {PROBE_TIMEOUT} s; see {home}")
            time.sleep(0.1)
        time.sleep(WARM_UP)
        stats.update({topic: TopicStats(time.time) for topic in PROBE_RATES})
        topics = listen(stats, seconds)
        ros["close"]()
    finally:
        publisher.send_signal(signal.SIGINT)
        try:
            publisher.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            publisher.kill()
            publisher.wait()
        if system is not None:
            system.close()
    return {"transport": name, "topics": topics, "logs": str(home)}


def transport_table(parts: list[dict]) -> str:
    """Each transport's probe latencies (median / p90, ms) and rates, side by side."""
    width, rates = 18, ", ".join(f"{t} {r:g} Hz" for t, r in PROBE_RATES.items())
    lines = [f"transport alone (probe process: {rates}, stamped at publication)"]
    lines.append(f"{'':<40}" + "".join(f"{p['transport']:>{width}}" for p in parts))
    for topic in PROBE_RATES:
        for label, cell in (
            ("latency median / p90 (ms)", lambda s: f"{s['median']:.2f} / {s['p90']:.2f}"),
            ("rate (Hz)", lambda s: f"{s['rate']:.1f}"),
        ):
            cells = "".join(f"{cell(p['topics'][topic]):>{width}}" for p in parts)
            lines.append(f"{topic + ' ' + label:<40}" + cells)
    return "\n".join(lines)


def run_part(name: str, seconds: float, seed: int, stale_after: float) -> dict:
    if name == "in-process":
        return inprocess_part(seed, stale_after)
    if name.endswith(" transport"):
        return transport_part(name.removesuffix(" transport"), seconds)
    part = ros1_part if name == "ROS 1" else ros2_part
    return part(seconds, seed, stale_after)


def median(values: list[dict]) -> dict:
    """Each key's median over ``values`` (dicts of the same numbers)."""
    return {k: statistics.median(v[k] for v in values) for k in values[0]}


def median_topics(runs: list[dict]) -> dict:
    """Each topic's numbers, the median over ``runs``."""
    return {name: median([r["topics"][name] for r in runs]) for name in runs[0]["topics"]}


def combined(runs: list[dict]) -> dict:
    """One transport's runs as one part: every number the median over the runs."""

    topics = median_topics(runs)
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
    if "servo" in result:
        done = f"step overhead {result['servo']['overhead'] * 1e3:.1f} ms"
    else:
        done = f"colour latency {result['topics']['colour']['median']:.2f} ms"
    print(f"{name}: done, {done} (load {load:.2f})", flush=True)
    return result


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=5.0, help="per topic measurement")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--stale-after", type=float, default=STALE_AFTER, help="s")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each ROS part, alternating")
    transports = [f"{name} transport" for name in ROSES]
    parser.add_argument(
        "--part", choices=[*PARTS, *transports], default=None, help="only this part (JSON)"
    )
    parser.add_argument("--probe", choices=ROSES, default=None, help="be the probe publisher")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error(f"--repeat {args.repeat}: at least 1")
    if args.probe is not None:
        probe(args.probe, args.seconds)
        return
    if args.part is not None:
        result = run_part(args.part, args.seconds, args.seed, args.stale_after)
        print(RESULT + json.dumps(result), flush=True)
        return
    load = os.getloadavg()[0]
    runs: dict[str, list[dict]] = {name: [] for name in [*PARTS, *transports]}
    runs["in-process"].append(run_in_process("in-process", args))
    for _ in range(args.repeat):
        for name in [*ROSES, *transports]:
            runs[name].append(run_in_process(name, args))
    parts = [combined(runs[name]) for name in PARTS]
    print(table(parts))
    print(
        transport_table([{**r[0], "topics": median_topics(r)} for r in map(runs.get, transports)])
    )
    ros1, ros2 = (p["servo"]["overhead"] for p in parts[1:])
    each = ", ".join(
        f"{b['servo']['overhead'] / a['servo']['overhead']:.2f}"
        for a, b in zip(runs["ROS 1"], runs["ROS 2"], strict=True)
    )
    print(f"step overhead ROS 2 / ROS 1: {ros2 / ros1:.2f} (target <= 1.2; run by run: {each})")
    print(f"1-min load average: {load:.2f} at start, {os.getloadavg()[0]:.2f} at end (2 cores)")
    print("logs: " + ", ".join(r["logs"] for name in ROSES for r in runs[name]))


if __name__ == "__main__":
    main()
