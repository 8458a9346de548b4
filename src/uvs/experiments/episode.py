"""One servo episode on a simulated world: sample a reachable goal, explore, servo."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from uvs.control.jacobian import explore_jacobian
from uvs.control.records import Observer, StepRecord
from uvs.control.servo import Servo, ServoConfig, ServoResult
from uvs.errors import choice
from uvs.sim.geometric import GeometricWorld, SimWorld
from uvs.sim.scenes import ServoScene, scene

WORLDS = ("geometric", "mujoco")


def world_class(name: str) -> type[SimWorld]:
    """The world called ``name`` (MuJoCo is imported only when asked for)."""
    if choice("world", name, WORLDS) == "mujoco":
        from uvs.sim.mujoco.world import MujocoWorld

        return MujocoWorld
    return GeometricWorld


@dataclass(frozen=True)
class EpisodeSpec:
    """What to run: world, scene, sensing, and the servo's configuration."""

    scene: str | ServoScene = "3dof"
    cameras: int = 2
    depth: bool = False
    pixel_noise: float = 0.5
    depth_noise: float = 0.001
    latency: float = 0.0
    model_based: bool = False
    delta: float = 0.15
    servo: ServoConfig = field(default_factory=ServoConfig)
    world_name: str = "geometric"  # one of WORLDS

    def world(self, seed: int) -> SimWorld:
        """The world of episode ``seed`` (sensor noise seeded apart from the goal)."""
        return world_class(self.world_name).build(
            scene(self.scene),
            cameras=self.cameras,
            depth=self.depth,
            pixel_noise=self.pixel_noise,
            depth_noise=self.depth_noise,
            latency=self.latency,
            rng=np.random.default_rng([seed, 1]),
        )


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


class StepLog(Observer):
    """Keeps every step record (an observer)."""

    def __init__(self) -> None:
        self.records: list[StepRecord] = []

    def on_step(self, record: StepRecord) -> None:
        self.records.append(record)


def goal_for(world: SimWorld, seed: int) -> np.ndarray:
    """The goal of episode ``seed``: the same for every method compared on that seed."""
    return world.sample_target(np.random.default_rng([seed, 0]))[1]


def run_episode(
    spec: EpisodeSpec, seed: int, observers: Sequence[Observer] = ()
) -> tuple[EpisodeResult, ServoResult, SimWorld]:
    """Run episode ``seed`` of ``spec`` and report how it went."""
    world = spec.world(seed)
    goal = goal_for(world, seed)
    log = StepLog()
    servo = Servo(
        world.arm,
        world.sensor,
        world.layout,
        spec.servo,
        [log, *observers],
        jacobian_model=world.sensor.true_jacobian if spec.model_based else None,
    )
    J0 = None if spec.model_based else explore_jacobian(world.arm, world.sensor, spec.delta)
    result = servo.run(goal, J0)
    steps = [float(np.linalg.norm(r.dq_requested)) for r in log.records]
    episode = EpisodeResult(
        seed=seed,
        success=result.success and world.arm.violations == 0,
        reason=result.reason,
        steps=result.steps,
        final_image_error=result.final_image_error,
        final_depth_error=result.final_depth_error,
        max_joint_step=max(steps, default=0.0),
        violations=world.arm.violations,
    )
    return episode, result, world
