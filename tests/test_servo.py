"""Tests for the servo loop, the exploratory Jacobian and the safety limits on the geometric sim."""

from __future__ import annotations

import dataclasses
import types

import numpy as np
import pydantic
import pytest

from uvs.clock import OBSERVING
from uvs.control.jacobian import JacobianConfig, explore_jacobian, weak_joints
from uvs.control.records import Outcome, StepLog, StepRecord
from uvs.control.servo import Servo, ServoConfig
from uvs.control.stop import RunSignal
from uvs.errors import ConfigError, ParameterError, validated
from uvs.protocols import FeatureLost, JointLimits
from uvs.safety.limits import clip_velocity, limit_step
from uvs.sim.geometric import GeometricWorld
from uvs.sim.scenes import ServoScene, scene

DELTA = 0.15


def _world(cameras=2, depth=False, noise=0.5, seed=3, sc: ServoScene | None = None):
    return GeometricWorld.build(
        sc or scene("3dof"),
        cameras=cameras,
        depth=depth,
        pixel_noise=noise,
        rng=np.random.default_rng(seed),
    )


def _pixel_error(e: np.ndarray, per_point: int) -> float:
    """Largest image distance over the cameras' points (independent of FeatureLayout)."""
    e = np.asarray(e).reshape(-1, per_point)
    return float(np.max(np.hypot(e[:, 0], e[:, 1])))


class RecordingArm:
    """Delegates to a SimArm and records every move_to target."""

    def __init__(self, arm):
        self._arm = arm
        self.targets: list[np.ndarray] = []

    def __getattr__(self, name):
        return getattr(self._arm, name)

    def move_to(self, q, blocking=True):
        self.targets.append(np.array(q, float))
        self._arm.move_to(q, blocking)


class RecordingSource:
    """Delegates to a sensor and records (q at measurement, measurement)."""

    def __init__(self, sensor, arm):
        self._sensor, self._arm = sensor, arm
        self.size = sensor.size
        self.samples: list[tuple[np.ndarray, np.ndarray]] = []

    def measure(self):
        y = self._sensor.measure()
        self.samples.append((self._arm.joint_positions(), y))
        return y


# ---------------------------------------------------------------- exploration


@pytest.mark.parametrize("cameras,depth", [(2, False), (1, True)])
def test_explore_jacobian_matches_analytic(cameras, depth):
    world = _world(cameras=cameras, depth=depth, noise=0.0)
    if depth:
        world.sensor.depth_noise = 0.0
    q0 = world.arm.joint_positions()
    J = explore_jacobian(world.arm, world.sensor, JacobianConfig(delta=DELTA))
    J_true = world.sensor.true_jacobian(q0)
    assert J.shape == J_true.shape == (world.sensor.size, 3)
    assert np.linalg.norm(J - J_true) / np.linalg.norm(J_true) < 0.05
    col_err = np.linalg.norm(J - J_true, axis=0) / np.linalg.norm(J_true, axis=0)
    assert np.all(col_err < 0.05)
    np.testing.assert_array_equal(world.arm.joint_positions(), q0)


def test_explore_jacobian_order_and_central_differences():
    world = _world(noise=0.5)
    arm = RecordingArm(world.arm)
    source = RecordingSource(world.sensor, world.arm)
    q0 = world.arm.joint_positions()
    J = explore_jacobian(arm, source, JacobianConfig(delta=DELTA))

    expected = []
    for j in (2, 1, 0):  # most distal first: J4, J2, J1
        e = np.eye(3)[j]
        expected += [q0 + DELTA * e, q0 - DELTA * e, q0]
    assert len(arm.targets) == len(expected)
    for got, want in zip(arm.targets, expected, strict=True):
        np.testing.assert_allclose(got, want, atol=1e-15)

    # one measurement at each exploratory position, then eq. 3.6 column by column
    assert len(source.samples) == 6
    for k, j in enumerate((2, 1, 0)):
        (q_plus, y_plus), (q_minus, y_minus) = source.samples[2 * k], source.samples[2 * k + 1]
        np.testing.assert_allclose(q_plus, expected[3 * k], atol=1e-12)
        np.testing.assert_allclose(q_minus, expected[3 * k + 1], atol=1e-12)
        np.testing.assert_allclose(J[:, j], (y_plus - y_minus) / (2 * DELTA), rtol=1e-12)
    np.testing.assert_array_equal(world.arm.joint_positions(), q0)


