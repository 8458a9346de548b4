"""The generated MJCF of the WAMs: the reference's poses, inertia and limits from the description
(every arm's kinematics against its DH table: test_arm_records)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import require

from uvs.errors import ParameterError
from uvs.robots import wam4, wam7
from uvs.sim.mujoco.mjcf import build_model

mujoco = require("mujoco")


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
