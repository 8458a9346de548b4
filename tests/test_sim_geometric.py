"""Tests for the simulation clock and the geometric simulator (SimArm, PointSensor, world)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from uvs.clock import SimClock
from uvs.errors import ParameterError
from uvs.robots import ActiveSubset, wam7
from uvs.sim.geometric import GeometricWorld, PointSensor, SimArm
from uvs.sim.scenes import scene

PERIOD = 0.002
MOVE_SPEED, MOVE_ACCEL = 0.5, 0.5  # SimArm defaults (libbarrett moveTo)
START = (0.0, 0.0, float(np.deg2rad(80.0)))


def _arm(q0=START, velocity_limits=None, **kw) -> SimArm:
    robot = wam7()
    if velocity_limits is not None:
        robot = dataclasses.replace(robot, velocity_limits=tuple(velocity_limits))
    subset = ActiveSubset(robot, (0, 1, 3), locked=np.zeros(7), marker=(0.06, 0.0, 0.15))
    return SimArm(subset, np.array(q0, float), SimClock(PERIOD), **kw)


def _recorder(arm: SimArm) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """Subscribe after the arm: every tick records (time after the tick, q, qdot)."""
    samples: list[tuple[float, np.ndarray, np.ndarray]] = []
    arm.clock.subscribe(
        lambda dt: samples.append(
            (arm.clock.now() + dt, arm.joint_positions(), arm.joint_velocities())
        )
    )
    return samples


def _trapezoid_duration(length: float, v: float, a: float) -> float:
    if length < v * v / a:
        return 2.0 * np.sqrt(length / a)
    return 2.0 * v / a + (length - v * v / a) / v


# ---------------------------------------------------------------- clock


def test_sim_clock_sleep_advances_time_and_ticks():
    clock = SimClock(PERIOD)
    calls: list[float] = []
    clock.subscribe(calls.append)
    assert clock.now() == 0.0
    clock.sleep(0.1)
    assert clock.now() == pytest.approx(0.1, abs=1e-12)
    assert len(calls) == 50
    assert all(dt == PERIOD for dt in calls)
    clock.tick()
    assert len(calls) == 51
    assert clock.now() == pytest.approx(0.102, abs=1e-12)
    clock.sleep(0.0)
    clock.sleep(-1.0)
    assert len(calls) == 51


def test_sim_clock_rejects_bad_period():
    for bad in (0.0, -0.1, float("nan")):
        with pytest.raises(ParameterError):
            SimClock(bad)


# ---------------------------------------------------------------- move_to


@pytest.mark.parametrize(
    "delta",
    [
        (0.4, -0.3, 0.5),  # long: reaches full speed
        (0.05, 0.0, -0.08),  # short: triangular profile
        (0.0, 0.6, 0.0),  # one joint
    ],
)
def test_move_to_reaches_goal_with_trapezoid_duration(delta):
    arm = _arm()
    q0 = arm.joint_positions()
    goal = q0 + np.array(delta)
    t0 = arm.clock.now()
    arm.move_to(goal)
    elapsed = arm.clock.now() - t0
    np.testing.assert_array_equal(arm.joint_positions(), goal)
    np.testing.assert_array_equal(arm.joint_velocities(), 0.0)
    length = float(np.linalg.norm(goal - q0))
    # all joints are limited to 1.5 rad/s: the joint-norm speed 0.5 never exceeds them
    expected = _trapezoid_duration(length, MOVE_SPEED, MOVE_ACCEL)
    assert expected - 1e-9 <= elapsed <= expected + PERIOD + 1e-9
    # the goal is held afterwards
    arm.clock.sleep(0.5)
    np.testing.assert_array_equal(arm.joint_positions(), goal)


def test_move_to_reaches_goal_bit_exactly():
    arm = _arm(q0=(0.3, 0.0, 1.0))
    goal = np.array([1e-20, 0.0, 1e-17])  # 0.3 + (1e-20 - 0.3) rounds to 0.0
    arm.move_to(goal)
    np.testing.assert_array_equal(arm.joint_positions(), goal)


def test_move_to_respects_per_joint_velocity_limits():
    limits = np.array([0.3, 0.1, 0.2])
    arm = _arm(velocity_limits=(0.3, 0.1, 1.0, 0.2, 1.0, 1.0, 1.0))
    samples = _recorder(arm)
    q0 = arm.joint_positions()
    goal = q0 + np.array([0.5, 0.6, -0.7])
    t0 = arm.clock.now()
    arm.move_to(goal)
    elapsed = arm.clock.now() - t0
    np.testing.assert_array_equal(arm.joint_positions(), goal)

    delta = np.abs(goal - q0)
    length = float(np.linalg.norm(goal - q0))
    # along the line, joint j moves at v |delta_j| / L: the fastest joint sets v
    v = min(MOVE_SPEED, float(np.min(limits * length / delta)))
    assert v < MOVE_SPEED  # the per-joint limit binds in this test
    expected = _trapezoid_duration(length, v, MOVE_ACCEL)
    assert expected - 1e-9 <= elapsed <= expected + PERIOD + 1e-9

    qdots = np.array([s[2] for s in samples])
    assert np.all(np.abs(qdots) <= limits + 1e-9)
    # the binding joint does reach its limit (the profile is not needlessly slow)
    assert np.max(np.abs(qdots[:, 1])) == pytest.approx(0.1, rel=1e-6)
    # positions agree with the velocities: no joint ever moves faster than its limit
    qs = np.array([q0] + [s[1] for s in samples])
    assert np.all(np.abs(np.diff(qs, axis=0)) / PERIOD <= limits * (1 + 1e-6))
    # and the motion is along the straight joint-space line
    u = (goal - q0) / length
    off_line = (qs - q0) - np.outer((qs - q0) @ u, u)
    assert np.max(np.abs(off_line)) < 1e-12


def test_move_to_speed_profile_is_trapezoidal():
    arm = _arm()
    samples = _recorder(arm)
    goal = arm.joint_positions() + np.array([0.6, 0.5, 0.4])
    arm.move_to(goal)
    speeds = np.array([np.linalg.norm(s[2]) for s in samples])
    assert np.max(speeds) == pytest.approx(MOVE_SPEED, rel=1e-9)
    assert np.all(np.abs(np.diff(speeds)) <= MOVE_ACCEL * PERIOD + 1e-9)


def test_move_to_outside_limits_raises_and_does_not_move():
    arm = _arm()
    q0, t0 = arm.joint_positions(), arm.clock.now()
    for bad in ([0.0, 2.5, 1.0], [-2.7, 0.0, 1.0], [0.0, 0.0, np.nan], [0.0, 0.0]):
        with pytest.raises(ParameterError) as info:
            arm.move_to(np.array(bad))
        assert info.value.name == "q"
    arm.clock.sleep(0.2)
    np.testing.assert_array_equal(arm.joint_positions(), q0)
    assert arm.clock.now() == pytest.approx(t0 + 0.2)
    assert arm.violations == 0


def test_move_to_after_velocity_command_holds_the_goal():
    arm = _arm()
    arm.command_velocity(np.array([0.2, 0.0, 0.0]))
    arm.clock.sleep(0.3)
    goal = arm.joint_positions() + np.array([0.0, 0.1, 0.0])
    arm.move_to(goal)
    arm.clock.sleep(0.5)
    np.testing.assert_array_equal(arm.joint_positions(), goal)


def test_sim_arm_rejects_start_outside_limits():
    with pytest.raises(ParameterError) as info:
        _arm(q0=(0.0, 2.1, 0.0))
    assert info.value.name == "q0"


# ---------------------------------------------------------------- velocity control


def test_command_velocity_follows_rate_after_ramp():
    accel = 10.0
    arm = _arm(acceleration=accel)
    qdot = np.array([0.2, -0.1, 0.3])
    q0 = arm.joint_positions()
    arm.command_velocity(qdot)
    T = 0.4
    arm.clock.sleep(T)
    # from rest each joint ramps at ``accel`` and lags qdot |qdot| / (2 accel) behind
    lag = qdot * np.abs(qdot) / (2 * accel)
    np.testing.assert_allclose(
        arm.joint_positions() - q0, qdot * T - lag, atol=float(np.max(np.abs(qdot))) * PERIOD
    )
    np.testing.assert_allclose(arm.joint_velocities(), qdot, atol=1e-12)
    # once settled, position changes exactly at the commanded rate
    q1 = arm.joint_positions()
    arm.clock.sleep(0.5)
    np.testing.assert_allclose(arm.joint_positions() - q1, qdot * 0.5, atol=1e-9)
    assert arm.violations == 0


def test_command_velocity_ramp_respects_acceleration():
    accel = 4.0
    arm = _arm(acceleration=accel)
    samples = _recorder(arm)
    arm.command_velocity(np.array([0.8, -0.8, 0.4]))
    arm.clock.sleep(0.4)
    arm.command_velocity(np.array([-0.8, 0.8, 0.0]))
    arm.clock.sleep(0.6)
    qdots = np.array([s[2] for s in samples])
    assert np.all(np.abs(np.diff(qdots, axis=0)) <= accel * PERIOD + 1e-12)
    np.testing.assert_allclose(qdots[-1], [-0.8, 0.8, 0.0], atol=1e-12)


def test_over_limit_velocity_is_clipped_and_counted():
    arm = _arm()  # 1.5 rad/s on every joint
    arm.command_velocity(np.array([3.0, -0.2, -2.0]))
    assert arm.violations == 1
    arm.clock.sleep(0.5)
    np.testing.assert_allclose(arm.joint_velocities(), [1.5, -0.2, -1.5], atol=1e-12)
    arm.command_velocity(np.array([1.5, 0.0, 0.0]))  # at the limit is allowed
    assert arm.violations == 1


def test_driving_into_a_joint_limit_stops_there():
    arm = _arm(q0=(2.5, 0.0, 1.0))
    samples = _recorder(arm)
    upper = arm.limits.upper
    arm.command_velocity(np.array([0.5, 0.1, 0.0]))
    arm.clock.sleep(1.0)
    qs = np.array([s[1] for s in samples])
    assert np.all(qs <= upper) and np.all(qs >= arm.limits.lower)
    q = arm.joint_positions()
    assert q[0] == upper[0]
    assert arm.violations >= 1
    # the joint at its limit has stopped; the other joint keeps going
    assert arm.joint_velocities()[0] == 0.0
    assert arm.joint_velocities()[1] == pytest.approx(0.1)
    arm.clock.sleep(0.5)
    assert arm.joint_positions()[0] == upper[0]


def test_stop_holds_position():
    arm = _arm()
    arm.command_velocity(np.array([0.3, 0.2, -0.1]))
    arm.clock.sleep(0.3)
    arm.stop()
    q = arm.joint_positions()
    np.testing.assert_array_equal(arm.joint_velocities(), 0.0)
    arm.clock.sleep(1.0)
    np.testing.assert_array_equal(arm.joint_positions(), q)
    # stop also cancels a non-blocking move
    arm.move_to(q + 0.3, blocking=False)
    arm.clock.sleep(0.2)
    arm.stop()
    q = arm.joint_positions()
    arm.clock.sleep(1.0)
    np.testing.assert_array_equal(arm.joint_positions(), q)


def test_non_finite_velocity_command_rejected():
    arm = _arm()
    with pytest.raises(ParameterError):
        arm.command_velocity(np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ParameterError):
        arm.command_velocity(np.zeros(2))


# ---------------------------------------------------------------- point sensor


def _fd_jacobian(f, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    return np.column_stack([(f(q + h * e) - f(q - h * e)) / (2 * h) for e in np.eye(q.size)])


@pytest.mark.parametrize("cameras,depth", [(2, False), (1, True), (2, True)])
def test_true_jacobian_matches_finite_differences(cameras, depth):
    sc = scene("3dof")
    world = GeometricWorld.build(sc, cameras=cameras, depth=depth, pixel_noise=0.0)
    sensor = world.sensor
    assert sensor.size == cameras * (3 if depth else 2)
    rng = np.random.default_rng(20)
    for _ in range(10):
        q = sc.sample_joints(rng)
        J = sensor.true_jacobian(q)
        fd = _fd_jacobian(sensor.true_features, q)
        assert J.shape == (sensor.size, 3)
        np.testing.assert_allclose(J, fd, rtol=1e-5, atol=1e-5 * np.abs(fd).max())


def test_true_features_are_projections_of_the_marker():
    sc = scene("3dof")
    world = GeometricWorld.build(sc, cameras=2, depth=True, pixel_noise=0.0)
    q = sc.start_active()
    subset = sc.subset()
    T = subset.chain.fk(subset.expand(q))
    X = T[:3, :3] @ np.array(sc.marker) + T[:3, 3]
    y = world.sensor.true_features(q)
    for k, cam in enumerate(world.sensor.cameras):
        x = cam.K @ cam.R @ (X - cam.C)
        np.testing.assert_allclose(y[3 * k : 3 * k + 2], x[:2] / x[2], atol=1e-9)
        assert y[3 * k + 2] == pytest.approx((cam.R @ (X - cam.C))[2])


def test_measure_without_noise_or_latency_is_exact():
    world = GeometricWorld.build(scene("3dof"), pixel_noise=0.0)
    world.arm.command_velocity(np.array([0.1, 0.2, -0.1]))
    world.clock.sleep(0.3)
    np.testing.assert_allclose(
        world.sensor.measure(), world.sensor.true_features(world.arm.joint_positions()), atol=1e-9
    )


def test_latency_reports_the_earlier_position():
    latency = 0.1
    world = GeometricWorld.build(scene("3dof"), pixel_noise=0.0, latency=latency)
    arm, sensor = world.arm, world.sensor
    qdot = np.array([0.2, -0.15, 0.25])
    arm.command_velocity(qdot)
    arm.clock.sleep(0.3)  # ramp (0.025 s) long finished, > latency of history
    for _ in range(5):
        q_now = arm.joint_positions()
        expected = sensor.true_features(q_now - qdot * latency)
        np.testing.assert_allclose(sensor.measure(), expected, atol=1e-6)
        # and it is noticeably different from the current features
        assert np.max(np.abs(sensor.true_features(q_now) - expected)) > 1.0
        arm.clock.sleep(0.07)


def test_pixel_and_depth_noise_statistics():
    for cameras, depth in ((2, False), (1, True)):
        world = GeometricWorld.build(
            scene("3dof"),
            cameras=cameras,
            depth=depth,
            pixel_noise=0.5,
            depth_noise=0.002,
            rng=np.random.default_rng(21),
        )
        truth = world.sensor.true_features(world.arm.joint_positions())
        samples = np.array([world.sensor.measure() for _ in range(3000)])
        std = samples.std(axis=0)
        mean = samples.mean(axis=0)
        expected = np.full(world.sensor.size, 0.5)
        if depth:
            expected[2::3] = 0.002
        np.testing.assert_allclose(std, expected, rtol=0.08)
        np.testing.assert_allclose(mean, truth, atol=float(4 * expected.max() / np.sqrt(3000)))


def test_point_sensor_rejects_bad_noise():
    arm = _arm()
    cams = scene("3dof").cameras(1)
    for kw in ({"pixel_noise": -1.0}, {"depth_noise": np.nan}, {"latency": -0.1}):
        with pytest.raises(ParameterError):
            PointSensor(arm, cams, **kw)


# ---------------------------------------------------------------- world


def _visible(world: GeometricWorld, q: np.ndarray, margin: float = 20.0) -> bool:
    X = world.scene.subset().marker_position(q)
    for cam in world.sensor.cameras:
        Xc = cam.R @ (X - cam.C)
        if Xc[2] <= 0.1:
            return False
        x = cam.K @ Xc
        u, v = x[:2] / x[2]
        if not (margin <= u <= cam.width - 1 - margin and margin <= v <= cam.height - 1 - margin):
            return False
    return True


@pytest.mark.parametrize("name", ["2dof", "3dof"])
def test_sample_target_is_visible_far_and_reproducible(name):
    sc = scene(name)
    world = GeometricWorld.build(sc, pixel_noise=0.0)
    start = world.sensor.true_features(world.arm.joint_positions())
    lows, highs = np.array(sc.target_ranges).T
    for seed in range(5):
        for min_distance in (30.0, 120.0):
            q, y = world.sample_target(np.random.default_rng(seed), min_distance=min_distance)
            assert np.all(q >= lows) and np.all(q <= highs)
            assert _visible(world, q)
            np.testing.assert_allclose(y, world.sensor.true_features(q))
            pixel_gaps = np.hypot(*(y - start).reshape(-1, 2).T)
            assert np.max(pixel_gaps) >= min_distance
            q2, y2 = world.sample_target(np.random.default_rng(seed), min_distance=min_distance)
            np.testing.assert_array_equal(q, q2)
            np.testing.assert_array_equal(y, y2)
    a, _ = world.sample_target(np.random.default_rng(1))
    b, _ = world.sample_target(np.random.default_rng(2))
    assert not np.allclose(a, b)
    # the arm was not moved by sampling
    np.testing.assert_array_equal(world.arm.joint_positions(), sc.start_active())


def test_sample_target_gives_up_when_impossible():
    world = GeometricWorld.build(scene("3dof"), pixel_noise=0.0)
    with pytest.raises(RuntimeError):
        world.sample_target(np.random.default_rng(0), min_distance=1e6, tries=20)
