"""Issue 23's measurement: ``uvs ros2 servo`` against the simulated ros2_control lab
(``uvs ros2 sim``), on the UR5e, Panda and Gen3 presets, idle and beside CPU hogs, judged from the
lab's ground truth.

Run: .venv/bin/python bench/ros2_lab.py [--robots ur5e panda gen3] [--runs 20] [--first-seed 0]
     [--load 0 2] [--controller trajectory] [--image-qos best_effort] [--loss-after 3] [--out DIR]
Quick check: .venv/bin/python bench/ros2_lab.py --robots ur5e --runs 2 --load 0
The table of runs already made (several runs.jsonl, e.g. of runs split by --first-seed):
     .venv/bin/python bench/ros2_lab.py --table DIR1/runs.jsonl DIR2/runs.jsonl

Each run starts the lab and the servo as two processes (as ``uvs ros2 up`` does) in a private
ROS domain on loopback: ``uvs ros2 sim --robot R --seed S --active-controller C --image-qos Q
--real-time`` (``--pace real-time``, the default: wall-clock pace, as a lab's arm does not wait
for its clients; a loaded machine makes the lab itself drop frames) or ``--sim-time``
(``--pace sim-time``: every frame, on the lab's /clock, the servo with ``--sim-time``; times are
then simulated seconds) and ``uvs ros2 servo --robot R --seed S --set ros2.controller=C --out
DIR`` (the lab's latched pick is the task). This
process listens to the lab's ``joint_states`` (the simulated arm's true state) and the colour
camera_info (each frame's stamp). Per (robot, load), ``--runs`` reaches (seeds ``--first-seed`` on)
and ``--runs`` camera-loss runs (the same seeds):

- reach: success (the servo's summary), the true final error (px: the tool point the pick tracks
  projected from the last true joint state, against the pick's goal, as ``uvs ros2 up``'s
  ``true_final_error_px``), whether it never ended farther from the goal than it started (true
  errors), the frames the servo tracked / received (its summary's ``frames`` report; "-" when
  it has none, e.g. the servo stopped before the run started);
- camera loss: ``--loss-after`` s after the arm first moves, the lab's camera is unplugged
  (std_msgs/Bool False on ``/uvs_sim/camera_enabled``); the stop time is from the last frame's
  stamp to the first true joint state from which the arm stays below 0.01 rad/s (the goal: within
  ``safety.stale_after`` + one control period, 1/50 s).

Every run's record goes to ``DIR/runs.jsonl`` as it ends; the logs of the two processes and the
run folders stay in ``DIR`` (a camera loss's true states around it in its ``stop.json``).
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
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from cpu_load import cpu_hogs

ROBOTS = ("ur5e", "panda", "gen3")
MOVING = 0.02  # rad/s: the arm moves
STOPPED = 0.01  # rad/s: the arm is at zero velocity
CONTROL_PERIOD = 1 / 50  # s: Ros2Arm's default rate
START_TIMEOUT = 120.0  # s for the lab's first joint state and frame
OWN_TOPICS = {"/rosout", "/parameter_events"}  # every node's


@dataclass
class Record:
    robot: str
    load: int
    kind: str  # "reach" or "loss"
    seed: int
    success: bool | None = None
    outcome: str = "?"
    reason: str = ""
    foreign_states: int = 0  # another graph's joint states heard (a shared domain: void)
    start_px: float | None = None
    true_final_px: float | None = None
    tracked: int | None = None
    received: int | None = None
    lag_max_s: float | None = None  # from a frame's stamp to its tracked features
    stop_s: float | None = None
    stale_after: float | None = None
    max_frame_gap_s: float | None = None  # between the lab's frames while the servo ran
    load_average: float = 0.0  # the machine's 1-minute load at the run's end
    wall_s: float = 0.0


class Truth:
    """The lab's ground truth, heard on the graph: true joint states (stamp, positions in the
    controllers' order, max |velocity|) and frame stamps; the true image error of a state."""

    def __init__(self, node, robot: str, seed: int):
        from sensor_msgs.msg import CameraInfo, JointState

        from uvs.robots import ActiveSubset
        from uvs.ros2.camera import COLOR_INFO, NAMESPACE, seconds
        from uvs.ros2.node import lab_controllers
        from uvs.runs.build import auto_task, demo_world
        from uvs.sim.geometric import PointSensor

        world, _ = demo_world(seed, robot)
        task, tool_point = auto_task(world, seed)
        scene = world.scene
        every = ActiveSubset(scene.robot(), range(scene.robot().dof), marker=tool_point)
        self._truth = PointSensor(
            world.arm,
            world.sensor.cameras,
            point=every.marker_position,
            depth=world.layout.has_depth,
        )
        self._goal, self._layout = task.goal, world.layout
        self._names = list(lab_controllers(robot, None, {}).joint_names)
        self._seconds = seconds
        self.states: list[tuple[float, np.ndarray, float]] = []
        self.frames: list[float] = []
        self.foreign = 0  # joint states of other arms
        self.lock = threading.Lock()
        node.create_subscription(JointState, "/joint_states", self._on_state, 100)
        node.create_subscription(CameraInfo, f"{NAMESPACE}/{COLOR_INFO}", self._on_info, 100)

    def _on_state(self, msg) -> None:
        index = {n: i for i, n in enumerate(msg.name)}
        if not all(n in index for n in self._names):
            self.foreign += 1  # another graph's arm in this domain
            return
        order = [index[n] for n in self._names]
        q = np.asarray(msg.position)[order]
        speed = float(np.max(np.abs(np.asarray(msg.velocity)))) if len(msg.velocity) else 0.0
        with self.lock:
            self.states.append((self._seconds(msg.header.stamp), q, speed))

    def _on_info(self, msg) -> None:
        with self.lock:
            self.frames.append(self._seconds(msg.header.stamp))

    def error(self, q: np.ndarray) -> float:
        """The true image error (px) of the pick's point at joint positions ``q``."""
        return float(self._layout.image_error(self._goal - self._truth.true_features(q)))

    def max_frame_gap(self, since: float) -> float | None:
        """The longest gap (s) between frames stamped from ``since`` on."""
        with self.lock:
            stamps = [t for t in self.frames if t >= since]
        return float(np.max(np.diff(stamps))) if len(stamps) > 1 else None

    def moving_since(self) -> float | None:
        with self.lock:
            return next((t for t, _, v in self.states if v > MOVING), None)

    def stop_time(self) -> float | None:
        """From the last frame's stamp to the first state from which the arm stays stopped
        (None: no frame, or it never stopped)."""
        with self.lock:
            if not self.frames:
                return None
            last = self.frames[-1]
            after = [(t, v) for t, _, v in self.states if t > last]
        stopped = None
        for t, v in after:
            if v > STOPPED:
                stopped = None
            elif stopped is None:
                stopped = t
        return None if stopped is None else stopped - last

    def around_loss(self, before: float = 0.5) -> dict:
        """The last frame's stamp and the true states' (stamp, max |velocity|) from ``before``
        s before it on: what :meth:`stop_time` judged."""
        with self.lock:
            last = self.frames[-1] if self.frames else None
            states = [(t, v) for t, _, v in self.states if last is None or t >= last - before]
        return {"last_frame": last, "states": states}


