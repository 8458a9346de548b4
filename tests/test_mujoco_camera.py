"""The RealSense-like RGB-D camera: pinhole geometry, depth artefacts, determinism, bad input."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import needs

from uvs.errors import ParameterError
from uvs.geometry import Intrinsics
from uvs.protocols import Camera
from uvs.sim.mujoco._gl import render_problem
from uvs.sim.mujoco.camera import DepthModel
from uvs.sim.mujoco.world import MujocoWorld
from uvs.sim.scenes import scene

pytestmark = needs(render_problem())

ODD = Intrinsics(fx=600.0, fy=620.0, cx=330.2, cy=229.9, width=640, height=480)
TARGET_RADIUS = 0.02  # the red target marker (model.py)


@pytest.fixture(scope="module")
def world():
    w = MujocoWorld.build(scene("3dof"), intrinsics=ODD, rng=np.random.default_rng(1))
    yield w
    w.close()


def _red(rgb: np.ndarray) -> np.ndarray:
    return (rgb[..., 0] > 200) & (rgb[..., 1] < 60) & (rgb[..., 2] < 60)


@pytest.mark.parametrize("point", [(0.4, -0.3, 1.1), (0.2, 0.3, 0.9), (0.6, -0.6, 0.6)])
def test_a_known_point_lands_where_the_pinhole_model_says(world, point):
    X = np.array(point)
    world.show_target(X)
    world.clock.sleep(0.04)  # next frame period
    for name in world.camera_names:
        camera = world.camera(name)
        frame = camera.read()
        vs, us = np.nonzero(_red(frame.rgb))
        assert us.size > 30, f"target not visible in {name}"
        uv, z = camera.pinhole.project(X)
        assert np.hypot(us.mean() - uv[0], vs.mean() - uv[1]) <= 0.5
        # depth of the sphere's front surface on the ray through its centre
        expected = z * (1 - TARGET_RADIUS / np.linalg.norm(X - camera.pinhole.C))
        measured = frame.depth[int(round(uv[1])), int(round(uv[0]))]
        sigma = camera.depth_model.noise * expected**2
        assert abs(measured - expected) <= 4 * sigma + camera.depth_model.unit


def test_depth_noise_grows_with_distance_and_is_quantised():
    noise = 0.002
    w = MujocoWorld.build(
        scene("3dof"), depth_model=DepthModel(noise=noise, unit=0.0, edge_jump=0.0)
    )
    camera = w.camera("center")
    true_depth = camera._renderer.render(w.arm.data, camera._id)[1]
    measured = camera.read().depth
    valid = np.isfinite(measured)
    ratio = (measured[valid] - true_depth[valid]) / (noise * true_depth[valid] ** 2)
    assert abs(np.std(ratio) - 1.0) < 0.05 and abs(np.mean(ratio)) < 0.05
    w.close()
    w = MujocoWorld.build(scene("3dof"))
    depth = w.camera("center").read().depth
    mm = depth[np.isfinite(depth)] * 1000
    np.testing.assert_allclose(mm, np.round(mm), atol=1e-3)
    w.close()


def test_invalid_depth_is_nan_out_of_range_and_at_edges(world):
    camera = world.camera("left")
    frame = camera.read()
    true_depth = camera._renderer.render(world.arm.data, camera._id)[1]
    far = true_depth > camera.depth_model.max_range
    assert far.any() and np.all(np.isnan(frame.depth[far]))
    jump = np.abs(np.diff(true_depth, axis=1)) > 0.3  # object silhouettes against far things
    rows, cols = np.nonzero(jump)
    assert rows.size > 0
    assert np.all(np.isnan(frame.depth[rows, cols]) | np.isnan(frame.depth[rows, cols + 1]))
    assert np.isfinite(frame.depth).mean() > 0.3
    assert frame.depth.dtype == np.float32 and frame.rgb.dtype == np.uint8
    assert frame.rgb.shape == (480, 640, 3) and frame.depth.shape == (480, 640)


def test_same_seed_identical_frames_and_new_seed_new_noise():
    def frames(seed: int, **kw):
        w = MujocoWorld.build(scene("3dof"), rng=np.random.default_rng(seed), **kw)
        w.arm.command_velocity(np.array([0.2, 0.1, -0.1]))
        w.clock.sleep(0.2)
        frame = w.camera("right").read()
        w.close()
        return frame

    a, b, c = frames(7, rgb_noise=2.0), frames(7, rgb_noise=2.0), frames(8, rgb_noise=2.0)
    assert a.stamp == b.stamp
    np.testing.assert_array_equal(a.rgb, b.rgb)
    np.testing.assert_array_equal(a.depth, b.depth)
    assert not np.array_equal(a.depth, c.depth, equal_nan=True)
    assert not np.array_equal(a.rgb, c.rgb)
    clean = frames(7)
    assert np.abs(clean.rgb.astype(int) - a.rgb).mean() > 0.5  # rgb noise is optional


def test_frames_come_at_the_camera_rate_stamped_by_the_sim_clock(world):
    camera = world.camera("center")
    assert isinstance(camera, Camera)
    world.clock.sleep(1 / 30)
    first = camera.read()
    assert first.stamp == pytest.approx(world.clock.now())
    assert camera.read() is first  # same frame period
    world.clock.sleep(1 / 30)
    second = camera.read()
    assert second.stamp == pytest.approx(first.stamp + 1 / 30, abs=0.003)
    assert second.intrinsics == ODD


def test_box_hand_renders():
    w = MujocoWorld.build(scene("3dof"), hand="box")
    rgb = w.camera("left").read().rgb
    assert rgb.std() > 10
    w.close()


def test_bad_camera_input(world):
    with pytest.raises(ParameterError, match="camera"):
        world.camera("top")
    with pytest.raises(ParameterError, match="cx"):
        MujocoWorld.build(scene("3dof"), intrinsics=dataclasses.replace(ODD, cx=700.0))
    with pytest.raises(ParameterError, match="cy"):
        MujocoWorld.build(scene("3dof"), intrinsics=dataclasses.replace(ODD, cy=-1.0))
    with pytest.raises(ParameterError, match="rate"):
        MujocoWorld.build(scene("3dof"), camera_rate=0.0).camera("left")
    with pytest.raises(ParameterError, match="width"):
        Intrinsics(fx=600.0, fy=600.0, cx=0.0, cy=0.0, width=0, height=480)
    with pytest.raises(ParameterError, match="max_range"):
        DepthModel(min_range=1.0, max_range=0.5)
