"""The UVS loop, the one every run goes through: exploratory Jacobian, then waypoints, solve
J dq = e, execute, Broyden update, convergence steps.

Position mode sends one ``move_to(q + dq)`` per sub-reach; velocity mode commands ``dq / T`` for
``T`` seconds (norm-clipped) and goes straight on to the next command (seed 2.3). A run ends with
an :class:`Outcome` and its reason, the arm stopped, whatever happened.

Long because the loop, its step and the helpers only they use (goal checks, row weights, the
Bezier's up direction, interruptible waits) are one algorithm sharing the loop's state.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Sequence
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PositiveFloat

from uvs.control.broyden import broyden_update
from uvs.control.jacobian import (
    DegenerateJacobianError,
    JacobianConfig,
    check_room,
    explore_jacobian,
    weak_joints,
)
from uvs.control.records import ExploreRecord, Observer, Outcome, ServoResult, StepRecord
from uvs.control.solvers import solve
from uvs.control.stop import StopRequested, StopSignal
from uvs.control.trajectory import convergence_target, waypoints
from uvs.errors import Fault, ParameterError
from uvs.features.layout import FeatureLayout
from uvs.protocols import Arm, FeatureLost, FeatureSource
from uvs.safety import SafeArm, SafetyConfig
from uvs.safety.limits import clip_norm, clip_velocity, limit_step
from uvs.safety.watchdog import WatchedSource

log = logging.getLogger(__name__)


class ServoConfig(BaseModel):
    """Every choice of the servo loop, validated on construction (see ``uvs.errors.validated``)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    mode: Literal["position", "velocity"] = Field(
        "velocity", description="position: move_to per sub-reach; velocity: dq/T for T s"
    )
    solver: Literal["pinv", "qr", "svd", "dls"] = Field(
        "svd", description="how J dq = e is solved (dls: damped least squares)"
    )
    rcond: float = Field(0.01, gt=0, lt=1, description="singular-value cut-off (pinv, qr, svd)")
    damping: PositiveFloat = Field(20.0, description="dls damping (px per rad)")
    depth_weight: PositiveFloat = Field(
        500.0, description="px per metre: weight of depth rows against pixel rows in the solve"
    )
    trajectory: Literal["line", "bezier"] = Field(
        "bezier", description="waypoints on a straight line or a cubic Bezier curve"
    )
    waypoints: int = Field(15, ge=2, le=1000, description="number of waypoints incl. the start")
    bezier_turn: float = Field(0.3, ge=0, le=10, description="how strongly the curve turns")
    bezier_uniformity: float = Field(0.5, ge=0, le=1, description="1 even speed, 0 slow ends")
    alpha: float = Field(0.5, gt=0, le=1, description="Broyden update scale")
    epsilon: PositiveFloat = Field(0.01, description="Broyden denominator guard")
    update_jacobian: bool = True
    step_duration: float = Field(0.3, gt=0, le=10, description="T of a velocity sub-reach (s)")
    max_joint_speed: float = Field(0.5, gt=0, le=10, description="velocity norm limit (rad/s)")
    max_joint_step: float = Field(0.25, gt=0, le=3, description="norm limit of one dq (rad)")
    convergence_steps: bool = True
    convergence_threshold: PositiveFloat = Field(15.0, description="start convergence below (px)")
    success_threshold: PositiveFloat = Field(1.0, description="image error for success (px)")
    depth_threshold: PositiveFloat = Field(0.005, description="depth error for success (m)")
    max_steps: int = Field(100, gt=0, le=100_000, description="step budget of a run")
    divergence_steps: int = Field(
        6, gt=0, le=1000, description="stop after the error grows this many steps in a row"
    )
    lost_wait: float = Field(
        2.0, ge=0, le=60, description="lost features: the arm holds this long for them (s)"
    )
    target_jump: float | None = Field(
        None,
        gt=0,
        le=10000,
        description="a tracked target that moves more image px than this between two steps was "
        "found somewhere else (re-detected on a look-alike as the tool hides it): its last "
        "position is the goal (none: it may move any amount)",
    )


JacobianModel = Callable[[np.ndarray], np.ndarray]


