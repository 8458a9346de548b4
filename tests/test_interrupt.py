"""An interrupt is an outcome: SIGINT or SIGTERM during a run stops the arm, ends the run as
``stopped`` (reason ``interrupted``) with its folder written, and exits 130 with one line; a
second one exits at once, the arm stopped. Real processes are signalled; nothing here depends
on the machine's speed (every wait is for something the process wrote, with a long timeout)."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from uvs.cli.interrupt import AGAIN, INTERRUPTED, NOTICE, stopping_on_signals
from uvs.runs.build import build
from uvs.runs.config import RunConfig

WAIT = 600.0  # s for the demo to reach its first steps (MuJoCo rendering beside busy processes)
# The signals come once a run has its first step: a short exploration gets it there sooner (one
# motion per joint, forward differences); the demo on the 2-joint scene.
SHORT = ["--set", "jacobian.order=forward"]


def start(argv: list[str], stdout: Path, session: bool = False) -> subprocess.Popen:
    """``uvs argv``, its stdout to a file (read while it runs), its stderr piped; with
    ``session`` in a session of its own, as a terminal starts it (its process group signalled
    by Ctrl-C)."""
    with stdout.open("w") as file:  # the child keeps its own copy
        return subprocess.Popen(
            [sys.executable, "-m", "uvs.cli.main", *argv],
            stdout=file,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=session,
        )


def demo(out: Path, stdout: Path) -> subprocess.Popen:
    return start(["demo", "--headless", "--scene", "2dof", *SHORT, "--out", str(out)], stdout)


def wait_for(what: str, found, process: subprocess.Popen, poll: float = 0.2) -> None:
    end = time.monotonic() + WAIT
    while not found():
        assert process.poll() is None, f"uvs exited ({process.returncode}) before {what}"
        assert time.monotonic() < end, f"no {what} after {WAIT:g} s"
        time.sleep(poll)


def first_steps(out: Path, process: subprocess.Popen) -> Path:
    """The run folder, once its step log has a step."""

    def steps() -> list[Path]:
        return [p for p in out.glob("*/steps.jsonl") if p.read_text().count("\n") >= 1]

    wait_for("step in steps.jsonl", steps, process)
    return steps()[0].parent


def ended(process: subprocess.Popen) -> list[str]:
    """The lines the process wrote on stderr, once it has exited."""
    _, err = process.communicate(timeout=WAIT)
    return err.splitlines()


def decoded_frames(path: Path) -> int:
    import av

    with av.open(str(path)) as container:
        return sum(1 for _ in container.decode(video=0))


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_ends_the_demo_as_stopped_and_keeps_its_run(tmp_path: Path, sig: int) -> None:
    out = tmp_path / "runs"
    process = demo(out, tmp_path / "stdout.txt")
    folder = first_steps(out, process)
    process.send_signal(sig)
    err = ended(process)
    assert process.returncode == 130
    assert len(err) == 1, err
    assert err[0].startswith(f"uvs demo: interrupted ({signal.Signals(sig).name})"), err
    assert str(folder) in err[0]
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["outcome"] == "stopped"
    assert summary["reason"].endswith(f": {INTERRUPTED}")
    steps = (folder / "steps.jsonl").read_text().splitlines()
    assert len(steps) >= 1 and summary["steps"] == max(json.loads(s)["step"] for s in steps)
    assert decoded_frames(folder / "run.mp4") > 0
    stdout = (tmp_path / "stdout.txt").read_text()
    assert NOTICE.decode() in stdout
    assert f"stopped: {INTERRUPTED} in {summary['steps']} steps" in stdout


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("rosmaster") is None, reason="no ROS 1 (rosmaster)")
def test_sigterm_ends_ros_up_after_its_uvs_node_recorded_the_run(tmp_path: Path) -> None:
    """``uvs ros up`` interrupts its UVS node first, which records its run as the demo does."""
    out = tmp_path / "runs"
    argv = ["ros", "up", "--port", "0", "--ros-home", str(tmp_path / "home"), "--out", str(out)]
    argv += SHORT
    process = start(argv, tmp_path / "stdout.txt")
    folder = first_steps(out, process)
    process.send_signal(signal.SIGTERM)
    err = ended(process)
    assert process.returncode == 130
    assert err == ["uvs ros up: interrupted: the UVS node stopped the arm and recorded its run "
                   "(its folder above)"]  # fmt: skip
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["outcome"] == "stopped" and summary["reason"].endswith(f": {INTERRUPTED}")
    assert decoded_frames(folder / "run.mp4") > 0
    stdout = (tmp_path / "stdout.txt").read_text()
    assert f"uvs ros servo: interrupted (SIGINT): the arm stopped, the run is in {folder}" in stdout


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("rclpy") is None, reason="no ROS 2 (rclpy)")
def test_ctrl_c_ends_ros2_up_with_its_run_recorded(tmp_path: Path) -> None:
    """``uvs ros2 up`` runs its UVS node in the process itself, the sim in a child of the same
    session: Ctrl-C (SIGINT to the terminal's process group) ends the run on the running sim."""
    out = tmp_path / "runs"
    argv = ["-q", "ros2", "up", "--logs", str(tmp_path / "sim.log"), "--out", str(out), *SHORT]
    process = start(argv, tmp_path / "stdout.txt", session=True)
    folder = first_steps(out, process)
    os.killpg(process.pid, signal.SIGINT)
    err = ended(process)
    assert process.returncode == 130
    assert (
        err[-1] == f"uvs ros2 servo: interrupted (SIGINT): the arm stopped, the run is in {folder}"
    )
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["outcome"] == "stopped" and summary["reason"].endswith(f": {INTERRUPTED}")
    assert decoded_frames(folder / "run.mp4") > 0


@pytest.mark.slow
def test_a_second_interrupt_exits_at_once(tmp_path: Path) -> None:
    out, stdout = tmp_path / "runs", tmp_path / "stdout.txt"
    process = demo(out, stdout)
    first_steps(out, process)
    process.send_signal(signal.SIGINT)
    wait_for(
        "notice of the first interrupt", lambda: NOTICE.decode() in stdout.read_text(), process
    )
    process.send_signal(signal.SIGINT)
    err = ended(process)
    assert process.returncode == 130
    assert err == [f"uvs: {AGAIN}"]
    assert "reached" not in stdout.read_text() and "run folder:" not in stdout.read_text()


class Interrupter:
    """An observer that signals this process ``count`` times after step ``at``."""

    def __init__(self, at: int, count: int):
        self.at, self.count, self.steps = at, count, 0

    def on_step(self, record) -> None:
        self.steps = record.step
        if record.step == self.at and record.phase == "waypoint":
            for _ in range(self.count):
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.05)  # the handler runs between the two (in this thread)


