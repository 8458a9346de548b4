"""The records the servo hands out: one per step (to every observer) and one at the end."""

from __future__ import annotations

import enum
from dataclasses import asdict, dataclass
from typing import Any, Protocol

import numpy as np


@dataclass(frozen=True)
class StepRecord:
    """Everything that happened in one servo step (arrays in active-joint / feature space)."""

    step: int
    time: float  # clock time at the end of the step (s)
    # "waypoint" (Broyden-updated sub-reaches), "convergence" (frozen J), or a hold while the
    # features are lost: "waiting" (the arm holds), then "resumed" (they came back; dq = 0)
    phase: str
    mode: str  # "position" or "velocity"
    waypoint_index: int
    q: np.ndarray  # joint positions after the step
    dq: np.ndarray  # the loop's joint step: the solver's, norm-clipped, inside the joint limits
    dq_requested: np.ndarray  # what the solver asked for, before the step limits
    y: np.ndarray  # features measured after the step
    target: np.ndarray  # the sub-goal of this step (waypoint or convergence point)
    goal: np.ndarray  # the final goal y*
    image_error: float  # max pixel distance to the goal after the step (px)
    depth_error: float | None  # max depth distance to the goal (m), None without depth
    jacobian: np.ndarray  # the estimate after this step's update
    condition: float  # condition number the solver saw (nan in a hold: nothing was solved)
    updated: bool  # whether the Broyden update was applied
    # what the supervisor passed to the arm: the joint change (velocity mode: qdot_sent * T)
    # and, in velocity mode, the velocity after the speed clip (None in position mode; both
    # None in a hold, which sent no command)
    dq_sent: np.ndarray | None = None
    qdot_sent: np.ndarray | None = None

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (arrays as lists)."""
        return {
            k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(self).items()
        }


@dataclass(frozen=True)
class ExploreRecord:
    """One exploratory motion of the initial Jacobian, handed out before the arm moves."""

    motion: int  # 1-based, of ``motions``
    motions: int  # the exploration's motions (returns to the start included)
    joint: str  # the joint's name (e.g. "J4")
    offset: float  # rad from the start position; 0: back to the start
    q: np.ndarray  # the motion's target (active joints)


class Observer(Protocol):
    """Watches the servo loop; never steers it.

    An observer may also define ``on_explore(record)`` (an :class:`ExploreRecord` before every
    exploratory motion), ``on_plan(waypoints, goal)`` (the planned waypoints (n, size) and the
    goal, before the first step and when a followed goal moves), ``on_hold(held)`` (True when
    the loop stops and holds the arm for a pause, False when it resumes) and ``on_end(result)``
    (the :class:`ServoResult`, once the arm is stopped).
    """

    def on_step(self, record: StepRecord) -> None: ...


class StepLog(Observer):
    """Keeps every step record (an observer)."""

    def __init__(self) -> None:
        self.records: list[StepRecord] = []

    def on_step(self, record: StepRecord) -> None:
        self.records.append(record)


class Outcome(enum.Enum):
    """How a run ended."""

    REACHED = "reached"
    STEP_BUDGET = "step budget"
    DIVERGED = "diverged"
    FEATURES_LOST = "features lost"
    STOPPED = "stopped"
    DEGENERATE_JACOBIAN = "degenerate Jacobian"
    FAULT = "fault"  # the arm or a data stream failed (e.g. stale joint states)


@dataclass(frozen=True)
class ServoResult:
    """How a servo run ended: ``outcome`` and, for the reason, what happened (``detail``)."""

    outcome: Outcome
    detail: str
    steps: int
    final_image_error: float
    final_depth_error: float | None
    jacobian: np.ndarray
    waypoints: np.ndarray
    start: np.ndarray
    goal: np.ndarray  # at the end (a goal source's last measure)
    initial_jacobian: np.ndarray | None = None  # the exploratory estimate (None with a model)
    exploring: bool = False  # it ended while exploring the Jacobian, before the first step
    excluded_joints: tuple[str, ...] = ()  # joints left out of the solve: they barely move y
    warnings: tuple[str, ...] = ()  # found at exploration (a weak joint and what to do)

    @property
    def success(self) -> bool:
        return self.outcome is Outcome.REACHED

    @property
    def reason(self) -> str:
        where = " while exploring" if self.exploring else ""
        return self.outcome.value + where + (f": {self.detail}" if self.detail else "")
