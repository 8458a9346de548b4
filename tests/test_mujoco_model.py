"""The generated MJCF: kinematics equal the DH table's, inertia and limits from the description."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import require

from uvs.errors import ParameterError
from uvs.robots import wam4, wam7
from uvs.sim.mujoco.mjcf import build_model

mujoco = require("mujoco")


def _rotation_angle(R: np.ndarray) -> float:
    return float(np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0)))


@pytest.mark.parametrize("robot", [wam7(), wam4()], ids=["wam7", "wam4"])
def test_mjcf_kinematics_equal_dh_over_1000_configurations(robot):
    model = build_model(robot, marker=(0.06, 0.0, 0.15))
    data = mujoco.MjData(model)
    chain = robot.chain()
    rng = np.random.default_rng(3)
    worst_pos = worst_rot = 0.0
    for _ in range(1000):
        q = rng.uniform(robot.lower, robot.upper)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        frames = chain.frames(q)
        for i in range(1, robot.dof + 1):
            site = data.site(f"frame{i}")
            worst_pos = max(worst_pos, np.abs(site.xpos - frames[i][:3, 3]).max())
            R = site.xmat.reshape(3, 3)
            worst_rot = max(worst_rot, _rotation_angle(R.T @ frames[i][:3, :3]))
        T = chain.fk(q)
        worst_pos = max(worst_pos, np.abs(data.site("tool").xpos - T[:3, 3]).max())
        marker = T[:3, :3] @ np.array([0.06, 0.0, 0.15]) + T[:3, 3]
        worst_pos = max(worst_pos, np.abs(data.site("marker").xpos - marker).max())
    assert worst_pos <= 1e-6
    assert worst_rot <= 1e-6


def test_sanity_values_of_the_reference():
    model = build_model(wam7())
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(data.site("tool").xpos, [0, 0, 0.9109], atol=1e-9)
    data.qpos[:] = wam7().home
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(data.site("tool").xpos, [-0.212, 0, 0.007], atol=0.01)


@pytest.mark.parametrize("robot", [wam7(), wam4()], ids=["wam7", "wam4"])
def test_inertia_limits_and_torque_limits_come_from_the_description(robot):
    model = build_model(robot)
    for i, link in enumerate(robot.inertia):
        body = model.body(f"link{i + 1}")
        assert body.mass[0] == pytest.approx(link.mass)
        np.testing.assert_allclose(np.sort(body.inertia), np.sort(link.inertia), rtol=1e-9)
    for i, name in enumerate(robot.names):
        low, high = model.joint(name).range
        assert low == min(robot.lower[i], robot.home[i])
        assert high == max(robot.upper[i], robot.home[i])
        peak = robot.dynamics.peak_torque[i]
        np.testing.assert_allclose(model.actuator(name).ctrlrange, [-peak, peak])
        assert peak > robot.position_gains.torque_limits[i]
    assert model.opt.timestep == pytest.approx(0.002)


def test_bad_model_parameters():
    with pytest.raises(ParameterError, match="hand"):
        build_model(wam7(), hand="cube")
    with pytest.raises(ParameterError, match="damping"):
        build_model(wam7(), dynamics=replace(wam7().dynamics, damping=(0.1, -1.0, 0, 0, 0, 0, 0)))
    with pytest.raises(ParameterError, match="armature"):
        build_model(wam7(), dynamics=replace(wam7().dynamics, armature=(0.1,)))


def test_gl_backend_is_chosen_only_when_unset(monkeypatch):
    from uvs.sim.mujoco._gl import select_backend

    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert select_backend() == "osmesa"
    monkeypatch.delenv("MUJOCO_GL")
    assert select_backend() in ("egl", "osmesa")  # what scripts/debian-packages.txt installs
