"""Sweeps at scale: the same records in this process, on a process pool and on a local Ray
cluster; results files and resuming; episodes that raise; parameter grids."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import require

from uvs.cli.main import main
from uvs.errors import ConfigError, ParameterError
from uvs.experiments import executor as executor_module
from uvs.experiments.episode import BASE, FAILED, config_hash, episode_config, measure
from uvs.experiments.executor import Executor, Task
from uvs.experiments.results import ResultsFile
from uvs.experiments.tables import summarise

FAST = {"servo": {"max_steps": 40}}  # the geometric 3-DOF task reaches in ~17 steps
RAN: list[int] = []  # seeds measured in this process by counting_measure


def tasks(seeds: range, overrides: dict | None = None) -> list[Task]:
    config = {**BASE, **FAST, **(overrides or {})}
    return [Task.of(config, seed) for seed in seeds]


def counting_measure(config):
    RAN.append(config.seed)
    return measure(config)


def raising_measure(config):
    if config.seed == 1:
        raise RuntimeError("injected\nsecond line")
    return measure(config)


@pytest.fixture
def ran() -> list[int]:
    RAN.clear()
    return RAN


@pytest.fixture
def ray_session():
    ray = require("ray")
    yield ray
    ray.shutdown()  # the executor stops the cluster it starts; this only makes sure


@pytest.mark.slow
def test_the_same_rows_whatever_runs_them(ray_session) -> None:
    work = tasks(range(3)) + tasks(range(2), {"servo": {**FAST["servo"], "alpha": 1.0}})
    by = {
        "1 worker": Executor(workers=1, progress=False).run(work),
        "2 workers": Executor(workers=2, progress=False).run(work),
        "local Ray": Executor(workers=2, ray="local", progress=False).run(work),
    }
    assert not ray_session.is_initialized()  # the private cluster is gone with the sweep
    rows = {name: [r.measured() for r in records] for name, records in by.items()}
    assert rows["1 worker"] == rows["2 workers"] == rows["local Ray"]
    config = episode_config(2, FAST)
    assert by["2 workers"][2].key == (config_hash(config), 2)
    assert by["2 workers"][2].outcome == "reached" and by["local Ray"][4].seed == 1


def test_the_record_is_the_episode_run_here(ran: list[int]) -> None:
    (record,) = Executor(workers=1, progress=False).run(tasks(range(4, 5)), counting_measure)
    direct = measure(episode_config(4, FAST))
    assert record.measured() == direct.measured() and ran == [4]


def test_resume_runs_only_what_is_missing(tmp_path: Path, ran: list[int]) -> None:
    path = tmp_path / "results.jsonl"
    first = Executor(workers=1, results=path, progress=False).run(tasks(range(3)))
    assert [json.loads(line)["seed"] for line in path.read_text().splitlines()] == [0, 1, 2]
    with path.open("a") as file:  # an interrupted write: half a line
        file.write('{"config_hash": "')
    resumed = Executor(workers=1, results=path, resume=True, progress=False)
    records = resumed.run(tasks(range(5)), counting_measure)
    assert ran == [3, 4]
    assert [r.measured() for r in records[:3]] == [r.measured() for r in first]
    assert sorted(ResultsFile(path).read()) == sorted(r.key for r in records)
    assert len(path.read_text().splitlines()) == 5
    ran.clear()
    assert resumed.run(tasks(range(5)), counting_measure) == records and ran == []
    with pytest.raises(ParameterError, match="results"):
        Executor(workers=1, results=path).run(tasks(range(1)))  # neither resumed nor new


@pytest.mark.slow
def test_an_episode_that_raises_is_recorded_and_the_sweep_goes_on(tmp_path: Path) -> None:
    path = tmp_path / "results.jsonl"
    sweep = Executor(workers=2, results=path, progress=False)
    records = sweep.run(tasks(range(3)), raising_measure)
    assert [r.outcome for r in records] == ["reached", FAILED, "reached"]
    assert records[1].reason == "RuntimeError: injected" and not records[1].success
    assert summarise(records)["failed"] == 1 and summarise(records)["success"] == 2 / 3
    assert len(path.read_text().splitlines()) == 3


GRID = """
world = "geometric"
scene = "3dof"
[tracker]
name = "marker"
[cameras]
count = 2
depth = false
[servo]
max_steps = 40
[sweep]
episodes = 2
seed = 5
[grid]
"servo.alpha" = [0.5, 1.0]
"servo.solver" = ["svd", "dls"]
"""


def test_a_grid_runs_every_point_on_the_same_seeds(tmp_path: Path, capsys) -> None:
    grid = tmp_path / "grid.toml"
    grid.write_text(GRID)
    plot = tmp_path / "grid.png"
    argv = ["experiment", "grid", "--config", str(grid), "--workers", "1", "--json"]
    assert main([*argv, "--plot", str(plot)]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    points = [(r["servo.alpha"], r["servo.solver"]) for r in rows]
    assert points == [(0.5, "svd"), (0.5, "dls"), (1.0, "svd"), (1.0, "dls")]
    servo = {**FAST["servo"], "alpha": 1.0, "solver": "dls"}
    direct = summarise([measure(episode_config(s, {"servo": servo})) for s in (5, 6)])
    assert rows[3] == {"servo.alpha": 1.0, "servo.solver": "dls", **direct}
    assert plot.stat().st_size > 0


@pytest.mark.parametrize(
    ("grid", "field"),
    [
        ('[grid]\n"servo.alpha" = [0.5, -1]', "grid.servo.alpha=-1"),
        ('[grid]\n"servo.alpah" = [0.5]', "grid.servo.alpah"),
        ('[grid]\n"servo.alpha" = 0.5', "grid.servo.alpha"),
        ("[grid]\nseed = [1]", "grid.seed"),
        ('[sweep]\nepisodes = 0\n[grid]\n"servo.alpha" = [0.5]', "sweep.episodes"),
        ('scene = "9dof"\n[grid]\n"servo.alpha" = [0.5]', "scene"),
        ("", "grid"),
    ],
)
def test_a_bad_grid_is_refused_before_anything_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys, grid: str, field: str
) -> None:
    def started(*_args: object) -> None:
        raise AssertionError("an episode ran")

    monkeypatch.setattr(executor_module, "run_task", started)
    path = tmp_path / "grid.toml"
    path.write_text('world = "geometric"\n' + grid + "\n")
    assert main(["experiment", "grid", "--config", str(path), "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"uvs: error: {field}") and "\n" not in err


def test_an_experiment_resumed_prints_the_same_table(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    results = tmp_path / "cameras.jsonl"
    argv = ["experiment", "cameras", "--episodes", "2", "--workers", "1", "--json"]
    assert main([*argv, "--results", str(results)]) == 0
    table = capsys.readouterr().out
    assert len(results.read_text().splitlines()) == 6 * 2  # six sensing rows
    monkeypatch.setattr(executor_module, "run_task", pytest.fail)  # nothing left to run
    assert main([*argv, "--results", str(results), "--resume"]) == 0
    assert capsys.readouterr().out == table


def test_the_end_point_error_is_the_tool_distance_to_the_triangulated_goal() -> None:
    from scipy.optimize import least_squares

    from uvs.runs.build import build

    config = episode_config(3, FAST)  # two cameras (u, v): the goal point is triangulated
    with build(config) as run:
        cameras, goal = run.world.sensor.cameras, run.goal
        start = run.world.sensor.point(run.world.arm.joint_positions())
        run.execute()
        tool = run.world.sensor.point(run.world.arm.joint_positions())

    def reprojection(X):
        pixels = [cam.project(X)[0] for cam in cameras]
        return np.concatenate(pixels) - goal.ravel()

    target = least_squares(reprojection, start, xtol=1e-12).x
    record = measure(config)
    assert record.end_point_error == pytest.approx(np.linalg.norm(tool - target), abs=1e-4)
    one_camera = episode_config(1, {**FAST, "cameras": {"count": 1, "depth": False}})
    assert measure(one_camera).end_point_error > 10 * record.end_point_error  # the ambiguity


def test_the_perfect_3d_sensor_reads_the_tool_in_millimetres() -> None:
    """The seed's baseline: with exact 3-D coordinates the final image error (px) bounds the
    tool's 3-D distance to its goal (mm): each view sees two of the three coordinates."""
    perfect = {"count": 2, "depth": False, "model": "perfect-3d", "pixel_noise": 0.0}
    for model_based in (False, True):
        config = episode_config(
            2, {**FAST, "cameras": perfect, "jacobian": {"model_based": model_based}}
        )
        record = measure(config)
        assert record.success
        end_mm = 1000 * record.end_point_error
        assert (
            record.final_image_error - 1e-6
            <= end_mm
            <= np.sqrt(2) * record.final_image_error + 1e-6
        )


def test_the_perfect_3d_sensor_is_refused_where_it_does_not_exist() -> None:
    for overrides in (
        {"world": "mujoco", "tracker": {"name": "privileged"}},
        {"cameras": {"count": 1}},
        {"cameras": {"count": 2, "depth": True}},
    ):
        cameras = {"model": "perfect-3d", **overrides.pop("cameras", {})}
        with pytest.raises(ConfigError, match="cameras.model"):
            episode_config(0, {**overrides, "cameras": cameras})
