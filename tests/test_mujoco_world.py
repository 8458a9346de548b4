"""The MuJoCo world behind the protocols: Arm, privileged point sensor, clocks, servo, bad input."""

from __future__ import annotations

import dataclasses
import functools
import time

import numpy as np
import pytest

from uvs.errors import ParameterError
from uvs.experiments.episode import episode_config, run_episode
from uvs.experiments.tables import run_experiment
from uvs.protocols import Arm, FeatureSource
from uvs.sim.mujoco.world import MujocoWorld
from uvs.sim.scenes import Occluder, scene


def _world(**kw) -> MujocoWorld:
    return MujocoWorld.build(scene("3dof"), pixel_noise=0.0, depth_noise=0.0, **kw)


def test_the_world_implements_the_protocols():
    w = _world(depth=True)
    assert isinstance(w.arm, Arm) and isinstance(w.sensor, FeatureSource)
    assert w.arm.dof == 3 and w.arm.active_joints == (0, 1, 3)
    assert w.arm.joint_names == ("J1", "J2", "J4")
    np.testing.assert_allclose(w.arm.joint_positions(), scene("3dof").start_active(), atol=1e-9)
    assert w.layout.size == 6


@pytest.mark.parametrize("robot", ["wam7", "wam4"])
@pytest.mark.parametrize("name", ["3dof", "3dof-near"])
def test_the_hand_box_faces_the_camera_rig_at_the_start(name, robot):
    sc = dataclasses.replace(scene(name), robot_name=robot)
    w = MujocoWorld.build(sc, hand="box")
    geom = w.arm.model.geom("object").id
    centre, R = w.arm.data.geom_xpos[geom], w.arm.data.geom_xmat[geom].reshape(3, 3)
    toward = np.asarray(sc.rig_center) - centre
    np.testing.assert_allclose(R[:, 0], toward / np.linalg.norm(toward), atol=1e-6)
    # still a rotation, and the box's centre is the scene's marker
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-9)
    np.testing.assert_allclose(centre, w.sensor.point(w.arm.joint_positions()), atol=1e-9)


def test_privileged_sensor_sees_the_model_point():
    w = _world(depth=True)
    w.arm.move_to(w.arm.joint_positions() + np.array([0.2, 0.1, -0.2]))
    w.clock.sleep(0.5)
    q = w.arm.joint_positions()
    np.testing.assert_allclose(w.sensor.measure(), w.sensor.true_features(q), atol=0.05)
    # the true Jacobian matches finite differences of the model's features
    h = 1e-6
    J = np.column_stack(
        [
            (w.sensor.true_features(q + h * e) - w.sensor.true_features(q - h * e)) / (2 * h)
            for e in np.eye(3)
        ]
    )
    np.testing.assert_allclose(w.sensor.true_jacobian(q), J, rtol=1e-5, atol=1e-6)


def test_sensor_latency_delays_the_measurement():
    w = _world(latency=0.1)
    before = w.sensor.measure()
    w.arm.command_velocity(np.array([0.4, 0.0, 0.0]))
    w.clock.sleep(0.05)
    np.testing.assert_allclose(w.sensor.measure(), before, atol=1e-3)  # not seen yet
    w.clock.sleep(0.2)
    assert np.abs(w.sensor.measure() - before).max() > 1.0


def test_realtime_clock_paces_to_wall_time_and_gives_the_same_results():
    fast, paced = _world(), _world(realtime=True)
    for w in (fast, paced):
        w.arm.command_velocity(np.array([0.3, -0.2, 0.2]))
    fast.clock.sleep(0.25)
    start = time.perf_counter()
    paced.clock.sleep(0.25)
    assert time.perf_counter() - start >= 0.24  # never faster than the wall clock
    np.testing.assert_array_equal(fast.arm.joint_positions(), paced.arm.joint_positions())