def test_a_joint_that_does_not_move_the_point_is_left_out():
    # hand straight above the shoulder, marker on the tool axis: joint 1 spins it in place
    sc = dataclasses.replace(scene("3dof"), start=(0.0,) * 7, marker=(0.0, 0.0, 0.15))
    world = _world(noise=0.5, sc=sc)
    J = explore_jacobian(world.arm, world.sensor, JacobianConfig(delta=DELTA))
    norms = np.linalg.norm(J, axis=0)
    assert norms[0] < 0.02 * norms[1:].max()  # J1's column is noise
    np.testing.assert_array_equal(weak_joints(J, 0.02), [0])

    log = StepLog()
    result = Servo(world.arm, world.sensor, world.layout, ServoConfig(max_steps=5), [log]).run(
        world.sample_target(np.random.default_rng(3))[1], jacobian=J
    )
    assert result.excluded_joints == ("J1",)
    assert result.outcome is not Outcome.DEGENERATE_JACOBIAN and log.records
    assert all(r.dq[0] == 0.0 and r.dq_requested[0] == 0.0 for r in log.records)
    assert np.abs(log.records[-1].dq[1:]).max() > 0


def test_no_joint_moving_the_point_ends_the_run_with_the_reason():
    world = _world(noise=0.0)
    y = world.sensor.measure()
    result = Servo(world.arm, world.sensor, world.layout).run(y + 20.0, jacobian=np.zeros((4, 3)))
    assert result.outcome is Outcome.DEGENERATE_JACOBIAN and result.exploring
    assert "no active joint moves" in result.reason and "J1" in result.reason
    assert world.clock.now() == 0.0  # nothing moved


def test_features_that_never_change_end_the_exploration_as_frozen():
    world = _world(noise=0.0)
    frozen = world.sensor.measure()
    source = types.SimpleNamespace(size=world.sensor.size, measure=lambda: frozen.copy())
    result = Servo(world.arm, source, world.layout).run(frozen + 20.0)
    assert result.outcome is Outcome.FAULT and result.exploring
    assert "features frozen" in result.reason


def test_exploration_outside_limits_raises_before_moving():
    with pytest.raises(pydantic.ValidationError, match="delta"):
        JacobianConfig(delta=2.1)  # more than any exploratory motion needs

    near_limit = list(scene("3dof").start)
    near_limit[3] = 3.0  # J4 upper limit 3.1
    world = _world(sc=dataclasses.replace(scene("3dof"), start=tuple(near_limit)))
    arm = RecordingArm(world.arm)
    with pytest.raises(ParameterError) as info:
        explore_jacobian(arm, world.sensor, JacobianConfig(delta=DELTA))
    assert info.value.name == "delta"
    assert "J4" in str(info.value) and "J1" not in str(info.value)
    assert arm.targets == []
    assert world.clock.now() == 0.0


# ---------------------------------------------------------------- safety


def test_clip_velocity_norm_keeps_direction():
    rng = np.random.default_rng(30)
    limits = np.full(3, 100.0)
    for _ in range(50):
        v = rng.normal(size=3) * rng.uniform(0.1, 5.0)
        out = clip_velocity(v, 0.5, limits)
        n = np.linalg.norm(v)
        if n > 0.5:
            assert np.linalg.norm(out) == pytest.approx(0.5)
            np.testing.assert_allclose(out, v * (0.5 / n))
        else:
            np.testing.assert_array_equal(out, v)


def test_clip_velocity_per_joint_limits():
    limits = np.array([0.5, 1.0, 0.2])
    out = clip_velocity(np.array([1.0, 0.1, 0.0]), 10.0, limits)
    np.testing.assert_allclose(out, [0.5, 0.05, 0.0])
    rng = np.random.default_rng(31)
    for _ in range(100):
        v = rng.normal(size=3) * rng.uniform(0.01, 3.0)
        out = clip_velocity(v, 0.6, limits)
        assert np.all(np.abs(out) <= limits + 1e-12)
        assert np.linalg.norm(out) <= 0.6 + 1e-12
        # same direction, only shortened
        s = np.linalg.norm(out) / np.linalg.norm(v)
        assert 0 < s <= 1 + 1e-12
        np.testing.assert_allclose(out, s * v, atol=1e-12)
        # as long as allowed: unchanged, or one constraint is active
        if s < 1:
            active = np.isclose(np.linalg.norm(out), 0.6) or np.any(np.isclose(np.abs(out), limits))
            assert active


def test_clip_velocity_small_vectors_unchanged():
    v = np.array([0.01, -0.02, 0.03])
    np.testing.assert_array_equal(clip_velocity(v, 0.5, np.full(3, 1.5)), v)
    np.testing.assert_array_equal(clip_velocity(np.zeros(3), 0.5, np.full(3, 1.5)), 0.0)


