"""``uvs servo --config``: TOML run configurations, validated all at once before anything moves."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from uvs.cli.config import load_config
from uvs.cli.main import main
from uvs.errors import ConfigError

EXAMPLES = Path(__file__).parents[1] / "examples"


@pytest.mark.parametrize("name", ["wam_3dof.toml", "wam_2dof.toml", "wam_3dof_ros.toml"])
def test_examples_are_valid(name: str) -> None:
    cfg = load_config(EXAMPLES / name)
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


def test_bad_config_exits_2_and_nothing_runs(tmp_path: Path, capsys) -> None:  # noqa: ANN001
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
    assert summary["success"] and summary["config"]["mode"] == "position"
    steps = [json.loads(line) for line in (run / "steps.jsonl").read_text().splitlines()]
    assert all(len(s["q"]) == 2 for s in steps)  # J2 and J4 only
