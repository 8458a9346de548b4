"""A built run: what it drives and measures, and its one execution (explore, then servo)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from uvs.clock import OBSERVING
from uvs.control.records import Observer, Outcome, ServoResult
from uvs.control.servo import Servo
from uvs.control.stop import RunSignal
from uvs.features.layout import FeatureLayout
from uvs.protocols import ArmDriver, Clock, FeatureSource, Session, TickingClock, TrackedFrames
from uvs.sim.base import SimWorld

if TYPE_CHECKING:
    from uvs.interface.gui import TaskGUI
    from uvs.runs.config import RunConfig

Errors = Callable[[], tuple[float, float | None]]


@dataclass(frozen=True)
class RunResult:
    """How a run ended; a success also needs no safety-limit violation."""

    servo: ServoResult
    violations: int
    clock_time: float  # how long the run took on its clock (simulated seconds in simulation)
    true_errors: tuple[float, float | None] | None = None  # simulation: the true tracked point
    commands_checked: int = 0  # by the safety layer
    commands_refused: int = 0

    @property
    def outcome(self) -> Outcome:
        return self.servo.outcome

    @property
    def reason(self) -> str:
        return self.servo.reason

    @property
    def success(self) -> bool:
        return self.servo.success and self.violations == 0


@dataclass
class Run:
    """A built run (a :class:`~uvs.protocols.Session` with its configuration), ready to
    :meth:`execute`; :meth:`close` releases its world and streams."""

    config: RunConfig
    arm: ArmDriver  # the loop wraps it in SafeArm
    source: FeatureSource
    layout: FeatureLayout
    goal: np.ndarray
    clock: Clock
    description: str
    target: FeatureSource | None = None  # a tracked target: the goal follows it
    tracked: TrackedFrames | None = None  # frames and track states (the run video)
    world: SimWorld | None = None  # the simulated world, when there is one
    truth: Errors | None = None  # true errors of the tracked point (simulation, automatic pick)
    gui: TaskGUI | None = None  # the task window (it shows the run)
    observers: list[Observer] = field(default_factory=list)
    stop: RunSignal = field(default_factory=RunSignal)
    closers: list[Callable[[], None]] = field(default_factory=list)

    @classmethod
    def of(cls, config: RunConfig, session: Session, description: str, **extra: Any) -> Run:
        """The run of a connected ``session`` (the ROS nodes'), closed with it; ``extra``: the
        other fields."""
        return cls(
            config,
            session.arm,
            session.source,
            session.layout,
            session.goal,
            session.clock,
            description,
            target=session.target,
            tracked=session.tracked,
            closers=[session.close],
            **extra,
        )

    def execute(
        self, observers: Sequence[Observer] = (), jacobian: np.ndarray | None = None
    ) -> RunResult:
        """Explore the Jacobian (unless an initial ``jacobian`` is given), then servo to the
        goal; the arm is stopped whatever happens."""
        cfg = self.config
        model = None
        if cfg.jacobian.model_based:
            model = self.source.true_jacobian  # the simulated world's calibrated baseline
        servo = Servo(
            self.arm,
            self.source,
            self.layout,
            cfg.servo,
            [*observers, *self.observers],
            model,
            exploration=cfg.jacobian,
            stop=self.stop,
            safety=cfg.safety,
        )
        start = self.clock.now()
        result = servo.run(self.goal if self.target is None else self.target, jacobian)
        return RunResult(
            result,
            servo.arm.violations,
            self.clock.now() - start,
            None if self.truth is None else self.truth(),
            servo.arm.checked,
            servo.arm.refused,
        )

    def on_tick(self, callback: Callable[[float], None]) -> bool:
        """Call ``callback`` on every tick of a simulated clock, after physics and sensing
        (False when the clock has no ticks, e.g. wall time)."""
        if not isinstance(self.clock, TickingClock):
            return False
        self.clock.subscribe(callback, OBSERVING)
        return True

    def close(self) -> None:
        for close in reversed(self.closers):
            close()
        self.closers.clear()

    def __enter__(self) -> Run:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()