def test_limit_step_stays_inside_with_direction():
    limits = JointLimits(np.array([-2.6, -2.0, -0.9]), np.array([2.6, 2.0, 3.1]), np.ones(3))
    margin = 0.02
    rng = np.random.default_rng(32)
    for _ in range(200):
        q = rng.uniform(limits.lower + margin, limits.upper - margin)
        dq = rng.normal(size=3) * rng.uniform(0.01, 4.0)
        out = limit_step(q, dq, limits, margin)
        new = q + out
        assert np.all(new >= limits.lower + margin - 1e-12)
        assert np.all(new <= limits.upper - margin + 1e-12)
        s = np.linalg.norm(out) / np.linalg.norm(dq)
        assert 0 <= s <= 1 + 1e-12
        np.testing.assert_allclose(out, s * dq, atol=1e-12)
        inside = np.all(q + dq >= limits.lower + margin) and np.all(q + dq <= limits.upper - margin)
        if inside:
            np.testing.assert_array_equal(out, dq)
        else:  # shortened just enough: some joint ends on the margin
            on_margin = np.isclose(new, limits.lower + margin) | np.isclose(
                new, limits.upper - margin
            )
            assert np.any(on_margin)


def test_limit_step_does_not_push_further_past_margin():
    limits = JointLimits(np.array([-1.0, -1.0]), np.array([1.0, 1.0]), np.ones(2))
    q = np.array([0.99, 0.0])  # inside the limit but within the 0.02 margin
    np.testing.assert_array_equal(limit_step(q, np.array([0.1, 0.1]), limits), 0.0)
    back = np.array([-0.1, 0.1])
    np.testing.assert_array_equal(limit_step(q, back, limits), back)


# ---------------------------------------------------------------- servo runs


class RecordChecker:
    """Observer checking every StepRecord against independent computations."""

    def __init__(self, world: GeometricWorld, config: ServoConfig, per_point: int):
        self.world, self.config, self.per_point = world, config, per_point
        self.records: list[StepRecord] = []

    def start(self, J0: np.ndarray | None) -> None:
        """Before a run; ``J0`` is the initial estimate, None for a model-based run."""
        self.records = []
        self.q0 = self.world.arm.joint_positions()
        self.J0 = J0

    def on_step(self, r: StepRecord) -> None:
        """Live checks: the record describes the arm as it is now."""
        arm = self.world.arm
        assert r.step == len(self.records) + 1
        assert r.mode == self.config.mode
        assert r.phase in {"waypoint", "convergence"}
        assert arm.limits.contains(r.q)
        np.testing.assert_array_equal(r.q, arm.joint_positions())
        assert r.time == pytest.approx(arm.clock.now())
        assert r.image_error == pytest.approx(_pixel_error(r.goal - r.y, self.per_point))
        self.records.append(r)

    def finish(self, result) -> None:
        """Checks needing the whole run (initial features are ``result.start``)."""
        cfg = self.config
        assert len(self.records) == result.steps
        last_index = len(result.waypoints) - 1
        q_prev, y_prev, J_prev, t_prev = self.q0, result.start, self.J0, -np.inf
        seen_convergence = False
        for r in self.records:
            assert r.time > t_prev
            if r.phase == "convergence":
                seen_convergence = True
                # only after the last waypoint, towards the halfway point, with a frozen J
                assert r.waypoint_index == last_index
                np.testing.assert_allclose(r.target, (y_prev + r.goal) / 2)
                assert not r.updated
                if self.J0 is not None:
                    np.testing.assert_array_equal(r.jacobian, J_prev)
            else:
                assert not seen_convergence  # never back to waypoints
                np.testing.assert_allclose(r.target, result.waypoints[r.waypoint_index])
                if r.updated:
                    # Broyden (eq. 3.8) with the observed joint and feature changes
                    dq, dy = r.q - q_prev, r.y - y_prev
                    J = J_prev
                    expected = J + cfg.alpha * np.outer(dy - J @ dq, dq) / (dq @ dq + cfg.epsilon)
                    np.testing.assert_allclose(r.jacobian, expected, rtol=1e-10, atol=1e-10)
                elif self.J0 is not None:
                    np.testing.assert_array_equal(r.jacobian, J_prev)
            q_prev, y_prev, J_prev, t_prev = r.q, r.y, r.jacobian, r.time
        if self.records:
            assert self.records[-1].image_error == pytest.approx(result.final_image_error)
        if result.success:
            assert result.reason == "reached"
            assert result.final_image_error <= cfg.success_threshold


