"""The uvs command: demo run folder, reproducibility, experiments, and bad input (exit 2)."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import pytest

from uvs.cli.main import main


def _run_dirs(out: Path) -> list[Path]:
    return sorted(out.glob("demo-seed*")) if out.exists() else []


def test_demo_writes_run_folder(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["demo", "--world", "geometric", "--seed", "1", "--out", str(tmp_path)]) == 0
    (run,) = _run_dirs(tmp_path)
    summary = json.loads((run / "summary.json").read_text())
    assert summary["success"] is True and isinstance(summary["steps"], int)
    assert summary["final_error_px"] <= 1.0
    steps = [json.loads(line) for line in (run / "steps.jsonl").read_text().splitlines()]
    assert len(steps) == summary["steps"]
    assert steps[-1]["image_error"] == pytest.approx(summary["final_error_px"])
    for name in ("error.png", "camera_0.png", "camera_1.png"):
        assert (run / name).stat().st_size > 1000
    printed = capsys.readouterr().out
    assert printed.count("\nstep ") + printed.startswith("step ") == summary["steps"]


def test_same_seed_same_run(tmp_path: Path) -> None:
    logs = []
    for out in (tmp_path / "a", tmp_path / "b"):
        main(["demo", "--world", "geometric", "--seed", "5", "--out", str(out)])
        (run,) = _run_dirs(out)
        logs.append((run / "steps.jsonl").read_text())
    assert logs[0] == logs[1]
    main(["demo", "--world", "geometric", "--seed", "6", "--out", str(tmp_path / "c")])
    (other,) = _run_dirs(tmp_path / "c")
    assert (other / "steps.jsonl").read_text() != logs[0]


def test_demo_given_target(tmp_path: Path) -> None:
    target = [300.0, 250.0, 290.0, 250.0]
    main(
        [
            "demo",
            "--world",
            "geometric",
            "--seed",
            "0",
            "--out",
            str(tmp_path),
            "--target",
            *map(str, target),
        ]
    )
    (run,) = _run_dirs(tmp_path)
    assert json.loads((run / "summary.json").read_text())["goal"] == target


@pytest.mark.parametrize(
    ("args", "name"),
    [
        (["--alpha", "0"], "alpha"),
        (["--alpha", "1.5"], "alpha"),
        (["--solver", "magic"], "solver"),
        (["--trajectory", "spiral"], "trajectory"),
        (["--step-duration", "0"], "step_duration"),
        (["--max-joint-speed", "0"], "max_joint_speed"),
        (["--waypoints", "1"], "waypoints"),
        (["--target", "nan", "240", "320", "240"], "target"),
        (["--target", "inf", "240", "320", "240"], "target"),
        (["--target", "320", "240"], "target"),
        (["--target", "320", "900", "320", "240"], "target"),
        (["--target", "-5", "240", "320", "240"], "target"),
    ],
)
def test_bad_input_exits_2_before_anything_moves(
    tmp_path: Path, capsys: pytest.CaptureFixture, args: list[str], name: str
) -> None:
    assert main(["demo", "--world", "geometric", "--out", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and name in err[0]
    assert _run_dirs(tmp_path) == []  # no run started


def test_every_bad_field_reported_at_once(capsys: pytest.CaptureFixture, tmp_path: Path) -> None:
    argv = ["demo", "--world", "geometric", "--out", str(tmp_path), "--alpha", "0", "--solver", "x"]
    argv += ["--max-steps", "0"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert all(name in err for name in ("alpha", "solver", "max_steps"))


def test_experiment_json_rows(capsys: pytest.CaptureFixture) -> None:
    assert main(["experiment", "cameras", "--episodes", "3", "--seed", "2", "--json"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["sensing"] for r in rows] == [
        "1 camera (u,v)",
        "1 RGB-D camera (u,v,z)",
        "2 cameras (u,v)x2",
        "pinhole + CCD (u,v)x2",
        "perfect 3-D (x,y,z), UVS",
        "perfect 3-D (x,y,z), true Jacobian",
    ]
    assert all(r["episodes"] == 3 and 0 <= r["success"] <= 1 for r in rows)


def test_experiment_table_and_bad_episodes(capsys: pytest.CaptureFixture) -> None:
    assert main(["experiment", "model", "--episodes", "2"]) == 0
    table = capsys.readouterr().out
    assert "model-based" in table and "steps_ratio" in table
    assert all(arm in table for arm in ("wam7", "ur5e", "panda", "gen3"))  # a row per arm
    assert main(["experiment", "alpha", "--episodes", "0"]) == 2


# Runs whose video no test looks at go without it (~30 % of a MuJoCo demo's CPU); the main job's
# test checks the video.
NO_VIDEO = ("--set", "recording.video=false")


def _uvs(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    uvs = Path(sys.executable).with_name("uvs")
    return subprocess.run(
        [str(uvs), *args], capture_output=True, text=True, timeout=timeout, check=False
    )


@pytest.mark.slow
def test_main_job_on_the_mujoco_wam_with_real_tracking(tmp_path: Path) -> None:
    """The README's main command: rendered RGB-D frames -> tracker -> servo, headless."""
    done = _uvs("demo", "--headless", "--seed", "0", "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    assert "reached" in done.stdout and "run folder" in done.stdout
    (run,) = _run_dirs(tmp_path)
    summary = json.loads((run / "summary.json").read_text())
    assert summary["world"] == "mujoco" and summary["tracker"] == "esm" and summary["depth"]
    assert summary["final_error_px"] <= 1.0 and summary["final_depth_error_m"] <= 0.005
    assert summary["true_final_error_px"] <= 2.0  # where the tracked point really is
    for name in ("run.mp4", "run.gif", "error.png", "joints.png", "condition.png"):
        assert (run / name).stat().st_size > 1000, name
    steps = [json.loads(line) for line in (run / "steps.jsonl").read_text().splitlines()]
    assert len(steps) == summary["steps"] and len(steps[0]["y"]) == 3  # u, v, depth


@pytest.mark.slow
def test_lost_tracker_ends_the_run_with_a_reason_not_a_trace(tmp_path: Path) -> None:
    """A pole sweeps across the whole view mid-run and hides the tracked face, and the servo does
    not wait for it to come back: the run ends with the tracker's loss."""
    done = _uvs(
        "demo", "--headless", "--scene", "3dof-near-occluded", "--set", "servo.lost_wait=0",
        *NO_VIDEO, "--out", str(tmp_path),
    )  # fmt: skip
    assert done.returncode == 1 and "Traceback" not in done.stderr
    (run,) = _run_dirs(tmp_path)
    summary = json.loads((run / "summary.json").read_text())
    assert summary["success"] is False and "features lost" in summary["reason"]


def test_unknown_tracker_exits_2_before_anything_moves(tmp_path: Path, capsys) -> None:
    assert main(["demo", "--headless", "--tracker", "nope", "--out", str(tmp_path)]) == 2
    assert "tracker" in capsys.readouterr().err and _run_dirs(tmp_path) == []


def _subparsers(parser: argparse.ArgumentParser, name: str = "uvs"):
    """Every (name, parser) below ``parser``, itself included."""
    yield name, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub_name, sub in action.choices.items():
                yield from _subparsers(sub, f"{name} {sub_name}")


def test_every_command_explains_itself() -> None:
    """Help on every option, defaults shown, an example epilog on every subcommand, and joints
    numbered from 1 wherever a flag takes them."""
    from uvs.cli.main import COMMANDS, build_parser

    for command in COMMANDS:
        parser = build_parser([command])
        for name, sub in _subparsers(parser):
            if name.split()[1:2] != [command]:  # the others are listed, not registered
                continue
            assert sub.epilog and "examples:" in sub.epilog, name
            text = sub.format_help()
            for action in sub._actions:
                if action.help in (None, "") and not isinstance(action, argparse._SubParsersAction):
                    raise AssertionError(f"{name} {action.option_strings}: no help text")
                shows_default = action.default in (None, False, argparse.SUPPRESS) or (
                    action.help and "default" in action.help
                )
                assert shows_default or "(default:" in text, (name, action.dest)
            assert "0-based" not in text, name


@pytest.mark.slow
def test_main_job_on_the_4dof_wam(tmp_path: Path) -> None:
    """``uvs demo --robot wam4``: the same task (J1, J2, J4) on the 4-DOF WAM in MuJoCo,
    rendered frames and tracking included."""
    done = _uvs("demo", "--robot", "wam4", "--headless", *NO_VIDEO, "--out", str(tmp_path))
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    (run,) = _run_dirs(tmp_path)
    summary = json.loads((run / "summary.json").read_text())
    assert summary["config"]["arm"]["robot"] == "wam4" and summary["true_final_error_px"] <= 2.0
    steps = [json.loads(line) for line in (run / "steps.jsonl").read_text().splitlines()]
    assert all(len(s["q"]) == 3 for s in steps)


def test_a_run_that_raises_ends_as_a_fault_with_its_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture, monkeypatch: pytest.MonkeyPatch
) -> None:
    from uvs.errors import Fault

    def fails(*_args: object, **_kwargs: object) -> None:
        raise Fault("joint states stopped")

    monkeypatch.setattr("uvs.runs.record.record", fails)
    assert main(["demo", "--world", "geometric", "--out", str(tmp_path)]) == 1
    (run,) = _run_dirs(tmp_path)
    summary = json.loads((run / "summary.json").read_text())
    assert summary["outcome"] == "fault" and "joint states stopped" in summary["reason"]
    assert "FAILED (Fault: joint states stopped)" in capsys.readouterr().out
