"""Parameter grids (``uvs experiment grid --config grid.toml``): a run configuration, a
``[grid]`` table of field = [values], and a ``[sweep]`` table (episodes, first seed). Every
point of the product runs the same seeds; one table row per point.

Example (the shipped ``grid_alpha_solver``, ``src/uvs/examples/``)::

    world = "geometric"
    [sweep]
    episodes = 50
    [grid]
    "servo.alpha" = [0.25, 0.5, 1.0]
    "servo.solver" = ["svd", "dls"]
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from uvs.errors import ConfigError, ParameterError, validated
from uvs.experiments.executor import Executor, Task
from uvs.experiments.tables import format_rows, summarise_groups
from uvs.runs.config import MAX_SEED, RunConfig, merge, read_toml

MAX_EPISODES = 1_000_000  # points x episodes of one grid
COLUMNS = (
    "success",
    "failed",
    "median_steps",
    "p90_steps",
    "median_time",
    "median_error_px",
    "median_end_mm",
)
PLOT_SUFFIXES = (".png", ".pdf", ".svg")


class SweepSection(BaseModel):
    """``[sweep]``: the seeds every point runs."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    episodes: int = Field(20, ge=1, le=100_000, description="episodes per point")
    seed: int = Field(0, ge=0, le=MAX_SEED, description="the first episode's seed")


def _nested(path: str, value: Any) -> dict[str, Any]:
    *sections, leaf = path.split(".")
    out: dict[str, Any] = {leaf: value}
    for section in reversed(sections):
        out = {section: out}
    return out


@dataclass(frozen=True)
class Grid:
    """A validated grid: the base run configuration, the fields' values, the seeds."""

    base: dict[str, Any]
    axes: dict[str, list[Any]]
    sweep: SweepSection

    def points(self) -> list[dict[str, Any]]:
        """Every combination of the fields' values, the first field varying slowest."""
        return [
            dict(zip(self.axes, v, strict=True)) for v in itertools.product(*self.axes.values())
        ]

    def tasks(self, point: dict[str, Any]) -> list[Task]:
        config = self.base
        for path, value in point.items():
            config = merge(config, _nested(path, value))
        first = self.sweep.seed
        return [Task.of(config, s) for s in range(first, first + self.sweep.episodes)]


def read_grid(path: Path, episodes: int | None = None, seed: int | None = None) -> Grid:
    """The grid file at ``path`` (``episodes``/``seed`` replace its ``[sweep]``'s), every point
    validated: a ConfigError names the first bad field."""
    data = read_toml(path)
    axes, sweep = data.pop("grid", None), data.pop("sweep", {})
    if not isinstance(sweep, dict):
        raise ParameterError("sweep", sweep, "a table (episodes, seed)")
    given = {k: v for k, v in {"episodes": episodes, "seed": seed}.items() if v is not None}
    section = _validated("sweep.", SweepSection, {**sweep, **given})
    validated(RunConfig, **data)  # the base alone: its problems named as in any run config
    if not isinstance(axes, dict) or not axes:
        raise ParameterError("grid", axes, 'a table of "section.field" = [values]')
    for key, values in axes.items():
        if key == "seed":
            raise ParameterError("grid.seed", values, "another field ([sweep] sets the seeds)")
        if not isinstance(values, list) or not values:
            raise ParameterError(f"grid.{key}", values, "a list of values")
        for value in values:
            _validated("grid.", RunConfig, merge(data, _nested(key, value)))
    grid = Grid(data, axes, section)
    total = len(grid.points()) * section.episodes
    if total > MAX_EPISODES:
        raise ParameterError("grid", f"{total} episodes", f"at most {MAX_EPISODES} episodes")
    return grid


def _validated(prefix: str, model: type, values: dict[str, Any]) -> Any:
    """``validated(model, **values)``, its problems' field names behind ``prefix``."""
    try:
        return validated(model, **values)
    except ConfigError as exc:
        raise ConfigError([prefix + p for p in exc.problems]) from None


def run_grid(grid: Grid, executor: Executor) -> list[dict[str, Any]]:
    """One row per point: its field values and the summary of its episodes."""
    points = grid.points()
    tasks = [grid.tasks(point) for point in points]  # every point validated before any runs
    return summarise_groups(points, tasks, executor, "grid")


def format_grid(grid: Grid, rows: list[dict[str, Any]]) -> str:
    sweep = grid.sweep
    title = f"grid: {sweep.episodes} episodes per point from seed {sweep.seed}"
    return format_rows(title, rows, COLUMNS)


def plot_grid(grid: Grid, rows: list[dict[str, Any]], path: Path) -> None:
    """Success rate and median steps against the first field, a line per value of the rest."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    first, *rest = grid.axes
    fig, panels = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
    lines: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        lines.setdefault(" ".join(f"{k}={row[k]}" for k in rest), []).append(row)
    for panel, column in zip(panels, ("success", "median_steps"), strict=True):
        for label, line in lines.items():
            ticks = [str(r[first]) for r in line]
            panel.plot(ticks, [r[column] for r in line], marker="o", label=label or None)
        panel.set_xlabel(first)
        panel.set_ylabel(column.replace("_", " "))
    panels[0].set_ylim(0, 1.05)
    if rest:
        panels[1].legend()
    fig.savefig(path)
    plt.close(fig)
