"""The experiments behind the README's tables (``uvs experiment NAME``).

Each experiment is a list of rows (for a world); a row runs the same seeded episodes (same
goals) for one variant and summarises them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uvs.control.servo import ServoConfig
from uvs.errors import choice
from uvs.experiments.episode import BASE, FAILED, WORLDS, EpisodeResult
from uvs.experiments.executor import Executor, Task
from uvs.runs.config import merge


@dataclass(frozen=True)
class Variant:
    """One row of an experiment: a label and what its episodes change in the base config."""

    label: dict[str, Any]
    overrides: dict[str, Any] = field(default_factory=dict)


SUMMARY_KEYS = (
    "episodes",
    "failed",
    "success",
    "median_steps",
    "p90_steps",
    "median_time",
    "median_error_px",
    "median_end_mm",
    "worst_joint_step",
    "p90_joint_step",
    "steps_ratio",
)


def summarise(results: list[EpisodeResult]) -> dict[str, Any]:
    """Success rate and step / time / error statistics over episodes (steps and time to target
    of the successful ones; errors and joint steps of those that did not raise)."""
    reached = [r for r in results if r.success]
    ran = [r for r in results if r.outcome != FAILED]
    steps = [r.steps for r in reached] or [np.nan]
    joint_steps = [r.max_joint_step for r in ran] or [np.nan]
    ends = [r.end_point_error for r in ran if r.end_point_error is not None]
    return {
        "episodes": len(results),
        "failed": len(results) - len(ran),
        "success": float(np.mean([r.success for r in results])),
        "median_steps": float(np.median(steps)),
        "p90_steps": float(np.percentile(steps, 90)),
        "median_time": float(np.median([r.sim_time for r in reached] or [np.nan])),
        "median_error_px": float(np.median([r.final_image_error for r in ran] or [np.nan])),
        "median_end_mm": 1000 * float(np.median(ends or [np.nan])),
        "worst_joint_step": float(max(joint_steps)),
        "p90_joint_step": float(np.percentile(joint_steps, 90)),
    }


def _cameras(world: str) -> Iterator[Variant]:
    for cameras, depth, name in (
        (1, False, "1 camera (u,v)"),
        (1, True, "1 RGB-D camera (u,v,z)"),
        (2, False, "2 cameras (u,v)x2"),
    ):
        yield Variant({"sensing": name}, {"cameras": {"count": cameras, "depth": depth}})
    if world != "geometric":
        return
    # the seed's pair (seed 4.1): the left camera a pinhole, the right a CCD (cameras.ccd)
    pair = {"count": 2, "depth": False, "model": "pinhole+ccd"}
    yield Variant({"sensing": "pinhole + CCD (u,v)x2"}, {"cameras": pair})
    # the seed's baseline: the tool's exact 3-D coordinates (1 px = 1 mm, no noise)
    perfect = {"count": 2, "depth": False, "model": "perfect-3d", "pixel_noise": 0.0}
    for model_based, name in ((False, "UVS"), (True, "true Jacobian")):
        yield Variant(
            {"sensing": f"perfect 3-D (x,y,z), {name}"},
            {"cameras": perfect, "jacobian": {"model_based": model_based}},
        )


def _alpha(_world: str) -> Iterator[Variant]:
    for alpha in (0.1, 0.25, 0.5, 0.75, 1.0):
        yield Variant({"broyden": f"alpha={alpha}"}, {"servo": {"alpha": alpha}})
    yield Variant({"broyden": "frozen"}, {"servo": {"update_jacobian": False}})


MODEL_ARMS = (
    *((scene, "wam7") for scene in ("2dof", "3dof", "4dof", "7dof")),
    *((scene, arm) for arm in ("ur5e", "panda", "gen3") for scene in ("3dof", "7dof")),
)


def _model(_world: str) -> Iterator[Variant]:
    for scene, arm in MODEL_ARMS:
        for model_based in (False, True):
            yield Variant(
                {"arm": arm, "scene": scene, "servo": "model-based" if model_based else "UVS"},
                {"scene": scene, "arm": {"robot": arm}, "jacobian": {"model_based": model_based}},
            )


def _solvers(_world: str) -> Iterator[Variant]:
    for scene in ("3dof", "7dof"):
        for solver, extra in (
            ("pinv", {"rcond": 1e-6}),
            ("qr", {}),
            ("svd", {}),
            ("dls", {}),
        ):
            config = ServoConfig(solver=solver, **extra)
            cut = f"damping={config.damping}" if solver == "dls" else f"rcond={config.rcond:g}"
            yield Variant(
                {"scene": scene, "solver": f"{solver} ({cut})"},
                {"scene": scene, "servo": {"solver": solver, **extra}},
            )


EXPERIMENTS: dict[str, tuple[str, Callable[[str], Iterator[Variant]], tuple[str, ...]]] = {
    "cameras": (
        "one camera vs two, the seed's pinhole + CCD pair, and perfect 3-D coordinates, for the "
        "3-DOF arm (end: the tool's 3-D distance to its goal pose)",
        _cameras,
        ("success", "median_steps", "p90_steps", "median_error_px", "median_end_mm"),
    ),
    "alpha": (
        "Broyden damping alpha and a frozen Jacobian, 3-DOF, 2 cameras",
        _alpha,
        ("success", "median_steps", "p90_joint_step", "worst_joint_step"),
    ),
    "solvers": (
        "solvers for J dq = e (UVS, 2 cameras)",
        _solvers,
        ("success", "median_steps", "p90_steps", "median_error_px", "worst_joint_step"),
    ),
    "model": (
        "UVS vs a model-based servo with the true Jacobian, 2 cameras, per arm",
        _model,
        ("success", "median_steps", "p90_steps", "median_error_px", "steps_ratio"),
    ),
}


def run_experiment(
    name: str,
    episodes: int,
    seed: int,
    *,
    mode: str | None = None,
    world: str = "geometric",
    progress: bool = True,
    executor: Executor | None = None,
) -> list[dict[str, Any]]:
    """Rows of experiment ``name``: episodes ``seed .. seed + episodes - 1`` for every variant,
    on the ``world`` simulator (one of ``episode.WORLDS``), run by ``executor`` (default: a
    process per core)."""
    choice("world", world, WORLDS)
    _, variants, _ = EXPERIMENTS[name]
    labels, tasks = [], []
    for variant in variants(world):
        overrides = merge(variant.overrides, {"world": world})
        if mode is not None:
            overrides = merge(overrides, {"servo": {"mode": mode}})
        config = merge(BASE, overrides)
        labels.append(variant.label)
        tasks.append([Task.of(config, s) for s in range(seed, seed + episodes)])
    rows = summarise_groups(labels, tasks, executor or Executor(progress=progress), name)
    if name == "model":  # UVS rows are followed by their model-based row
        for uvs, model in zip(rows[::2], rows[1::2], strict=True):
            uvs["steps_ratio"] = uvs["median_steps"] / model["median_steps"]
            model["steps_ratio"] = 1.0
    return rows


def summarise_groups(
    labels: Sequence[dict[str, Any]],
    groups: Sequence[Sequence[Task]],
    executor: Executor,
    desc: str | None = None,
) -> list[dict[str, Any]]:
    """One row per group of tasks, its label and its :func:`summarise`, all tasks run as one
    sweep."""
    records = iter(executor.run([t for group in groups for t in group], desc=desc))
    return [
        {**label, **summarise([next(records) for _ in group])}
        for label, group in zip(labels, groups, strict=True)
    ]


def format_table(name: str, rows: list[dict[str, Any]]) -> str:
    """A plain-text table of ``rows`` with the experiment's headline columns."""
    title, _, columns = EXPERIMENTS[name]
    return format_rows(title, rows, columns)


def format_rows(title: str, rows: list[dict[str, Any]], columns: Sequence[str]) -> str:
    """A plain-text table: ``title``, then the rows' labels and ``columns``."""
    labels = [k for k in rows[0] if k not in SUMMARY_KEYS]
    header = labels + list(columns)
    cells = [[_cell(row.get(k)) for k in header] for row in rows]
    widths = [max(len(h), *(len(c[i]) for c in cells)) for i, h in enumerate(header)]
    lines = [title, "  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))]
    lines += ["  ".join(c.ljust(w) for c, w in zip(cell, widths, strict=True)) for cell in cells]
    return "\n".join(lines)


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.3g}" if abs(value) < 1000 else f"{value:.0f}"
    return "" if value is None else str(value)
