"""The UVS loop, the one every run goes through: exploratory Jacobian, then waypoints, the control
law's step (:mod:`uvs.control.law`: solve J dq = e, limits), execute, its Broyden update,
convergence steps.

Position mode sends one ``move_to(q + dq)`` per sub-reach; velocity mode commands ``dq / T`` for
``T`` seconds (norm-clipped) and goes straight on to the next command (seed 2.3). The run's
:class:`~uvs.control.stop.RunSignal` is checked before every motion and within velocity steps.
A run ends with an :class:`Outcome` and its reason, the arm stopped, whatever happened.

Long because the loop, its step and what only they use (goal following and checks, records,
waits for lost features, pauses and stops) are one algorithm sharing the loop's state.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Sequence

import numpy as np

from uvs.control.config import ServoConfig
from uvs.control.goal import MovingGoal
from uvs.control.jacobian import (
    DegenerateJacobianError,
    JacobianConfig,
    check_room,
    explore_jacobian,
    solvable_joints,
    weak_joint_warning,
)
from uvs.control.law import ControlLaw, row_weights
from uvs.control.records import ExploreRecord, Observer, Outcome, ServoResult, StepRecord
from uvs.control.stop import RunSignal, StopRequested
from uvs.control.trajectory import convergence_target, waypoints
from uvs.errors import Fault, ParameterError
from uvs.features.layout import FeatureLayout
from uvs.protocols import Arm, FeatureLost, FeatureSource
from uvs.safety import SafeArm, SafetyConfig
from uvs.safety.limits import clip_velocity
from uvs.safety.watchdog import WatchedSource

log = logging.getLogger(__name__)

HOLD_POLL = 0.05  # s of the arm's clock between two looks at a paused run's signal
JacobianModel = Callable[[np.ndarray], np.ndarray]


class Servo:
    """Drives an ``Arm`` until the features from ``source`` reach ``goal``.

    The arm is supervised (:class:`~uvs.safety.SafeArm` with ``safety``, unless it already is)
    and the features are watched (:class:`~uvs.safety.watchdog.WatchedSource`): a bad reading,
    a refused command or frozen features end the run as :attr:`Outcome.FAULT`. With
    ``jacobian_model`` (a function of the joint positions) the loop is the model-based servo:
    it uses that Jacobian at every step instead of the Broyden estimate. Each step's joint
    step and Jacobian update come from the :class:`~uvs.control.law.ControlLaw`. ``stop`` (the
    run's :class:`~uvs.control.stop.RunSignal`) is checked before every motion and within
    velocity steps: a stop ends the run; while paused the arm is stopped and held (observers'
    ``on_hold(True)``, then ``on_hold(False)``) and the run resumes where it was.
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
        stop: RunSignal | None = None,
        safety: SafetyConfig | None = None,
    ) -> None:
        if source.size != layout.size:
            raise ParameterError("source", source.size, f"{layout.size} features, as the layout")
        self.arm = SafeArm.around(arm, safety)
        self.layout = layout
        self.config = config or ServoConfig()
        weights = row_weights(layout, self.config.depth_weight)
        self.source = WatchedSource(source, self.arm, weights)
        self.law = ControlLaw(self.config, self.arm.limits, weights)
        self.exploration = exploration or JacobianConfig()
        self.observers = list(observers)
        self.jacobian_model = jacobian_model
        self.stop = stop or RunSignal()
        self.warnings: tuple[str, ...] = ()  # found at exploration, for the result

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
            goal = self.layout.check_target(goal, "goal")
        if jacobian is not None:
            shape = (self.layout.size, len(self.arm.active_joints))
            jacobian = _matrix("jacobian", jacobian, shape)
        try:
            result = self._explore_and_servo(goal, jacobian)
        finally:
            self._halt()
        self._tell("on_end", result)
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
                    self.arm, _Waiting(self), self.exploration, self._check, self._explore_notify
                )
            except Exception as exc:
                return self._ended_exploring(exc, goal)
            log.info("initial Jacobian %s", J0.tolist())
        if J0 is not None:
            try:
                used = solvable_joints(J0, self.arm.joint_names, self.exploration.min_relative_norm)
                self.law = dataclasses.replace(self.law, used=used)
                warning = weak_joint_warning(J0, self.arm.joint_names, self.exploration)
                if warning is not None:
                    log.warning("%s", warning)
                    self.warnings = (warning,)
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
        moving = MovingGoal(goal, layout, cfg.target_jump) if hasattr(goal, "measure") else None
        if moving is not None:
            goal = np.full(layout.size, np.nan)
        y, J = np.full(layout.size, np.nan), np.zeros((layout.size, len(self.arm.active_joints)))
        path, steps, outcome, detail = goal[None], 0, Outcome.STEP_BUDGET, ""
        try:
            q, y = self.arm.joint_positions(), self._measure()[0]
            if moving is not None:
                goal = moving.measure()
            J = self._jacobian(q, jacobian, y.size)
            planned = waypoints(
                cfg.trajectory,
                y,
                goal,
                cfg.waypoints,
                turn=cfg.bezier_turn,
                uniformity=cfg.bezier_uniformity,
                direction=_up_direction(layout) if cfg.bezier_turn > 0 else None,
            )
            path, planned_goal, shown_goal = planned, goal, None
            ramp = np.linspace(0.0, 1.0, len(planned))[:, None]  # the start stays, the end follows
            index, phase, growing = 1, "waypoint", 0
            error = layout.image_error(goal - y)
            while True:
                if moving is not None and not moving.hidden:
                    goal = moving.follow(goal)
                    path = planned + ramp * (goal - planned_goal)
                if shown_goal is None or layout.image_error(goal - shown_goal) > 1.0:
                    self._tell("on_plan", path, goal)
                    shown_goal = goal
                if self._reached(goal - y):
                    outcome = Outcome.REACHED
                    break
                if steps == cfg.max_steps:
                    break
                self._pause()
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
            warnings=self.warnings,
        )

    def _excluded(self) -> tuple[str, ...]:
        used = self.law.used
        if used is None:
            return ()
        return tuple(n for n, u in zip(self.arm.joint_names, used, strict=True) if not u)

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
        """One sub-reach: the law's step, execute, measure, the law's update of J; reported to
        the observers."""
        if self.jacobian_model is not None:
            J = self.jacobian_model(q)
        command = self.law.step(q, y, J, target)
        dq_sent, qdot_sent = self._execute(q, command.dq)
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
        if self.jacobian_model is None and phase == "waypoint":
            J, updated = self.law.update(J, q_new - q, y_new - y)
        record = self._record(
            step,
            phase,
            index,
            q_new,
            command.dq,
            command.requested,
            y_new,
            target,
            goal,
            J,
            command.condition,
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

    def _execute(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Send ``dq``: the joint change and (velocity mode) the velocity the supervisor sent."""
        cfg = self.config
        if cfg.mode == "position":
            return self.arm.move_to(q + dq, blocking=True) - q, None
        qdot = clip_velocity(dq / cfg.step_duration, cfg.max_joint_speed, self.arm.limits.velocity)
        qdot = self.arm.command_velocity(qdot, cfg.step_duration)
        self._wait(cfg.step_duration, lambda rest: self.arm.command_velocity(qdot, rest))
        return qdot * cfg.step_duration, qdot

    def _wait(
        self, seconds: float, resume: Callable[[float], None] | None = None, slice_s: float = 0.05
    ) -> None:
        """Sleep ``seconds`` on the arm's clock in slices, checking the run's signal after each
        (:meth:`_check`); after a pause ``resume`` is given the seconds left (velocity steps
        command the rest of their motion)."""
        slices = max(1, round(seconds / slice_s))
        for i in range(1, slices + 1):
            self.arm.clock.sleep(seconds / slices)
            if self._check() and resume is not None and i < slices:
                resume(seconds * (slices - i) / slices)

    def _check(self) -> bool:
        """Hold while the run is paused (:meth:`_pause`); raise :class:`StopRequested` once a
        stop is requested (the loop then stops the arm). True when it held."""
        held = self._pause()
        if self.stop.requested:
            raise StopRequested(self.stop.reason)
        return held

    def _pause(self) -> bool:
        """While the run is paused: stop the arm and wait on its clock (a simulated world goes
        on, the GUI sees it) until resumed or stopped. True when it held."""
        if not self.stop.paused:
            return False
        log.info("paused: the arm holds")
        self.arm.stop()
        self._tell("on_hold", True)
        while self.stop.paused:
            self.arm.clock.sleep(HOLD_POLL)
        log.info("stopping" if self.stop.requested else "resumed")
        self._tell("on_hold", False)
        return True

    def _explore_notify(self, record: ExploreRecord) -> None:
        log.debug("exploring %s %+.3f rad", record.joint, record.offset)
        self._tell("on_explore", record)

    def _notify(self, record: StepRecord) -> None:
        log.debug("step %d %s error %.2f px", record.step, record.phase, record.image_error)
        self._tell("on_step", record)

    def _tell(self, hook: str, *args: object) -> None:
        """Call ``hook`` on every observer that has it."""
        for observer in self.observers:
            method = getattr(observer, hook, None)
            if method is not None:
                method(*args)


def _up_direction(layout: FeatureLayout) -> np.ndarray:
    """Image "up" (-v) for every tracked point: the Bezier leaves and arrives vertically."""
    direction = np.zeros(layout.size)
    for s in layout.slots:
        direction[s.v] = -1.0
    return direction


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
