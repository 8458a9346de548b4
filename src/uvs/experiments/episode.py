"""One seeded servo episode on a simulated world, through the run builder."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from uvs.control.records import Observer, StepLog
from uvs.errors import validated
from uvs.runs.build import build
from uvs.runs.config import RunConfig, merge
from uvs.runs.run import RunResult

WORLDS = ("geometric", "mujoco")
# The experiments' base: the seed's 3-DOF task, its marker seen by two cameras, geometric world.
BASE = {
    "world": "geometric",
    "scene": "3dof",
    "tracker": {"name": "marker"},
    "cameras": {"count": 2, "depth": False},
}


def episode_config(seed: int, overrides: dict[str, Any] | None = None) -> RunConfig:
    """The validated configuration of episode ``seed``: :data:`BASE` with ``overrides``."""
    return validated(RunConfig, **merge(merge(BASE, overrides or {}), {"seed": seed}))


@dataclass(frozen=True)
class EpisodeResult:
    """The outcome of one episode (success also requires no limit violation)."""

    seed: int
    success: bool
    reason: str
    steps: int
    final_image_error: float
    final_depth_error: float | None
    max_joint_step: float  # largest ||dq|| the solver asked for, before safety limits (rad)
    violations: int


def run_episode(
    config: RunConfig, observers: Sequence[Observer] = (), world: Any = None
) -> tuple[EpisodeResult, RunResult]:
    """Build and execute ``config`` (on ``world`` if given) and report how it went."""
    log = StepLog()
    with build(config, world) as run:
        result = run.execute([log, *observers])
    steps = [float(np.linalg.norm(r.dq_requested)) for r in log.records]
    servo = result.servo
    episode = EpisodeResult(
        seed=config.seed,
        success=result.success,
        reason=servo.reason,
        steps=servo.steps,
        final_image_error=servo.final_image_error,
        final_depth_error=servo.final_depth_error,
        max_joint_step=max(steps, default=0.0),
        violations=result.violations,
    )
    return episode, result
