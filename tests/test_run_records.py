"""What a run's records say ran: the command sent beside the one asked for (steps.jsonl), and the
version, commit, start time and resolved configuration (summary.json)."""

from __future__ import annotations

import json
import subprocess
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pytest

import uvs
from uvs.control.records import StepLog
from uvs.control.servo import Servo, ServoConfig
from uvs.interface.recorder import read_steps
from uvs.runs import provenance
from uvs.runs.build import build
from uvs.runs.config import RunConfig
from uvs.runs.record import record
from uvs.sim.geometric import GeometricWorld
from uvs.sim.scenes import scene

REPO = Path(__file__).resolve().parents[1]


def _world(seed: int = 3) -> GeometricWorld:
    return GeometricWorld.build(
        scene("3dof"), cameras=2, pixel_noise=0.5, rng=np.random.default_rng(seed)
    )


def test_velocity_steps_record_the_clipped_command_the_supervisor_sent():
    world = _world()
    goal = world.sample_target(np.random.default_rng(2))[1]
    speed, T = 0.05, 0.3  # rad/s: far below what the first steps ask (|dq| / T)
    config = ServoConfig(mode="velocity", max_joint_speed=speed, step_duration=T, max_steps=8)
    log = StepLog()
    servo = Servo(world.arm, world.sensor, world.layout, config, [log])
    servo.run(goal)
    moved = [r for r in log.records if r.phase in ("waypoint", "convergence")]
    sent = [c.value for c in servo.arm.commands if c.kind == "velocity"]
    assert len(moved) == len(sent) == 8
    clipped = 0
    for r, passed in zip(moved, sent, strict=True):
        np.testing.assert_array_equal(r.qdot_sent, passed)  # what reached the driver
        np.testing.assert_allclose(r.dq_sent, r.qdot_sent * T)
        asked = r.dq / T
        if np.linalg.norm(asked) > speed:  # the clip must happen: the asked one, rescaled
            clipped += 1
            np.testing.assert_allclose(r.qdot_sent, asked * speed / np.linalg.norm(asked))
            assert np.linalg.norm(r.dq_sent) < np.linalg.norm(r.dq)
        else:
            np.testing.assert_allclose(r.qdot_sent, asked)
    assert clipped >= 4
    assert np.all(np.abs(np.stack(sent)) <= world.arm.limits.velocity)


def test_position_steps_record_the_target_sent_and_the_step_clip():
    world = _world()
    goal = world.sample_target(np.random.default_rng(2))[1]
    limit = 0.02  # rad: below what the first steps ask
    config = ServoConfig(mode="position", max_joint_step=limit, max_steps=6)
    log = StepLog()
    start = world.arm.joint_positions()  # the exploration returns here
    servo = Servo(world.arm, world.sensor, world.layout, config, [log])
    servo.run(goal)
    targets = [c.value for c in servo.arm.commands if c.kind == "move"][-6:]  # after exploring
    q_before = [start] + [r.q for r in log.records[:-1]]
    clipped = 0
    for r, target, q in zip(log.records, targets, q_before, strict=True):
        assert r.qdot_sent is None
        np.testing.assert_allclose(r.dq_sent, target - q, atol=1e-12)
        if np.linalg.norm(r.dq_requested) > limit:
            clipped += 1
            rescaled = r.dq_requested * limit / np.linalg.norm(r.dq_requested)
            np.testing.assert_allclose(r.dq_sent, rescaled, atol=1e-12)
    assert clipped >= 3


def test_the_summary_says_what_ran_and_the_step_log_what_was_sent(tmp_path: Path):
    config = RunConfig.model_validate(
        {"world": "geometric", "servo": {"max_steps": 5}, "recording": {"out": str(tmp_path)}}
    )
    assert config.arm.active_joints is None and config.cameras.count is None  # defaults
    before = datetime.now(UTC)
    with build(config) as run:
        summary = record(run, tmp_path)
        joints = [j + 1 for j in run.arm.active_joints]
    after = datetime.now(UTC)
    written = json.loads((tmp_path / "summary.json").read_text())
    assert written["uvs_version"] == uvs.__version__ == summary["uvs_version"]
    log = subprocess.run(  # HEAD, and the commits before it (others may commit meanwhile)
        ["git", "log", "-n", "50", "--format=%H"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=10,
    )
    if log.returncode == 0:  # run from the checkout
        assert written["commit"] in log.stdout.split()
        assert isinstance(written["commit_dirty"], bool)
    started = datetime.fromisoformat(written["started_at"])
    assert started.utcoffset().total_seconds() == 0 and before <= started <= after
    resolved = written["config"]
    assert resolved["arm"]["active_joints"] == joints == [j + 1 for j in scene("3dof-near").active]
    assert resolved["arm"]["start"] == list(scene("3dof-near").start)
    assert (resolved["cameras"]["count"], resolved["cameras"]["depth"]) == (2, False)
    again = RunConfig.model_validate(resolved)  # what --config would read: the same run
    assert again.servo_scene() == config.servo_scene()
    steps = read_steps(tmp_path / "steps.jsonl")
    assert len(steps) == summary["steps"] == 5
    for step in steps:
        qdot = np.array(step["qdot_sent"])
        np.testing.assert_allclose(step["dq_sent"], qdot * config.servo.step_duration)
        assert len(step["dq_requested"]) == len(step["dq_sent"]) == len(joints)


def test_without_git_the_commit_is_absent_and_nothing_fails(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("PATH", "")  # no git to run
    found = provenance.provenance()
    assert found["uvs_version"] == uvs.__version__
    assert "commit_dirty" not in found
    assert found.get("commit") == provenance._installed_commit()  # only what pip recorded


def test_the_summary_has_the_live_features_frame_report(tmp_path: Path):
    """A feature source with a ``report()`` (uvs.features.live: frames received, tracked,
    skipped, lag) has it in summary.json."""
    frames = {"frames_received": 9, "frames_tracked": 8, "frames_skipped": 1}

    class Reporting:
        def __init__(self, source):
            self.source, self.size = source, source.size

        def measure(self) -> np.ndarray:
            return self.source.measure()

        def report(self) -> dict:
            return frames

    config = RunConfig.model_validate({"world": "geometric", "servo": {"max_steps": 2}})
    with build(config) as run:
        run.source = Reporting(run.source)
        summary = record(run, tmp_path)
    assert summary["frames"] == frames
    assert json.loads((tmp_path / "summary.json").read_text())["frames"] == frames
