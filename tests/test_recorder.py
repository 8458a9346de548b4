"""The run recorder: step log round-trip, summary, plots, and depth colouring."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from uvs.control.records import StepRecord
from uvs.features.layout import FeatureLayout
from uvs.interface.colormap import depth_colors
from uvs.interface.plots import plot_camera_view
from uvs.interface.recorder import RunRecorder, read_steps

SIZES = [(640, 480), (640, 480)]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _task(layout: FeatureLayout) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Start, goal and 5 waypoints between them, in that layout's feature space."""
    uv_start = [np.array([[100.0, 80.0]]), np.array([[500.0, 400.0]])]
    uv_goal = [np.array([[320.0, 240.0]]), np.array([[300.0, 200.0]])]
    depth = layout.has_depth
    start = layout.stack(uv_start, [np.array([0.9])] * 2 if depth else None)
    goal = layout.stack(uv_goal, [np.array([0.5])] * 2 if depth else None)
    waypoints = np.linspace(start, goal, 5)
    return start, goal, waypoints


def _records(layout: FeatureLayout, start: np.ndarray, goal: np.ndarray) -> list[StepRecord]:
    rng = np.random.default_rng(0)
    n, records = 8, []
    for k in range(n):
        y = start + (goal - start) * (k + 1) / n + rng.normal(0, 0.1, layout.size)
        e = y - goal
        records.append(
            StepRecord(
                step=k,
                time=0.1 * (k + 1),
                phase="waypoint" if k < 5 else "convergence",
                mode="position",
                waypoint_index=min(k, 4),
                q=rng.normal(size=6),
                dq=rng.normal(size=6),
                dq_requested=rng.normal(size=6),
                y=y,
                target=goal,
                goal=goal,
                image_error=layout.image_error(e),
                depth_error=layout.depth_error(e),
                jacobian=rng.normal(size=(layout.size, 6)),
                condition=float(10 + k),
                updated=k < 5,
            )
        )
    return records


def _assert_png(path: Path) -> None:
    assert path.read_bytes()[:8] == PNG_MAGIC
    img = imread(path)
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    assert img.shape[2] in (3, 4)
    assert np.ptp(img[..., :3]) > 0  # not a uniform picture


@pytest.mark.parametrize("depth", [False, True])
def test_run_is_recorded(tmp_path: Path, depth: bool) -> None:
    layout = FeatureLayout.points(SIZES, depth=depth)
    start, goal, waypoints = _task(layout)
    records = _records(layout, start, goal)
    run_dir = tmp_path / "runs" / "r1"
    with RunRecorder(run_dir, layout) as rec:
        for r in records:
            rec.on_step(r)
        out = rec.finish({"success": True, "steps": len(records)}, waypoints, start, goal)
    assert out == run_dir

    lines = (run_dir / "steps.jsonl").read_text().splitlines()
    assert len(lines) == len(records)
    assert read_steps(run_dir / "steps.jsonl") == [r.to_json() for r in records]

    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["success"] is True and summary["steps"] == len(records)
    pictures = ["error.png", "condition.png", "camera_0.png", "camera_1.png"]
    files = ["steps.jsonl", *pictures, "summary.json"]
    assert sorted(summary["files"]) == sorted(files)
    for name in files:
        assert (run_dir / name).is_file()
    for name in pictures:
        _assert_png(run_dir / name)


def test_zero_step_run_skips_error_plot(tmp_path: Path) -> None:
    layout = FeatureLayout.points(SIZES, depth=True)
    start, goal, waypoints = _task(layout)
    rec = RunRecorder(tmp_path / "failed", layout)
    rec.finish({"success": False, "reason": "no features"}, waypoints, start, goal)

    run_dir = tmp_path / "failed"
    assert read_steps(run_dir / "steps.jsonl") == []
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["reason"] == "no features"
    assert "error.png" not in summary["files"]
    assert not (run_dir / "error.png").exists()
    for cam in range(len(SIZES)):
        _assert_png(run_dir / f"camera_{cam}.png")


def test_nearest_depth_is_lightest() -> None:
    depths = np.array([0.8, 0.35, 1.2, 0.6])
    rgba = depth_colors(depths)
    assert rgba.shape == (4, 4)
    luminance = rgba[:, :3] @ np.array([0.2126, 0.7152, 0.0722])
    assert np.argmax(luminance) == np.argmin(depths)
    assert np.all(np.diff(luminance[np.argsort(depths)]) < 0)  # monotone: farther is darker


def test_camera_view_without_path(tmp_path: Path) -> None:
    layout = FeatureLayout.points([(320, 240)], n_points=3)
    rng = np.random.default_rng(1)
    start, goal = rng.uniform(10, 230, layout.size), rng.uniform(10, 230, layout.size)
    out = tmp_path / "cam.png"
    plot_camera_view(layout, 0, start, goal, np.linspace(start, goal, 4), None, out, "title")
    _assert_png(out)
