"""One seeded servo episode on a simulated world, through the run builder, and its record."""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import logging
import math
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from uvs.control.records import Observer, StepLog
from uvs.errors import validated
from uvs.runs.build import build
from uvs.runs.config import RunConfig, merge
from uvs.runs.run import Run, RunResult

WORLDS = ("geometric", "mujoco")
# The experiments' base: the seed's 3-DOF task, its marker seen by two cameras, geometric world.
BASE = {
    "world": "geometric",
    "scene": "3dof",
    "tracker": {"name": "marker"},
    "cameras": {"count": 2, "depth": False},
}
FAILED = "failed"  # the outcome of an episode that raised (its reason says what)


def episode_config(seed: int, overrides: dict[str, Any] | None = None) -> RunConfig:
    """The validated configuration of episode ``seed``: :data:`BASE` with ``overrides``."""
    return validated(RunConfig, **merge(merge(BASE, overrides or {}), {"seed": seed}))


def config_hash(config: RunConfig) -> str:
    """What identifies ``config``'s episodes apart from their seed: a hash of every other field."""
    fields = config.model_dump(mode="json", exclude={"seed"})
    text = json.dumps(fields, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class EpisodeResult:
    """The record of one episode (one line of a results file). Success also requires no limit
    violation; ``true_*`` are the simulator's errors of the tracked point (tracked worlds)."""

    config_hash: str
    seed: int
    outcome: str  # an Outcome value, or FAILED
    reason: str
    success: bool
    steps: int
    final_image_error: float
    final_depth_error: float | None
    true_image_error: float | None
    true_depth_error: float | None
    max_joint_step: float  # largest ||dq|| the solver asked for, before safety limits (rad)
    violations: int
    waited: bool  # the servo held for a lost target
    sim_time: float  # the run's clock at the end (s)
    wall_time: float  # build and run (s)
    end_point_error: float | None = None  # 3-D distance of the tool point to its goal pose (m)
    warnings: tuple[str, ...] = ()  # what the run warned of (a weak joint), kept here, not logged

    @property
    def key(self) -> tuple[str, int]:
        return self.config_hash, self.seed

    @classmethod
    def failed(cls, key: tuple[str, int], reason: str, wall_time: float) -> EpisodeResult:
        """The record of an episode that raised."""
        nan = math.nan
        return cls(
            *key, FAILED, reason, False, 0, nan, None, None, None, nan, 0, False, nan, wall_time
        )

    def measured(self) -> dict[str, Any]:
        """Every field but the wall time: what the same episode repeats exactly."""
        return {k: v for k, v in dataclasses.asdict(self).items() if k != "wall_time"}


def run_episode(
    config: RunConfig, observers: Sequence[Observer] = (), world: Any = None
) -> tuple[EpisodeResult, RunResult]:
    """Build and execute ``config`` (on ``world`` if given) and report how it went."""
    start = time.perf_counter()
    log = StepLog()
    with build(config, world) as run, _recorded_warnings():
        point = _goal_point(run)
        result = run.execute([log, *observers])
        if point is not None:
            sensor, q = run.world.sensor, run.world.arm.joint_positions()
            end_point = float(np.linalg.norm(sensor.point(q) - point))
    steps = [float(np.linalg.norm(r.dq_requested)) for r in log.records]
    servo = result.servo
    true_image, true_depth = result.true_errors or (None, None)
    episode = EpisodeResult(
        config_hash=config_hash(config),
        seed=config.seed,
        outcome=servo.outcome.value,
        reason=servo.reason,
        success=result.success,
        steps=servo.steps,
        final_image_error=servo.final_image_error,
        final_depth_error=servo.final_depth_error,
        true_image_error=true_image,
        true_depth_error=true_depth,
        max_joint_step=max(steps, default=0.0),
        violations=result.violations,
        waited=any(r.phase == "waiting" for r in log.records),
        sim_time=result.clock_time,
        wall_time=time.perf_counter() - start,
        end_point_error=None if point is None else end_point,
        warnings=servo.warnings,
    )
    return episode, result


@contextlib.contextmanager
def _recorded_warnings() -> Iterator[None]:
    """A sweep's episodes keep the loop's warnings in their records instead of logging one per
    episode (a table of 200 episodes would print 200 of them)."""
    logger = logging.getLogger("uvs.control.servo")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)


def _goal_point(run: Run) -> np.ndarray | None:
    """Where the servoed point of a projected-marker run is at its goal pose (None for other
    runs): the goal's joints drawn as the run builder draws them, checked against its goal."""
    world = run.world
    if world is None or run.source is not getattr(world, "sensor", None):
        return None
    q_goal, goal = world.sample_target(np.random.default_rng([run.config.seed, 0]))
    return world.sensor.point(q_goal) if np.allclose(goal, run.goal) else None


def measure(config: RunConfig) -> EpisodeResult:
    """The record of episode ``config`` (what an executor's workers run)."""
    return run_episode(config)[0]