def test_joint_limits_are_never_exceeded_whatever_is_commanded():
    w = _world()
    lower, upper = w.arm.limits.lower, w.arm.limits.upper
    for qdot in (np.array([5.0, 5.0, 5.0]), np.array([-5.0, -5.0, -5.0])):
        for _ in range(25):
            w.arm.command_velocity(qdot)
            w.clock.sleep(0.2)
            q = w.arm.joint_positions()
            assert np.all(q >= lower) and np.all(q <= upper)
    assert w.arm.violations > 0


@pytest.mark.parametrize(
    "call",
    [
        lambda arm: arm.move_to(np.zeros(2)),
        lambda arm: arm.move_to(np.array([0.0, np.nan, 1.0])),
        lambda arm: arm.move_to(np.array([0.0, 0.0, 3.5])),
        lambda arm: arm.command_velocity(np.zeros(4)),
        lambda arm: arm.command_velocity(np.array([0.1, np.nan, 0.0])),
    ],
    ids=["short", "nan", "beyond-limit", "long-velocity", "nan-velocity"],
)
def test_bad_commands_raise_and_nothing_moves(call):
    w = _world()
    q0 = w.arm.joint_positions()
    with pytest.raises(ParameterError):
        call(w.arm)
    w.clock.sleep(0.5)
    np.testing.assert_allclose(w.arm.joint_positions(), q0, atol=1e-5)


def test_unknown_names_are_refused():
    with pytest.raises(ParameterError, match="scene"):
        scene("9dof")
    with pytest.raises(ParameterError, match="world"):
        run_experiment("cameras", 1, 0, world="gazebo")
    with pytest.raises(ParameterError, match="cameras"):
        MujocoWorld.build(scene("3dof"), cameras=3)
    with pytest.raises(ParameterError, match="hand"):
        MujocoWorld.build(scene("3dof"), hand="glove")


@functools.cache
def _reached(seed: int, mode: str) -> bool:
    """Whether episode ``seed`` succeeds: once per process (same seed, same run), so the 100
    targets share their first 20 with the 20-target test."""
    config = episode_config(seed, {"world": "mujoco", "servo": {"mode": mode}})
    return run_episode(config)[0].success


def _success_rate(episodes: int, mode: str = "velocity") -> float:
    return float(np.mean([_reached(seed, mode) for seed in range(episodes)]))


@pytest.mark.parametrize("mode", ["velocity", "position"])
def test_3dof_servo_reaches_random_targets_on_the_mujoco_world(mode):
    assert _success_rate(20, mode) >= 0.95


@pytest.mark.slow
def test_3dof_servo_reaches_95_percent_of_100_targets():
    assert _success_rate(100) >= 0.95


def test_the_occluder_pole_passes_between_the_camera_and_the_hand():
    """3dof-near-occluded: out of view before its pass; when its projected centre reaches the
    hand's, the rendered depth at the hand's pixel is the pole's, not the box's."""
    sc = scene("3dof-near-occluded")
    w = MujocoWorld.build(sc, cameras=1, hand="box", pixel_noise=0.0, depth_noise=0.0)
    try:
        pinhole, camera = w.pinholes["center"], w.camera("center")
        hand = w.sensor.observed_point()
        (u, v), _ = pinhole.project(hand)
        pole_u = [pinhole.project(sc.occluder_position(t))[0][0] for t in np.arange(0, 20, 0.01)]
        assert pole_u[0] < -sc.occluder.radius * pinhole.intrinsics.fx / sc.occluder.distance
        crossing = 0.01 * int(np.argmin(np.abs(np.array(pole_u) - u)))
        assert sc.occluder.start < crossing < sc.occluder.start + sc.occluder.duration
        seen = camera.read().depth[round(v), round(u)]
        w.clock.sleep(crossing)
        hidden = camera.read().depth[round(v), round(u)]
        box = np.linalg.norm(hand - pinhole.C)
        assert seen == pytest.approx(box, abs=0.1) and hidden < sc.occluder.distance + 0.05
    finally:
        w.close()


def test_bad_occluders_are_refused():
    with pytest.raises(ParameterError, match="radius"):
        Occluder(radius=0.0)
    with pytest.raises(ParameterError, match="occluder"):
        scene("3dof-near").occluder_position(1.0)