def wait(condition, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            return False
        time.sleep(0.05)
    return True


def quiet_graph(tries: int = 5):
    """A graph in a private ROS domain where no other node's topics are heard within 1 s (tests
    or benches beside this one pick random domains too)."""
    from uvs.ros2.env import Graph, private_domain

    for _ in range(tries):
        domain = private_domain()
        graph = Graph(domain)
        node = graph.node("uvs_bench_truth")
        time.sleep(1.0)
        heard = {t for t, _ in node.get_topic_names_and_types()} - OWN_TOPICS
        if not heard:
            return graph, node, domain
        graph.close()
    raise SystemExit(f"no quiet ROS domain in {tries} tries")


def frames_report(summary: dict) -> tuple[int | None, int | None, float | None]:
    """(tracked, received, the longest lag from a frame's stamp to its tracking) from the
    servo's summary (its live features' ``frames`` report), if it has one."""
    report = summary.get("frames") or {}
    return report.get("frames_tracked"), report.get("frames_received"), report.get("lag_max")


def one_run(args: argparse.Namespace, robot: str, load: int, kind: str, seed: int) -> Record:
    from std_msgs.msg import Bool

    from uvs.cli.ros2 import stop
    from uvs.ros2.env import loopback_environment
    from uvs.ros2.sim import CAMERA_SWITCH_TOPIC

    record = Record(robot, load, kind, seed)
    home = args.out / f"{robot}-load{load}-{kind}-seed{seed}"
    home.mkdir(parents=True, exist_ok=True)
    graph, node, domain = quiet_graph()
    started = time.monotonic()
    env = {**os.environ, **loopback_environment(domain)}
    env.pop("ROS_LOCALHOST_ONLY", None)
    ros2 = [sys.executable, "-m", "uvs.cli.ros2"]
    pace = ["--real-time"] if args.pace == "real-time" else ["--sim-time"]
    lab = [*ros2, "sim", "--robot", robot, "--seed", str(seed), *pace]
    lab += ["--active-controller", args.controller, "--image-qos", args.image_qos]
    servo = [*ros2, "servo", "--robot", robot, "--seed", str(seed), "--domain", str(domain)]
    servo += ["--set", f"ros2.controller={args.controller}", "--out", str(home / "runs")]
    servo += [] if args.pace == "real-time" else ["--sim-time"]
    with graph:
        truth = Truth(node, robot, seed)
        switch = node.create_publisher(Bool, CAMERA_SWITCH_TOPIC, 10)
        with (home / "sim.log").open("w") as log:
            sim = subprocess.Popen(lab, env=env, stdout=log, stderr=subprocess.STDOUT)
        client = None
        try:
            if not wait(lambda: truth.states and truth.frames, START_TIMEOUT):
                record.reason = f"the lab did not start within {START_TIMEOUT:g} s (sim.log)"
                return record
            record.start_px, servo_started = truth.error(truth.states[-1][1]), truth.frames[-1]
            with (home / "servo.log").open("w") as log:
                client = subprocess.Popen(servo, env=env, stdout=log, stderr=subprocess.STDOUT)
            if kind == "loss":

                def ended() -> bool:
                    return client.poll() is not None

                wait(lambda: ended() or truth.moving_since() is not None, args.timeout)
                if ended() or wait(ended, args.loss_after):
                    record.reason = "the servo ended before the camera loss"
                else:
                    switch.publish(Bool(data=False))
            try:
                client.wait(timeout=args.timeout)
            except subprocess.TimeoutExpired:
                record.reason = f"the servo did not end within {args.timeout:g} s"
            time.sleep(1.0)  # the arm's last states after the servo ended
        finally:
            if client is not None:
                stop(client)
            stop(sim)
        with truth.lock:
            record.true_final_px = truth.error(truth.states[-1][1])
            record.foreign_states = truth.foreign
        if kind == "reach":
            record.max_frame_gap_s = truth.max_frame_gap(servo_started)
        if kind == "loss" and not record.reason:
            record.stop_s = truth.stop_time()
            (home / "stop.json").write_text(json.dumps(truth.around_loss()))
    folders = list((home / "runs").glob("*/summary.json"))
    if folders:
        summary = json.loads(folders[0].read_text())
        record.success, record.outcome = summary["success"], summary["outcome"]
        record.reason = record.reason or summary.get("reason") or ""
        record.tracked, record.received, record.lag_max_s = frames_report(summary)
        record.stale_after = summary["config"]["safety"]["stale_after"]
    elif not record.reason:
        record.reason = f"no run folder (servo.log: {tail(home / 'servo.log')})"
    record.wall_s, record.load_average = time.monotonic() - started, os.getloadavg()[0]
    return record


def tail(path: Path, lines: int = 3) -> str:
    return " | ".join(path.read_text(errors="replace").strip().splitlines()[-lines:])


def row(records: list[Record]) -> list[str]:
    reaches = [r for r in records if r.kind == "reach"]
    losses = [r for r in records if r.kind == "loss"]
    errors = [r.true_final_px for r in reaches if r.true_final_px is not None]
    farther = [
        r.true_final_px <= r.start_px
        for r in reaches
        if r.true_final_px is not None and r.start_px is not None
    ]
    framed = [r for r in reaches if r.received]
    stops = [r.stop_s for r in losses if r.stop_s is not None]
    within = [r.stop_s <= r.stale_after + CONTROL_PERIOD for r in losses if r.stop_s is not None]
    cells = [
        f"{sum(bool(r.success) for r in reaches)}/{len(reaches)}",
        f"{statistics.median(errors):.2f} / {max(errors):.2f}" if errors else "-",
        f"{sum(farther)}/{len(farther)}" if farther else "-",
        f"{sum(r.tracked for r in framed)}/{sum(r.received for r in framed)}" if framed else "-",
        f"{statistics.median(stops):.2f} / {max(stops):.2f}" if stops else "-",
        f"{sum(within)}/{len(losses)}" if losses else "-",
        f"{statistics.median(r.load_average for r in records):.1f}",
    ]
    return cells


HEADER = [
    "robot",
    "load",
    "success",
    "true err px med/max",
    "never farther",
    "frames tracked/recv",
    "stop s med/max",
    "stop in limit",
    "load avg",
]


def table(records: list[Record], robots: list[str], loads: list[int]) -> str:
    rows = [HEADER]
    for robot in robots:
        for load in loads:
            mine = [r for r in records if r.robot == robot and r.load == load]
            if mine:
                rows.append([robot, str(load), *row(mine)])
    widths = [max(len(r[i]) for r in rows) for i in range(len(HEADER))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", choices=ROBOTS, default=list(ROBOTS))
    parser.add_argument("--runs", type=int, default=20, help="reaches (and camera losses) each")
    parser.add_argument("--first-seed", type=int, default=0, help="of the runs' seeds")
    parser.add_argument("--load", type=int, nargs="+", default=[0, 2], help="CPU hogs beside")
    parser.add_argument("--controller", choices=("trajectory", "velocity"), default="trajectory")
    parser.add_argument("--image-qos", choices=("reliable", "best_effort"), default="best_effort")
    parser.add_argument(
        "--pace",
        choices=("real-time", "sim-time"),
        default="real-time",
        help="the lab at wall-clock pace (dropping frames it cannot render in time), or on its "
        "own /clock with every frame (the servo on --sim-time, as uvs ros2 up)",
    )
    parser.add_argument("--loss-after", type=float, default=3.0, help="s after the arm moves")
    parser.add_argument("--timeout", type=float, default=300.0, help="s for one servo run")
    parser.add_argument("--out", type=Path, default=None, help="default: a temp folder")
    parser.add_argument(
        "--table", type=Path, nargs="+", help="print the table of these runs.jsonl, run nothing"
    )
    args = parser.parse_args()
    if args.table:
        lines = [line for path in args.table for line in path.read_text().splitlines()]
        report([Record(**json.loads(line)) for line in lines if line.strip()], args)
        return
    args.out = args.out or Path(tempfile.mkdtemp(prefix="uvs-bench-ros2-lab-"))
    args.out.mkdir(parents=True, exist_ok=True)
    plan = [
        (robot, load, kind, seed)
        for load in args.load
        for robot in args.robots
        for kind in ("reach", "loss")
        for seed in range(args.first_seed, args.first_seed + args.runs)
    ]
    records: list[Record] = []
    print(f"bench/ros2_lab.py: {len(plan)} runs, records in {args.out / 'runs.jsonl'}", flush=True)
    with (args.out / "runs.jsonl").open("a") as out, tqdm(plan, unit="run") as progress:
        for robot, load, kind, seed in progress:
            progress.set_description(f"{robot} load {load} {kind} seed {seed}")
            with cpu_hogs(load):
                record = one_run(args, robot, load, kind, seed)
            records.append(record)
            out.write(json.dumps(asdict(record)) + "\n")
            out.flush()
    report(records, args)


def report(records: list[Record], args: argparse.Namespace) -> None:
    """The table, then the failed reaches' reasons and the runs that shared their domain."""
    print(table(records, args.robots, args.load))
    failed = [r for r in records if not r.success and r.kind == "reach"]
    for r in failed:
        print(f"  {r.robot} load {r.load} seed {r.seed}: {r.outcome}: {r.reason[:160]}")
    for r in records:
        if r.foreign_states:
            print(f"  void: {r.robot} load {r.load} {r.kind} seed {r.seed} shared its domain")


if __name__ == "__main__":
    main()