@pytest.mark.parametrize("mode", ["position", "velocity"])
def test_servo_reaches_random_targets(mode):
    world = _world(cameras=2, noise=0.5, seed=40)
    config = ServoConfig(mode=mode)
    checker = RecordChecker(world, config, per_point=2)
    start = world.scene.start_active()
    rng = np.random.default_rng(41)
    n_targets, successes, convergence_runs, updates = 20, 0, 0, 0
    for _ in range(n_targets):
        world.arm.move_to(start)
        _, goal = world.sample_target(rng)
        J = explore_jacobian(world.arm, world.sensor, JacobianConfig(delta=DELTA))
        checker.start(J)
        result = Servo(world.arm, world.sensor, world.layout, config, [checker]).run(goal, J)
        checker.finish(result)
        successes += result.success
        convergence_runs += any(r.phase == "convergence" for r in checker.records)
        updates += sum(r.updated for r in checker.records)
        if result.success:
            # the true (noise-free) position is close to the goal too
            y_true = world.sensor.true_features(world.arm.joint_positions())
            assert _pixel_error(goal - y_true, 2) <= 1.0 + 4 * 0.5
        # the arm was stopped at the end
        np.testing.assert_array_equal(world.arm.joint_velocities(), 0.0)
    assert successes >= n_targets - 1
    assert convergence_runs > 0  # the convergence phase was exercised
    assert updates > n_targets  # and so were the Broyden updates
    assert world.arm.violations == 0


def test_servo_follows_a_target_source_that_moves():
    """The goal as a source: a second arm holds the target, seen by the same cameras, and moves
    mid-run; the servo ends on its new position and re-plans the waypoints once."""
    world, holder = _world(noise=0.0, seed=44), _world(noise=0.0, seed=45)
    rng = np.random.default_rng(46)
    holder.arm.move_to(holder.sample_target(rng)[0])
    q_moved, _ = holder.sample_target(rng)
    plans: list[np.ndarray] = []

    class MoveTheTarget:
        def on_plan(self, _path: np.ndarray, goal: np.ndarray) -> None:
            plans.append(goal)

        def on_step(self, record) -> None:
            if record.step == 3:
                holder.arm.move_to(q_moved)

    J = explore_jacobian(world.arm, world.sensor, JacobianConfig(delta=DELTA))
    config = ServoConfig()
    result = Servo(world.arm, world.sensor, world.layout, config, [MoveTheTarget()]).run(
        holder.sensor, J
    )
    assert result.success, result
    goal = holder.sensor.true_features(q_moved)
    final = world.sensor.true_features(world.arm.joint_positions())
    assert _pixel_error(goal - final, 2) <= config.success_threshold
    assert len(plans) == 2
    np.testing.assert_allclose(plans[-1], goal, atol=1e-9)
    np.testing.assert_allclose(result.waypoints[-1], goal, atol=1e-9)


def test_a_target_source_lost_near_the_end_keeps_its_last_position():
    """The tool hides a tracked target as it arrives: the servo finishes on the last goal."""
    world, holder = _world(noise=0.0, seed=47), _world(noise=0.0, seed=48)
    holder.arm.move_to(holder.sample_target(np.random.default_rng(49))[0])
    last_seen = holder.sensor.measure()

    class HiddenAfterStep5:
        steps = 0

        def on_step(self, record) -> None:
            self.steps = record.step

    counter = HiddenAfterStep5()
    original = holder.sensor.measure

    def measure() -> np.ndarray:
        if counter.steps >= 5:
            raise FeatureLost("the tracker of camera 0 lost its target")
        return original()

    holder.sensor.measure = measure
    J = explore_jacobian(world.arm, world.sensor, JacobianConfig(delta=DELTA))
    result = Servo(world.arm, world.sensor, world.layout, ServoConfig(), [counter]).run(
        holder.sensor, J
    )
    assert result.success and result.steps > 5, result
    np.testing.assert_allclose(result.goal, last_seen, atol=1e-9)