def geometric_run():
    return build(RunConfig(world="geometric", seed=3, servo={"max_steps": 50}))


def still(arm, clock) -> bool:
    """Whether the arm holds still for a simulated second."""
    q = arm.joint_positions()
    clock.sleep(1.0)
    return bool(np.allclose(arm.joint_positions(), q, atol=1e-12))


def test_the_first_interrupt_stops_the_loop_with_the_arm_stopped() -> None:
    before = signal.getsignal(signal.SIGINT)
    with geometric_run() as run, stopping_on_signals(run.stop) as received:
        watcher = Interrupter(at=3, count=1)
        result = run.execute([watcher])
        assert received.signal == "SIGINT"
        assert result.servo.outcome.value == "stopped"
        assert result.reason == f"stopped: {INTERRUPTED}"
        assert result.servo.steps in (3, 4)  # a velocity step in progress ends early
        assert still(run.arm, run.clock)
    assert signal.getsignal(signal.SIGINT) is before  # restored


def test_a_second_interrupt_raises_through_the_loop_with_the_arm_stopped() -> None:
    with geometric_run() as run:
        with stopping_on_signals(run.stop), pytest.raises(KeyboardInterrupt, match="again"):
            run.execute([Interrupter(at=3, count=2)])
        assert still(run.arm, run.clock)