class Servo:
    """Drives an ``Arm`` until the features from ``source`` reach ``goal``.

    The arm is supervised (:class:`~uvs.safety.SafeArm` with ``safety``, unless it already is)
    and the features are watched (:class:`~uvs.safety.watchdog.WatchedSource`): a bad reading,
    a refused command or frozen features end the run as :attr:`Outcome.FAULT`. With
    ``jacobian_model`` (a function of the joint positions) the loop is the model-based servo:
    it uses that Jacobian at every step instead of the Broyden estimate. ``stop`` is checked
    before every motion (and within velocity steps).
    """

    def __init__(
        self,
        arm: Arm,
        source: FeatureSource,
        layout: FeatureLayout,
        config: ServoConfig | None = None,
        observers: Sequence[Observer] = (),
        jacobian_model: JacobianModel | None = None,
        *,
        exploration: JacobianConfig | None = None,
        stop: StopSignal | None = None,
        safety: SafetyConfig | None = None,
    ) -> None:
        if source.size != layout.size:
            raise ParameterError("source", source.size, f"{layout.size} features, as the layout")
        self.arm = SafeArm.around(arm, safety)
        self.layout = layout
        self.config = config or ServoConfig()
        self._weights = self._row_weights()
        self.source = WatchedSource(source, self.arm, self._weights)
        self.exploration = exploration or JacobianConfig()
        self.observers = list(observers)
        self.jacobian_model = jacobian_model
        self.stop = stop or StopSignal()
        self._used: np.ndarray | None = None  # the joints in the solve (None: all)

    def run(
        self, goal: np.ndarray | FeatureSource, jacobian: np.ndarray | None = None
    ) -> ServoResult:
        """Explore the Jacobian (unless ``jacobian`` is given or there is a model), then servo
        to ``goal``.

        ``goal`` is a feature vector, or a source to follow (e.g. trackers on a target region):
        it is measured every step and the waypoints ahead move with it; once it is lost (the
        tool may hide it as it arrives) its last position is the goal. A bad goal, Jacobian or
        exploration range raises ParameterError before anything moves; after that every run
        ends with an :class:`Outcome` and its reason (success, the step budget, divergence,
        lost features, no joint moving the features, a fault, a stop request), the arm stopped,
        and the observers are told the result (``on_end``).
        """
        if not hasattr(goal, "measure"):
            goal = self._goal(goal)
        if jacobian is not None:
            shape = (self.layout.size, len(self.arm.active_joints))
            jacobian = _matrix("jacobian", jacobian, shape)
        try:
            result = self._explore_and_servo(goal, jacobian)
        finally:
            self._halt()
        for observer in self.observers:
            if hasattr(observer, "on_end"):
                observer.on_end(result)
        return result

    def _explore_and_servo(
        self, goal: np.ndarray | FeatureSource, jacobian: np.ndarray | None
    ) -> ServoResult:
        try:
            q0 = self.arm.joint_positions()
        except Exception as exc:
            return self._ended_exploring(exc, goal)
        J0 = jacobian
        if J0 is None and self.jacobian_model is None:
            check_room(q0, self.arm, self.exploration)  # bad input: nothing moved yet
            try:
                J0 = explore_jacobian(
                    self.arm, _Waiting(self), self.exploration, self.stop, self._explore_notify
                )
            except Exception as exc:
                return self._ended_exploring(exc, goal)
            log.info("initial Jacobian %s", J0.tolist())
        if J0 is not None:
            try:
                self._used = self._solvable_joints(J0)
            except DegenerateJacobianError as exc:
                return self._ended_exploring(exc, goal)
        return self._servo(goal, J0)

    def _ended_exploring(self, exc: BaseException, goal: np.ndarray | FeatureSource) -> ServoResult:
        """The result of a run that ended before its first step."""
        goal = goal if isinstance(goal, np.ndarray) else np.full(self.layout.size, np.nan)
        return ServoResult(
            _outcome_of(exc),
            _detail(exc),
            0,
            np.nan,
            None,
            np.zeros((self.layout.size, len(self.arm.active_joints))),
            goal[None],
            goal,
            goal,
            exploring=True,
        )

    def _servo(self, goal: np.ndarray | FeatureSource, jacobian: np.ndarray | None) -> ServoResult:
        cfg, layout = self.config, self.layout
        target_source = goal if hasattr(goal, "measure") else None
        if target_source is not None:
            goal = np.full(layout.size, np.nan)
        y, J = np.full(layout.size, np.nan), np.zeros((layout.size, len(self.arm.active_joints)))
        path, steps, outcome, detail = goal[None], 0, Outcome.STEP_BUDGET, ""
        try:
            q, y = self.arm.joint_positions(), self._measure()[0]
            if target_source is not None:
                goal = self._goal(target_source.measure())
            J = self._jacobian(q, jacobian, y.size)
            planned = waypoints(
                cfg.trajectory,
                y,
                goal,
                cfg.waypoints,
                turn=cfg.bezier_turn,
                uniformity=cfg.bezier_uniformity,
                direction=self._up_direction() if cfg.bezier_turn > 0 else None,
            )
            path, planned_goal, shown_goal, target_hidden = planned, goal, None, False
            ramp = np.linspace(0.0, 1.0, len(planned))[:, None]  # the start stays, the end follows
            index, phase, growing = 1, "waypoint", 0
            error = layout.image_error(goal - y)
            while True:
                if target_source is not None and not target_hidden:
                    try:
                        seen = self._goal(target_source.measure())
                    except FeatureLost as exc:  # e.g. the tool now hides it
                        log.warning("target lost (%s): servoing to its last position", exc)
                        target_hidden = True
                    else:
                        jump = layout.image_error(seen - goal)
                        if cfg.target_jump is not None and jump > cfg.target_jump:
                            log.warning(
                                "the target jumped %.0f px (over servo.target_jump = %g): "
                                "servoing to its last position",
                                jump,
                                cfg.target_jump,
                            )
                            target_hidden = True
                        else:
                            goal = seen
                    path = planned + ramp * (goal - planned_goal)
                if shown_goal is None or layout.image_error(goal - shown_goal) > 1.0:
                    self._plan(path, goal)
                    shown_goal = goal
                if self._reached(goal - y):
                    outcome = Outcome.REACHED
                    break
                if steps == cfg.max_steps:
                    break
                if self.stop.requested:
                    outcome, detail = Outcome.STOPPED, self.stop.reason
                    break
                at_goal = index >= len(path) - 1
                if cfg.convergence_steps and at_goal and error < cfg.convergence_threshold:
                    phase = "convergence"
                target = path[index] if phase == "waypoint" else convergence_target(y, goal)
                record = self._step(q, y, J, target, goal, phase, index, steps + 1)
                steps, q, y, J = record.step, record.q, record.y, record.jacobian
                growing = growing + 1 if record.image_error > error else 0
                error = record.image_error
                index = min(index + 1, len(path) - 1)
                if growing >= cfg.divergence_steps:
                    outcome = Outcome.DIVERGED
                    break
        except Exception as exc:
            outcome, detail = _outcome_of(exc), _detail(exc)
        finally:
            self._halt()
        return ServoResult(
            outcome=outcome,
            detail=detail,
            steps=steps,
            final_image_error=layout.image_error(goal - y),
            final_depth_error=layout.depth_error(goal - y),
            jacobian=J,
            waypoints=path,
            start=path[0],
            goal=goal,
            initial_jacobian=jacobian,
            excluded_joints=self._excluded(),
        )

    def _solvable_joints(self, J: np.ndarray) -> np.ndarray | None:
        """The joints the solve uses: those that move the features (None: all of them).

        Joints whose exploratory column is weak are reported and left out; the run stops only
        when none is left (:class:`DegenerateJacobianError`)."""
        weak = weak_joints(J, self.exploration.min_relative_norm)
        if weak.size == 0:
            return None
        names = [self.arm.joint_names[j] for j in weak]
        norms = np.linalg.norm(J, axis=0)
        if weak.size == J.shape[1]:
            raise DegenerateJacobianError(names, norms, J)
        log.warning(
            "%s barely move the tracked point (column norm %s of %.3g): left out of the solve",
            ", ".join(names),
            ", ".join(f"{norms[j]:.3g}" for j in weak),
            norms.max(),
        )
        used = np.ones(J.shape[1], bool)
        used[weak] = False
        return used

    def _excluded(self) -> tuple[str, ...]:
        if self._used is None:
            return ()
        return tuple(n for n, u in zip(self.arm.joint_names, self._used, strict=True) if not u)

    def _halt(self) -> None:
        """Stop the arm; a driver that cannot stop is logged (the run already has its reason)."""
        try:
            self.arm.stop()
        except Exception as exc:
            log.error("could not stop the arm: %s", exc)

    def _step(
        self,
        q: np.ndarray,
        y: np.ndarray,
        J: np.ndarray,
        target: np.ndarray,
        goal: np.ndarray,
        phase: str,
        index: int,
        step: int,
    ) -> StepRecord:
        """One sub-reach: solve, execute, measure, update J; reported to the observers."""
        cfg, weights = self.config, self._weights
        if self.jacobian_model is not None:
            J = self.jacobian_model(q)
        used = slice(None) if self._used is None else self._used
        solution = solve(
            (weights[:, None] * J)[:, used],
            weights * (target - y),
            cfg.solver,
            rcond=cfg.rcond,
            damping=cfg.damping,
        )
        requested = np.zeros(len(q))
        requested[used] = solution.dq
        dq = limit_step(q, clip_norm(requested, cfg.max_joint_step), self.arm.limits)
        dq_sent, qdot_sent = self._execute(q, dq)
        self.source.expect(J @ dq_sent)

        def hold(held: str, note: str) -> None:  # a waiting / resumed record
            q_now = self.arm.joint_positions()
            zero = np.zeros(len(q))
            self._notify(self._record(step, held, index, q_now, zero, zero, y, target, goal, J))
            log.info("step %d: %s (%s)", step, held, note)

        q_new = self.arm.joint_positions()
        y_new, waited = self._measure(hold)
        if waited:  # the arm held: where it stopped
            q_new = self.arm.joint_positions()
        updated = False
        if self.jacobian_model is None and cfg.update_jacobian and phase == "waypoint":
            J, updated = broyden_update(J, q_new - q, y_new - y, cfg.alpha, cfg.epsilon)
        record = self._record(
            step, phase, index, q_new, dq, requested, y_new, target, goal, J, solution.condition
        )
        record = dataclasses.replace(record, updated=updated, dq_sent=dq_sent, qdot_sent=qdot_sent)
        self._notify(record)
        return record

    def _record(
        self,
        step: int,
        phase: str,
        index: int,
        q: np.ndarray,
        dq: np.ndarray,
        requested: np.ndarray,
        y: np.ndarray,
        target: np.ndarray,
        goal: np.ndarray,
        J: np.ndarray,
        condition: float = np.nan,
    ) -> StepRecord:
        return StepRecord(
            step=step,
            time=self.arm.clock.now(),
            phase=phase,
            mode=self.config.mode,
            waypoint_index=index,
            q=q,
            dq=dq,
            dq_requested=requested,
            y=y,
            target=target,
            goal=goal,
            image_error=self.layout.image_error(goal - y),
            depth_error=self.layout.depth_error(goal - y),
            jacobian=J.copy(),
            condition=condition,
            updated=False,
        )

    def _measure(self, hold: Callable[[str, str], None] | None = None) -> tuple[np.ndarray, bool]:
        """The features and whether the loop waited for them: while they are lost the arm
        holds and the loop waits up to ``lost_wait`` s of the arm's clock for them to come back
        (e.g. the tracker re-detects its target), telling ``hold`` ("waiting", then "resumed")."""
        try:
            return self.source.measure(), False
        except FeatureLost as exc:
            lost = exc
        wait = self.config.lost_wait
        if wait <= 0:
            raise lost
        self.arm.stop()
        if hold is not None:
            hold("waiting", str(lost))
        start = self.arm.clock.now()
        while self.arm.clock.now() - start < wait:
            self._wait(0.05)
            try:
                y = self.source.measure()
            except FeatureLost as exc:
                lost = exc
                continue
            if hold is not None:
                hold("resumed", f"after {self.arm.clock.now() - start:.2f} s")
            return y, True
        raise FeatureLost(f"{lost}; waited {wait:g} s for it")

    def _goal(self, goal: np.ndarray) -> np.ndarray:
        return self.layout.check_target(goal, "goal")

    def _plan(self, path: np.ndarray, goal: np.ndarray) -> None:
        for observer in self.observers:
            if hasattr(observer, "on_plan"):
                observer.on_plan(path, goal)

    def _jacobian(self, q: np.ndarray, jacobian: np.ndarray | None, size: int) -> np.ndarray:
        if self.jacobian_model is not None:
            return _matrix("model Jacobian", self.jacobian_model(q), (size, len(q)))
        if jacobian is None:
            raise ValueError("a Jacobian estimate is needed without a jacobian_model")
        return jacobian

    def _reached(self, e: np.ndarray) -> bool:
        depth = self.layout.depth_error(e)
        return self.layout.image_error(e) <= self.config.success_threshold and (
            depth is None or depth <= self.config.depth_threshold
        )

    def _row_weights(self) -> np.ndarray:
        """Pixel rows weigh 1, depth rows ``depth_weight``: the solve sees one unit (px)."""
        weights = np.ones(self.layout.size)
        for s in self.layout.slots:
            if s.z is not None:
                weights[s.z] = self.config.depth_weight
        return weights

    def _up_direction(self) -> np.ndarray:
        """Image "up" (-v) for every tracked point: the Bezier leaves and arrives vertically."""
        direction = np.zeros(self.layout.size)
        for s in self.layout.slots:
            direction[s.v] = -1.0
        return direction

    def _execute(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Send ``dq``: the joint change and (velocity mode) the velocity the supervisor sent."""
        cfg = self.config
        if cfg.mode == "position":
            return self.arm.move_to(q + dq, blocking=True) - q, None
        qdot = clip_velocity(dq / cfg.step_duration, cfg.max_joint_speed, self.arm.limits.velocity)
        qdot = self.arm.command_velocity(qdot, cfg.step_duration)
        self._wait(cfg.step_duration)
        return qdot * cfg.step_duration, qdot

    def _wait(self, seconds: float, slice_s: float = 0.05) -> None:
        """Sleep ``seconds`` on the arm's clock in slices; a stop request ends the wait (the
        loop then stops the arm)."""
        slices = max(1, round(seconds / slice_s))
        for _ in range(slices):
            self.arm.clock.sleep(seconds / slices)
            if self.stop.requested:
                raise StopRequested(self.stop.reason)

    def _explore_notify(self, record: ExploreRecord) -> None:
        log.debug("exploring %s %+.3f rad", record.joint, record.offset)
        for observer in self.observers:
            if hasattr(observer, "on_explore"):
                observer.on_explore(record)

    def _notify(self, record: StepRecord) -> None:
        log.debug("step %d %s error %.2f px", record.step, record.phase, record.image_error)
        for observer in self.observers:
            observer.on_step(record)


class _Waiting:
    """The servo's features as the exploration measures them: lost features are waited for."""

    def __init__(self, servo: Servo) -> None:
        self.servo, self.size = servo, servo.source.size

    def measure(self) -> np.ndarray:
        return self.servo._measure()[0]


def _outcome_of(exc: BaseException) -> Outcome:
    if isinstance(exc, FeatureLost):
        return Outcome.FEATURES_LOST
    if isinstance(exc, StopRequested):
        return Outcome.STOPPED
    if isinstance(exc, DegenerateJacobianError):
        return Outcome.DEGENERATE_JACOBIAN
    return Outcome.FAULT


def _detail(exc: BaseException) -> str:
    """The reason a run ended on ``exc``; an error that is not a known fault is logged."""
    if isinstance(exc, FeatureLost | StopRequested | DegenerateJacobianError | Fault):
        return str(exc)
    log.debug("the run ended on an unexpected error", exc_info=exc)
    return f"unexpected {type(exc).__name__}: {exc}"


def _matrix(name: str, value: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    J = np.asarray(value, dtype=float)
    if J.shape != shape or not np.all(np.isfinite(J)):
        raise ParameterError(name, value, f"a finite matrix of shape {shape}")
    return J