@pytest.mark.parametrize("jump_limit", [40.0, None])
def test_a_target_that_jumps_further_than_target_jump_keeps_its_last_position(
    jump_limit: float | None,
) -> None:
    """A tracked target re-detected on a look-alike 150 px away at step 5 (then there for good):
    with ``target_jump`` the servo finishes on the target's last position; without, on the
    look-alike."""
    world, holder = _world(noise=0.0, seed=50), _world(noise=0.0, seed=51)
    holder.arm.move_to(holder.sample_target(np.random.default_rng(52))[0])
    where = holder.sensor.measure()
    elsewhere = where + np.tile([150.0, 0.0], len(where) // 2)

    class Steps:
        step = 0

        def on_step(self, record) -> None:
            self.step = record.step

    steps = Steps()
    holder.sensor.measure = lambda: where if steps.step < 5 else elsewhere
    J = explore_jacobian(world.arm, world.sensor, JacobianConfig(delta=DELTA))
    config = ServoConfig(target_jump=jump_limit, max_steps=200)
    result = Servo(world.arm, world.sensor, world.layout, config, [steps]).run(holder.sensor, J)
    assert result.steps > 5, result
    np.testing.assert_allclose(result.goal, where if jump_limit else elsewhere, atol=1e-9)


def test_model_based_servo_reaches():
    world = _world(cameras=2, noise=0.5, seed=42)
    config = ServoConfig()
    checker = RecordChecker(world, config, per_point=2)
    start = world.scene.start_active()
    rng = np.random.default_rng(43)
    for _ in range(4):
        world.arm.move_to(start)
        _, goal = world.sample_target(rng)
        checker.start(None)
        servo = Servo(
            world.arm,
            world.sensor,
            world.layout,
            config,
            [checker],
            jacobian_model=world.sensor.true_jacobian,
        )
        result = servo.run(goal, None)
        checker.finish(result)
        assert result.success, result
        assert result.final_image_error <= 1.0
        # the model is used, never a Broyden update
        assert not any(r.updated for r in checker.records)
        q_before = [start] + [r.q for r in checker.records[:-1]]
        for qb, r in zip(q_before, checker.records, strict=True):
            np.testing.assert_allclose(r.jacobian, world.sensor.true_jacobian(qb))
    assert world.arm.violations == 0


def test_depth_features_servo_reaches():
    world = _world(cameras=1, depth=True, noise=0.5, seed=44)
    config = ServoConfig()
    checker = RecordChecker(world, config, per_point=3)
    start = world.scene.start_active()
    rng = np.random.default_rng(45)
    for _ in range(5):
        world.arm.move_to(start)
        _, goal = world.sample_target(rng)
        J = explore_jacobian(world.arm, world.sensor, JacobianConfig(delta=DELTA))
        assert J.shape == (3, 3)
        checker.start(J)
        result = Servo(world.arm, world.sensor, world.layout, config, [checker]).run(goal, J)
        checker.finish(result)
        assert result.success, result
        assert result.final_image_error <= config.success_threshold
        last = checker.records[-1]
        assert result.final_depth_error == pytest.approx(abs(goal[2] - last.y[2]))
        assert result.final_depth_error <= config.depth_threshold
    assert world.arm.violations == 0


def test_depth_threshold_is_part_of_success():
    # depth noise of 1 mm makes a 1 um depth threshold unreachable, whatever the image error
    world = _world(cameras=1, depth=True, noise=0.5, seed=46)
    _, goal = world.sample_target(np.random.default_rng(47))
    J = explore_jacobian(world.arm, world.sensor, JacobianConfig(delta=DELTA))
    config = ServoConfig(depth_threshold=1e-6, max_steps=40)
    result = Servo(world.arm, world.sensor, world.layout, config).run(goal, J)
    assert not result.success
    assert result.final_depth_error > 1e-6


@pytest.mark.parametrize("mode", ["position", "velocity"])
def test_divergence_is_detected_and_arm_stopped(mode):
    world = _world(seed=48)
    _, goal = world.sample_target(np.random.default_rng(49))
    wrong = -world.sensor.true_jacobian(world.arm.joint_positions())
    start_error = _pixel_error(goal - world.sensor.measure(), 2)
    config = ServoConfig(
        mode=mode, update_jacobian=False, convergence_steps=False, waypoints=2, max_steps=60
    )
    records: list[StepRecord] = []

    class Collect:
        def on_step(self, r):
            records.append(r)

    result = Servo(world.arm, world.sensor, world.layout, config, [Collect()]).run(goal, wrong)
    assert not result.success
    assert result.reason == "diverged"
    assert result.steps == config.divergence_steps < config.max_steps
    errors = [start_error] + [r.image_error for r in records]
    assert all(b > a for a, b in zip(errors, errors[1:], strict=False))
    np.testing.assert_array_equal(world.arm.joint_velocities(), 0.0)
    q = world.arm.joint_positions()
    world.clock.sleep(1.0)
    np.testing.assert_array_equal(world.arm.joint_positions(), q)
    assert world.arm.violations == 0


def test_wrong_jacobian_with_waypoints_never_succeeds():
    world = _world(seed=50)
    _, goal = world.sample_target(np.random.default_rng(51))
    wrong = -world.sensor.true_jacobian(world.arm.joint_positions())
    config = ServoConfig(update_jacobian=False, convergence_steps=False, max_steps=40)
    result = Servo(world.arm, world.sensor, world.layout, config).run(goal, wrong)
    assert not result.success
    assert result.reason in {"diverged", "step budget"}
    np.testing.assert_array_equal(world.arm.joint_velocities(), 0.0)
    assert world.arm.violations == 0


# ---------------------------------------------------------------- bad input


def test_bad_goal_rejected_before_moving():
    world = _world()
    J = world.sensor.true_jacobian(world.arm.joint_positions())
    q0, t0 = world.arm.joint_positions(), world.clock.now()
    records: list[StepRecord] = []

    class Collect:
        def on_step(self, r):
            records.append(r)

    servo = Servo(world.arm, world.sensor, world.layout, ServoConfig(), [Collect()])
    good = world.sensor.true_features(q0)
    for bad in (
        np.array([np.nan, 200.0, 300.0, 200.0]),
        np.array([700.0, 200.0, 300.0, 200.0]),  # u beyond the 640-px image
        np.array([300.0, -5.0, 300.0, 200.0]),
        good[:3],
        np.concatenate([good, [1.0]]),
    ):
        with pytest.raises(ParameterError) as info:
            servo.run(bad, J)
        assert info.value.name == "goal"
    assert records == []
    np.testing.assert_array_equal(world.arm.joint_positions(), q0)
    assert world.clock.now() == t0


def test_bad_jacobian_shape_rejected():
    world = _world()
    servo = Servo(world.arm, world.sensor, world.layout)
    goal = world.sensor.true_features(world.arm.joint_positions()) + 10.0
    with pytest.raises(ParameterError) as info:
        servo.run(goal, np.zeros((3, 3)))
    assert info.value.name == "jacobian"


def test_servo_config_reports_every_bad_field():
    with pytest.raises(ConfigError) as info:
        validated(ServoConfig, alpha=0, step_duration=-1, solver="nope", max_joint_speed=0)
    problems = info.value.problems
    fields = {p.split("=", 1)[0] for p in problems}
    assert {"alpha", "step_duration", "solver", "max_joint_speed"} <= fields
    assert len(problems) == 4
    for name in ("alpha", "step_duration", "solver", "max_joint_speed"):
        assert name in str(info.value)


def test_servo_config_bounds():
    assert validated(ServoConfig, alpha=1.0).alpha == 1.0
    with pytest.raises(ConfigError):
        validated(ServoConfig, alpha=1.01)
    with pytest.raises(ConfigError) as info:
        validated(ServoConfig, not_a_field=3)
    assert "not_a_field" in str(info.value)
    with pytest.raises(pydantic.ValidationError):
        ServoConfig(unknown=1)
    defaults = ServoConfig()
    assert defaults.alpha == 0.5 and defaults.epsilon == 0.01


# ---------------------------------------------------------------- one loop: explore, stop, end


def test_run_explores_first_when_no_jacobian_is_given():
    """``Servo.run(goal)`` explores (central differences, as explore_jacobian on a twin world)
    and then servos; the exploratory estimate is in the result."""
    world, twin = _world(seed=5), _world(seed=5)
    expected = explore_jacobian(twin.arm, twin.sensor, JacobianConfig(delta=DELTA))
    goal = world.sample_target(np.random.default_rng(1))[1]
    servo = Servo(world.arm, world.sensor, world.layout, exploration=JacobianConfig(delta=DELTA))
    result = servo.run(goal)
    np.testing.assert_allclose(result.initial_jacobian, expected)
    assert result.outcome is Outcome.REACHED and result.success


def test_forward_differences_use_one_motion_per_joint():
    world = _world(noise=0.0)
    arm = RecordingArm(world.arm)
    q0, y0 = world.arm.joint_positions(), world.sensor.measure()
    J = explore_jacobian(arm, world.sensor, JacobianConfig(delta=DELTA, order="forward"))
    assert len(arm.targets) == 2 * len(q0)  # +delta and back, per joint
    for j in range(len(q0)):
        q = q0.copy()
        q[j] += DELTA
        expected = (world.sensor.true_features(q) - y0) / DELTA
        np.testing.assert_allclose(J[:, j], expected, atol=1e-9)


class StopAt:
    """Requests a stop once step ``step`` is recorded (as the GUI's stop key would)."""

    def __init__(self, stop: RunSignal, step: int):
        self.stop, self.step = stop, step

    def on_step(self, record: StepRecord) -> None:
        if record.step == self.step:
            self.stop.request("user pressed s")


@pytest.mark.parametrize("mode", ["velocity", "position"])
def test_a_stop_request_ends_the_run_at_the_next_check_with_the_arm_stopped(mode: str):
    world = _world()
    goal = world.sample_target(np.random.default_rng(2))[1]
    stop = RunSignal()
    servo = Servo(
        world.arm,
        world.sensor,
        world.layout,
        ServoConfig(mode=mode),
        [StopAt(stop, 2)],
        stop=stop,
    )
    result = servo.run(goal)
    assert result.outcome is Outcome.STOPPED and result.reason == "stopped: user pressed s"
    assert result.steps == 2
    world.clock.sleep(0.5)
    np.testing.assert_allclose(world.arm.joint_velocities(), 0.0, atol=1e-9)


def test_a_stop_requested_during_exploration_moves_nothing_more():
    world = _world()
    arm = RecordingArm(world.arm)
    stop = RunSignal()
    stop.request("shutdown")
    goal = world.sensor.true_features(world.arm.joint_positions()) + 20.0
    result = Servo(arm, world.sensor, world.layout, stop=stop).run(goal)
    assert result.outcome is Outcome.STOPPED and arm.targets == []


class PauseUser:
    """Pauses the run's signal at clock time ``at`` (on a tick, as the GUI's space key within
    the clock's waits) and resumes it (or stops the run, with ``stop``) once the loop held the
    arm ``seconds``; records the arm's joint speed while held and the loop's ``on_hold``
    calls."""

    def __init__(self, world, signal: RunSignal, at: float, seconds: float, stop: bool = False):
        self.world, self.signal, self.at, self.seconds, self.stop = world, signal, at, seconds, stop
        self.held: list[tuple[bool, float]] = []
        self.speeds: list[float] = []
        world.clock.subscribe(self.tick, OBSERVING)

    def tick(self, _dt: float) -> None:
        now = self.world.clock.now()
        if now >= self.at and not self.held:
            self.signal.pause(True)
        elif len(self.held) == 1:  # the loop holds
            self.speeds.append(float(np.abs(self.world.arm.joint_velocities()).max()))
            if now >= self.held[0][1] + self.seconds:
                if self.stop:
                    self.signal.request("quit while paused")
                else:
                    self.signal.pause(False)

    def on_hold(self, held: bool) -> None:
        self.held.append((held, self.world.clock.now()))

    def on_step(self, record: StepRecord) -> None:
        pass


def _paused_run(mode: str, at: float | None, seconds: float = 1.0, stop: bool = False):
    world = _world(noise=0.0)
    goal = world.sample_target(np.random.default_rng(2))[1]
    signal, log = RunSignal(), StepLog()
    user = PauseUser(world, signal, np.inf if at is None else at, seconds, stop)
    servo = Servo(world.arm, world.sensor, world.layout, ServoConfig(mode=mode), [user, log])
    servo.stop = signal
    return servo.run(goal), log.records, user


@pytest.mark.parametrize("at", [0.5, 12.0])  # exploring; servoing
def test_a_paused_run_holds_the_arm_and_resumes_where_it_was(at: float):
    """Position mode (the arm at rest between motions): the run paused for 1 s, exploring or
    servoing, is the run without the pause, step for step, only later."""
    result, records, user = _paused_run("position", at)
    plain, plain_records, _ = _paused_run("position", None)
    assert [h for h, _ in user.held] == [True, False]
    (_, start), (_, end) = user.held
    assert 1.0 <= end - start <= 1.0 + 0.06  # held until resumed (a poll late at most)
    assert user.speeds and max(user.speeds) < 1e-9  # stopped and held while paused
    assert result.success and result.steps == plain.steps
    for a, b in zip(records, plain_records, strict=True):
        np.testing.assert_allclose(a.q, b.q, atol=1e-12)
        np.testing.assert_allclose(a.y, b.y, atol=1e-9)
    assert records[-1].time > plain_records[-1].time + 0.9


def test_a_pause_within_a_velocity_step_stops_the_arm_and_finishes_the_step_after():
    plain, plain_records, _ = _paused_run("velocity", None)
    t = plain_records[2].time + 0.1  # within the 4th step's 0.3 s command
    result, records, user = _paused_run("velocity", t)
    assert [h for h, _ in user.held] == [True, False] and user.held[0][1] < t + 0.06
    assert max(user.speeds[len(user.speeds) // 2 :]) < 1e-9  # braked, then held still
    assert result.success, result.reason
    step, plain_step = records[3], plain_records[3]  # the paused step's whole motion
    np.testing.assert_allclose(step.dq_sent, plain_step.dq_sent, atol=1e-12)  # same command
    moved, plain_moved = step.q - records[2].q, plain_step.q - plain_records[2].q
    np.testing.assert_allclose(moved, plain_moved, atol=0.02 * np.abs(plain_moved).max())


def test_a_stop_while_paused_ends_the_run_with_the_arm_stopped():
    result, records, user = _paused_run("velocity", 12.0, stop=True)
    assert result.outcome is Outcome.STOPPED and result.reason == "stopped: quit while paused"
    assert [h for h, _ in user.held] == [True, False]
    assert records[-1].time < user.held[0][1]  # no step after the pause
    np.testing.assert_allclose(user.world.arm.joint_velocities(), 0.0, atol=1e-9)


def test_a_stopping_run_refuses_a_pause():
    signal = RunSignal()
    assert signal.pause(True) and signal.paused
    signal.request("stop key")
    assert not signal.paused and not signal.pause(True) and not signal.paused
    assert signal.reason == "stop key"


class Hidden:
    """The world's features, lost (FeatureLost) for ``seconds`` of the clock from the first
    measure after step ``at``."""

    def __init__(self, world, at: int, seconds: float):
        self.world, self.at, self.seconds, self.size = world, at, seconds, world.sensor.size
        self.hidden_from: float | None = None
        self.steps = 0

    def on_step(self, record: StepRecord) -> None:
        if record.phase in ("waypoint", "convergence"):
            self.steps = record.step

    def measure(self) -> np.ndarray:
        now = self.world.clock.now()
        if self.steps >= self.at and self.hidden_from is None:
            self.hidden_from = now
        if self.hidden_from is not None and now - self.hidden_from < self.seconds:
            raise FeatureLost("the target is behind the pipe")
        return self.world.sensor.measure()


@pytest.mark.parametrize("mode", ["velocity", "position"])
def test_the_arm_holds_while_the_features_are_lost_and_the_run_resumes(mode):
    world = _world()
    goal = world.sample_target(np.random.default_rng(5))[1]
    source = Hidden(world, at=3, seconds=1.2)
    log = StepLog()
    result = Servo(world.arm, source, world.layout, ServoConfig(mode=mode), [source, log]).run(goal)
    assert result.success, result.reason
    phases = [r.phase for r in log.records]
    waiting, resumed = phases.index("waiting"), phases.index("resumed")
    assert resumed == waiting + 1 and phases.count("waiting") == 1
    held = log.records[waiting], log.records[resumed]
    assert held[1].time - held[0].time == pytest.approx(1.2, abs=0.1)
    np.testing.assert_allclose(held[0].q, held[1].q, atol=1e-9)  # the arm held still
    assert np.all(held[0].dq == 0) and log.records[resumed + 1].phase in ("waypoint", "convergence")
    # the estimate carries on: the step after the wait uses the Jacobian from before it
    np.testing.assert_array_equal(held[1].jacobian, log.records[waiting - 1].jacobian)


def test_features_lost_longer_than_the_wait_end_the_run_with_the_reason():
    world = _world()
    goal = world.sample_target(np.random.default_rng(5))[1]
    source = Hidden(world, at=3, seconds=10.0)
    config = ServoConfig(lost_wait=0.5)
    result = Servo(world.arm, source, world.layout, config, [source]).run(goal)
    assert result.outcome is Outcome.FEATURES_LOST
    assert "behind the pipe" in result.reason and "waited 0.5 s" in result.reason
    assert world.clock.now() - source.hidden_from == pytest.approx(0.5, abs=0.1)
    np.testing.assert_array_equal(world.arm.joint_velocities(), 0.0)


def test_a_7dof_arm_with_its_tool_point_on_the_wrist_axes_servos_on_the_other_five():
    # the marker on the flange axis (J7) with J6 straight: J5 and J7 only spin it in place
    base = scene("7dof")
    start = (*base.start[:4], 0.0, 0.0, 0.0)
    sc = dataclasses.replace(base, start=start, marker=(0.0, 0.0, 0.15))
    reached = 0
    for seed in range(6):
        world = _world(noise=0.0, seed=seed, sc=sc)
        q_goal = world.arm.joint_positions().copy()
        q_goal[[0, 1, 3]] += np.random.default_rng(seed).uniform(-0.3, 0.3, 3)
        goal = world.sensor.true_features(q_goal)
        result = Servo(world.arm, world.sensor, world.layout).run(goal)
        assert result.excluded_joints == ("J5", "J7"), result.reason
        reached += result.success
    assert reached == 6
