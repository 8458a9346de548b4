"""Run configurations (TOML files, flags, ``--set``): one model, validated all at once before
anything moves."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from uvs.cli.main import main
from uvs.errors import ConfigError
from uvs.runs.config import RunConfig, load_config, parse_overrides


@pytest.mark.parametrize("name", ["wam_3dof", "wam_2dof", "wam_3dof_ros"])
def test_examples_are_valid(name: str) -> None:
    cfg = load_config(name)  # found by name: the shipped example
    scene = cfg.servo_scene()
    assert [j + 1 for j in scene.active] == cfg.arm.active_joints
    for (low, high), j in zip(scene.target_ranges, scene.active, strict=True):
        assert low <= scene.start[j] <= high


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "run.toml"
    path.write_text(text)
    return path


def test_every_bad_field_is_reported_at_once(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        """
world = "moon"
colour = "red"
[arm]
active_joints = [2, 2]
[servo]
alpha = 1.5
step_duration = "slow"
""",
    )
    with pytest.raises(ConfigError) as err:
        load_config(path)
    text = str(err.value)
    for name in ("world", "colour", "arm.active_joints", "servo.alpha", "servo.step_duration"):
        assert name in text, name
    assert len(err.value.problems) == 5


def test_arm_must_fit_the_robot(tmp_path: Path) -> None:
    path = _write(tmp_path, '[arm]\nrobot = "wam4"\nactive_joints = [1, 5]\n')
    with pytest.raises(ConfigError, match="4-DOF"):
        load_config(path)


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ('world = "ros"\n[cameras]\ncount = 2\n', "one camera"),
        ('world = "ros"\n[tracker]\nname = "privileged"\n', "real tracker"),
        ('world = "ros"\n[ros]\nregion = [300.0, 200.0]\n', "region and target together"),
        ('world = "ros"\n[ros]\nregion = [1.0, 2.0, 3.0]\n', "4 corners"),
        ('world = "ros"\n[ros]\nwam_namespace = "wam node"\n', "ros.wam_namespace"),
    ],
)
def test_ros_world_settings_are_checked(tmp_path: Path, text: str, problem: str) -> None:
    with pytest.raises(ConfigError, match=problem):
        load_config(_write(tmp_path, text))


def test_bad_config_exits_2_and_nothing_runs(tmp_path: Path, capsys) -> None:
    path = _write(tmp_path, "[servo]\nmax_joint_speed = 0\n")
    assert main(["servo", "--config", str(path), "--out", str(tmp_path / "runs")]) == 2
    assert "max_joint_speed" in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()
    assert main(["servo", "--config", str(tmp_path / "missing.toml")]) == 2
    assert (
        main(
            [
                "servo",
                "--config",
                str(_write(tmp_path, "world = [")),
            ]
        )
        == 2
    )


def test_geometric_config_runs_the_pipeline(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        """
world = "geometric"
scene = "2dof"
seed = 3
[arm]
active_joints = [2, 4]
[cameras]
count = 2
depth = false
[servo]
mode = "position"
trajectory = "line"
""",
    )
    assert main(["servo", "--config", str(path), "--out", str(tmp_path / "runs")]) == 0
    (run,) = (tmp_path / "runs").iterdir()
    summary = json.loads((run / "summary.json").read_text())
    assert summary["success"] and summary["config"]["servo"]["mode"] == "position"
    steps = [json.loads(line) for line in (run / "steps.jsonl").read_text().splitlines()]
    assert all(len(s["q"]) == 2 for s in steps)  # J2 and J4 only


def test_set_overrides_any_field_and_flags_beat_the_file(tmp_path: Path) -> None:
    path = _write(tmp_path, 'world = "geometric"\n[servo]\nalpha = 0.25\n')
    cfg = load_config(path, parse_overrides(["servo.alpha=0.75", "jacobian.order=forward"]))
    assert cfg.servo.alpha == 0.75 and cfg.jacobian.order == "forward"
    assert cfg.world == "geometric"  # the file's value where nothing overrides it
    assert parse_overrides(["arm.active_joints=[2, 4]", "tracker.name=lmes"]) == {
        "arm": {"active_joints": [2, 4]},
        "tracker": {"name": "lmes"},
    }
    with pytest.raises(ConfigError) as err:
        load_config(None, parse_overrides(["servo.alpha=7", "servo.colour=red"]))
    assert len(err.value.problems) == 2
    with pytest.raises(ConfigError, match="section.key=value"):
        parse_overrides(["alpha"])


def test_cli_defaults_come_from_the_model(capsys) -> None:
    """``uvs demo --help`` shows the model's defaults; no flag re-types one."""
    assert main(["demo", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    defaults = RunConfig()
    for flag, value in (
        ("--alpha", defaults.servo.alpha),
        ("--step-duration", defaults.servo.step_duration),
        ("--delta", defaults.jacobian.delta),
        ("--tracker", defaults.tracker.name),
        ("--max-steps", defaults.servo.max_steps),
    ):
        assert f"(default: {value};" in text.split(flag, 2)[-1][:400], flag


def test_flags_and_set_reach_the_run(tmp_path: Path) -> None:
    out = tmp_path / "runs"
    argv = ["demo", "--world", "geometric", "--seed", "2", "--out", str(out), "--headless"]
    assert main([*argv, "--delta", "0.1", "--set", "servo.waypoints=9"]) == 0
    (run,) = out.iterdir()
    config = json.loads((run / "summary.json").read_text())["config"]
    assert config["jacobian"]["delta"] == 0.1 and config["servo"]["waypoints"] == 9
    assert config["seed"] == 2 and config["cameras"]["count"] == 2  # geometric: 2 cameras


def test_wam4_config_runs_on_the_geometric_world(tmp_path: Path) -> None:
    path = _write(tmp_path, 'world = "geometric"\nscene = "3dof"\n[arm]\nrobot = "wam4"\n')
    assert main(["servo", "--config", str(path), "--out", str(tmp_path / "runs")]) == 0
    (run,) = (tmp_path / "runs").iterdir()
    steps = [json.loads(line) for line in (run / "steps.jsonl").read_text().splitlines()]
    assert all(len(s["q"]) == 3 for s in steps)
    assert json.loads((run / "summary.json").read_text())["config"]["arm"]["robot"] == "wam4"
