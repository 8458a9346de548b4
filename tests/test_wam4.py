"""The 4-DOF WAM in the MuJoCo world: scenes, the model against its DH table and inertia, the
rendered hand box, and the seed's 3-DOF reach end to end (the controller: test_mujoco_controller).
"""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import pytest
from conftest import needs, require

from uvs.control.jacobian import explore_jacobian
from uvs.control.servo import Servo, ServoConfig
from uvs.errors import ParameterError
from uvs.geometry import rot_z
from uvs.robots import wam4, wam7
from uvs.sim.mujoco._gl import render_problem
from uvs.sim.mujoco.camera import DepthModel
from uvs.sim.mujoco.controller import GravityModel
from uvs.sim.mujoco.picking import facing_face, point_sensor
from uvs.sim.mujoco.world import MujocoWorld
from uvs.sim.scenes import scene

mujoco = require("mujoco")

WAM4 = wam4()
GRAVITY = np.array([0.0, 0.0, -9.81])


def _scene(name: str = "3dof-near"):
    return dataclasses.replace(scene(name), robot_name="wam4")


def _configurations(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(WAM4.lower, WAM4.upper, (n, WAM4.dof))


# ---------------------------------------------------------------- scenes


def test_a_7dof_scene_is_the_same_pose_on_the_4dof_wam():
    sc = _scene()
    assert sc.robot().dof == 4 and sc.start == scene("3dof-near").start[:4]
    assert sc.subset().active == (0, 1, 3)
    # the tool plate has the 7-DOF flange's axes, 0.3609 - 0.35 m nearer the elbow
    T4 = WAM4.chain().fk(sc.start)
    T7 = wam7().chain().fk(scene("3dof-near").start)
    np.testing.assert_allclose(T4[:3, :3], T7[:3, :3], atol=1e-12)
    np.testing.assert_allclose(T7[:3, 3] - T4[:3, 3], 0.0109 * T4[:3, 2], atol=1e-12)


def test_a_scene_needing_joints_the_robot_lacks_is_refused():
    with pytest.raises(ParameterError, match=r"joints 1, 2, 3, 4, 5.*joints 1\.\.4 of the 4-DOF"):
        dataclasses.replace(scene("7dof"), robot_name="wam4")
    bent_wrist = (0.0, 0.0, 0.0, 1.4, 0.3, 0.0, 0.0)
    with pytest.raises(ParameterError, match="start"):
        dataclasses.replace(scene("3dof"), robot_name="wam4", start=bent_wrist)
    with pytest.raises(ParameterError, match="start"):
        dataclasses.replace(scene("3dof"), robot_name="wam4", start=(0.0, 0.0, 1.4))


# ---------------------------------------------------------------- the model


def test_bodies_and_centres_of_mass_follow_the_dh_table():
    world = MujocoWorld.build(_scene(), hand="box")
    model, data = world.arm.model, mujoco.MjData(world.arm.model)
    chain = WAM4.chain()
    assert model.nq == model.nu == 4
    for q in _configurations(200, 4):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        frames = chain.frames(q)
        for i, link in enumerate(WAM4.inertia):
            body = data.body(f"link{i + 1}")  # at DH frame i, turned by its joint angle
            np.testing.assert_allclose(body.xpos, frames[i][:3, 3], atol=1e-9)
            R = frames[i][:3, :3] @ rot_z(q[i])
            np.testing.assert_allclose(body.xmat.reshape(3, 3), R, atol=1e-9)
            com = frames[i + 1][:3, :3] @ np.asarray(link.com) + frames[i + 1][:3, 3]
            np.testing.assert_allclose(body.xipos, com, atol=1e-9)
            assert model.body(f"link{i + 1}").mass[0] == pytest.approx(link.mass)
        tool = data.body("tool")
        T = chain.fk(q)
        np.testing.assert_allclose(tool.xpos, T[:3, 3], atol=1e-9)
        np.testing.assert_allclose(tool.xmat.reshape(3, 3), T[:3, :3], atol=1e-9)


def test_gravity_compensation_equals_the_static_torques_of_the_description():
    world = MujocoWorld.build(_scene(), hand="box")
    gravity, chain = GravityModel(world.arm.model), WAM4.chain()
    for q in _configurations(50, 5):
        frames = chain.frames(q)
        expected = np.zeros(4)
        for k, link in enumerate(WAM4.inertia):  # link k+1 hangs from joints 1..k+1
            com = frames[k + 1][:3, :3] @ np.asarray(link.com) + frames[k + 1][:3, 3]
            for j in range(k + 1):
                z, o = frames[j][:3, 2], frames[j][:3, 3]
                expected[j] -= link.mass * GRAVITY @ np.cross(z, com - o)
        np.testing.assert_allclose(gravity(q), expected, atol=1e-9)


# ---------------------------------------------------------------- rendering


def _plane_depth(pinhole, point: np.ndarray, normal: np.ndarray, shape) -> np.ndarray:
    """Camera-z depth of the plane through ``point`` with ``normal``, at every pixel."""
    v, u = np.mgrid[: shape[0], : shape[1]]
    rays_cam = np.linalg.solve(pinhole.K, np.stack([u.ravel(), v.ravel(), np.ones(u.size)]))
    rays = pinhole.R.T @ rays_cam  # camera-z component 1
    depth = (normal @ (point - pinhole.C)) / (normal @ rays)
    return depth.reshape(shape)


@needs(render_problem())
def test_the_rendered_box_face_is_where_facing_face_says():
    sc = _scene()
    true_depth = DepthModel(noise=0.0, unit=0.0, edge_jump=0.0)
    world = MujocoWorld.build(sc, hand="box", cameras=1, depth_model=true_depth)
    pick = facing_face(world, "center")
    frame = world.camera("center").read()
    world.close()
    pinhole = world.pinholes["center"]
    # the face's plane from the kinematics: through the face centre, normal from the box centre
    T = world.arm.subset.chain.fk(np.asarray(sc.start))
    face, centre = T[:3, :3] @ pick.tool_point + T[:3, 3], world.sensor.point(sc.start_active())
    normal = (face - centre) / np.linalg.norm(face - centre)
    plane = _plane_depth(pinhole, face, normal, frame.depth.shape)
    on_plane = np.abs(frame.depth - plane) < 1e-3
    polygon = pick.corners.astype(np.float32)
    assert cv2.contourArea(polygon) > 1500  # a face the camera sees well
    v, u = np.mgrid[: frame.depth.shape[0], : frame.depth.shape[1]]
    inside = np.array(
        [
            cv2.pointPolygonTest(polygon, (float(x), float(y)), True)
            for x, y in zip(u.ravel(), v.ravel(), strict=True)
        ]
    ).reshape(u.shape)
    assert on_plane[inside > 2].all()  # the face fills its polygon
    assert on_plane[(inside < -3) & (inside > -15)].mean() < 0.1  # and ends at its edges
    # the face centre's projection is where the polygon's diagonals cross
    (a, b, c, d) = np.hstack([pick.corners, np.ones((4, 1))])
    cross = np.cross(np.cross(a, c), np.cross(b, d))
    sensor = point_sensor(world, pick.tool_point, pixel_noise=0.0)
    np.testing.assert_allclose(sensor.measure(), cross[:2] / cross[2], atol=1e-6)


# ---------------------------------------------------------------- end to end


def _reach(scene_name: str, seed: int, mode: str = "velocity", cameras: int = 1):
    """Explore the Jacobian and servo to a random target with the privileged point source."""
    sc = _scene(scene_name)
    world = MujocoWorld.build(sc, cameras=cameras, depth=True, rng=np.random.default_rng(seed))
    q_goal, goal = world.sample_target(np.random.default_rng([seed, 0]))
    config = ServoConfig(mode=mode)
    J0 = explore_jacobian(world.arm, world.sensor)
    result = Servo(world.arm, world.sensor, world.layout, config).run(goal, J0)
    return world, result, config, sc.subset().marker_position(q_goal)


@pytest.mark.parametrize("mode", ["velocity", "position"])
def test_the_3dof_task_reaches_its_targets_on_the_wam4(mode):
    for seed in range(3):
        world, result, config, target = _reach("3dof-near", seed, mode)
        assert result.success, result.reason
        assert result.final_image_error <= config.success_threshold
        assert result.final_depth_error <= config.depth_threshold
        assert world.arm.violations == 0
        # the hand is at the target joints' marker (one camera with depth fixes the point)
        hand = world.sensor.point(world.arm.joint_positions())
        assert np.linalg.norm(hand - target) < 0.01


@pytest.mark.slow
@pytest.mark.parametrize("scene_name", ["2dof", "3dof", "3dof-near", "4dof"])
def test_wam4_scenes_reach_95_percent_of_20_targets(scene_name):
    reached = [_reach(scene_name, seed, cameras=2)[1].success for seed in range(20)]
    assert np.mean(reached) >= 0.95
