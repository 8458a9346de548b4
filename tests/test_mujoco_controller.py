"""The libbarrett-like controller on the MuJoCo WAMs (7- and 4-DOF): gravity compensation,
moveTo, velocity. Joint vectors are written for 7 joints; the 4-DOF WAM takes the first four."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import require

from uvs.errors import ParameterError
from uvs.robots import RobotDescription, wam4, wam7
from uvs.sim.mujoco.controller import WamController
from uvs.sim.mujoco.mjcf import JointDynamics, build_model

mujoco = require("mujoco")

ROBOT = wam7()
BOTH = pytest.mark.parametrize("robot", [wam7(), wam4()], ids=["wam7", "wam4"])
START = np.array([0.0, 0.0, 0.0, np.deg2rad(80.0), 0.0, 0.0, 0.0])
OTHERS = (
    START,
    np.array([0.5, 0.6, -0.4, 1.2, 0.3, -0.5, 0.2]),
    np.array([-0.8, 0.3, 0.5, 2.0, -1.0, 0.7, -0.5]),
)


class Rig:
    """Model, data and controller stepped together; records every tick."""

    def __init__(
        self,
        q0: np.ndarray,
        dynamics: JointDynamics | None = None,
        robot: RobotDescription = ROBOT,
    ):
        self.model = build_model(robot, dynamics=dynamics, props=False)
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:] = q0[: robot.dof]
        mujoco.mj_forward(self.model, self.data)
        self.ctl = WamController(self.model, self.data, robot)
        self.t, self.q, self.qd, self.tau, self.control = [], [], [], [], []

    def run(self, seconds: float) -> None:
        for _ in range(round(seconds / self.model.opt.timestep)):
            self.ctl.update()
            mujoco.mj_step(self.model, self.data)
            self.t.append(self.data.time)
            self.q.append(self.data.qpos.copy())
            self.qd.append(self.data.qvel.copy())
            self.tau.append(self.data.actuator_force.copy())
            self.control.append(self.ctl.control.copy())

    def tool(self) -> np.ndarray:
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.site("tool").xpos.copy()


@BOTH
@pytest.mark.parametrize("frictionless", [False, True], ids=["friction", "frictionless"])
@pytest.mark.parametrize("q0", [np.array(ROBOT.home), *OTHERS], ids=["home", "a", "b", "c"])
def test_gravity_compensation_alone_holds_the_arm(q0, frictionless, robot):
    dynamics = replace(robot.dynamics, frictionloss=(0.0,) * robot.dof) if frictionless else None
    rig = Rig(q0, dynamics, robot)
    rig.ctl.idle()
    start = rig.tool()
    rig.run(5.0)
    assert np.linalg.norm(rig.tool() - start) < 1e-3


@BOTH
def test_without_gravity_compensation_the_arm_falls(robot):
    rig = Rig(OTHERS[1], replace(robot.dynamics, frictionloss=(0.0,) * robot.dof), robot)
    rig.ctl.idle()
    rig.ctl.gravity = lambda q: np.zeros(robot.dof)
    start = rig.tool()
    rig.run(1.0)
    assert np.linalg.norm(rig.tool() - start) > 0.05


@pytest.mark.parametrize(
    "delta",
    [np.array([0.6, 0.5, 0, -0.4, 0, 0, 0]), np.array([0.3, -0.3, 0.3, 0.3, 0.3, 0.3, 0.3])],
    ids=["shoulder-elbow", "all"],
)
@BOTH
def test_move_to_follows_a_trapezoid_and_settles(delta, robot):
    rig = Rig(START, robot=robot)
    delta = delta[: robot.dof]
    goal = START[: robot.dof] + delta
    rig.ctl.move_to(goal)
    length = float(np.linalg.norm(delta))
    v, a = 0.5, 0.5
    t_acc = v / a
    duration = 2 * t_acc + (length - v * t_acc) / v
    rig.run(duration + 0.5)
    t, speed = np.array(rig.t), np.linalg.norm(rig.qd, axis=1)
    assert abs(speed.max() - v) <= 0.05 * v
    # acceleration: least-squares slope of the joint-norm speed in the ramps
    up = (t > 0.2 * t_acc) & (t < 0.8 * t_acc)
    down = (t > duration - 0.8 * t_acc) & (t < duration - 0.2 * t_acc)
    assert abs(np.polyfit(t[up], speed[up], 1)[0] - a) <= 0.05 * a
    assert abs(-np.polyfit(t[down], speed[down], 1)[0] - a) <= 0.05 * a
    assert np.abs(rig.q[-1] - goal).max() <= 1e-3
    assert not rig.ctl.moving


def test_move_to_continues_from_the_current_set_point():
    rig = Rig(START)
    rig.ctl.move_to(START + 0.2)
    rig.run(0.3)
    rig.ctl.move_to(START - 0.1)
    np.testing.assert_allclose(rig.ctl._trajectory.start, rig.ctl.setpoint)


def _velocity_rig(
    v: np.ndarray, seconds: float, every: float = 0.1, robot: RobotDescription = ROBOT
) -> Rig:
    rig = Rig(START, robot=robot)
    v = v[: robot.dof]
    mask = v != 0
    for _ in range(round(seconds / every)):
        rig.ctl.track_velocity(v, mask)
        rig.run(every)
    return rig


@BOTH
def test_velocity_commands_are_tracked(robot):
    v = np.array([0.3, -0.2, 0.0, 0.25, 0.0, 0.0, 0.0])
    rig = _velocity_rig(v, 1.0, robot=robot)
    steady = np.mean(rig.qd[-100:], axis=0)
    for j in (0, 1, 3):
        assert abs(steady[j] - v[j]) < 0.05 * abs(v[j])
    held = [j for j in (2, 4, 5, 6) if j < robot.dof]  # the rest hold
    assert np.abs(np.array(rig.q[-1]) - START[: robot.dof])[held].max() < 1e-3


@pytest.mark.parametrize("joint", [4, 5, 6])
def test_wrist_velocity_loops_are_stable(joint):
    v = np.zeros(7)
    v[joint] = 0.3
    rig = _velocity_rig(v, 1.0)
    steady = np.array(rig.qd[-100:])[:, joint]
    assert abs(steady.mean() - 0.3) < 0.05 * 0.3
    assert steady.std() < 0.05


def test_velocity_timeout_holds_position():
    rig = _velocity_rig(np.array([0.3, 0, 0, 0.2, 0, 0, 0]), 0.5)
    last_command = rig.t[-1] - 0.1
    rig.run(0.15)  # 0.25 s since the last command
    assert rig.ctl.mode == "velocity"
    rig.run(0.1)  # past 0.3 s without a command
    assert rig.ctl.mode == "position"
    at_timeout = rig.q[-1].copy()
    rig.run(0.5)
    held = rig.q[-1].copy()
    assert np.abs(held - at_timeout).max() < 0.01  # stopped where it was
    rig.run(1.0)
    assert np.abs(rig.q[-1] - held).max() < 1e-4  # and stays there
    assert np.abs(rig.qd[-1]).max() < 1e-3
    assert rig.t[-1] - last_command > 1.0


@BOTH
def test_torque_limits_are_never_exceeded(robot):
    rig = Rig(START, robot=robot)
    huge_error = np.array([1.5, 1.5, 1.5, 1.5, 1.0, 1.0, 1.0])
    rig.ctl.hold((START + huge_error)[: robot.dof])
    rig.run(0.5)
    limits = np.array(robot.position_gains.torque_limits)
    control = np.abs(rig.control)
    assert np.all(control <= limits + 1e-9)
    assert np.any(np.isclose(control, limits))  # it did saturate
    assert np.all(np.abs(rig.tau) <= rig.ctl.peak_torque + 1e-9)


@BOTH
def test_joint_limits_are_never_exceeded_under_velocity_commands(robot):
    rig = Rig(START, robot=robot)
    v = np.array([1.5, 1.5, -1.5, 1.5, -1.5, 1.5, 1.5])[: robot.dof]  # clipped to the limits
    seconds = 4.5 / min(robot.velocity_limits)  # long enough to reach a limit at that speed
    for _ in range(round(seconds / 0.1)):
        rig.ctl.track_velocity(v, np.ones(robot.dof, bool))
        rig.run(0.1)
    q = np.array(rig.q)
    assert np.all(q >= np.array(robot.lower)) and np.all(q <= np.array(robot.upper))
    assert rig.ctl.limit_interventions > 0


@pytest.mark.parametrize(
    "command, value",
    [
        ("move_to", np.zeros(6)),
        ("move_to", np.array([np.nan, 0, 0, 1, 0, 0, 0])),
        ("move_to", np.array([0, 0, 0, 3.5, 0, 0, 0])),
        ("hold", np.array([0, 2.5, 0, 1, 0, 0, 0])),
        ("track_velocity", np.zeros(8)),
        ("track_velocity", np.array([0, np.inf, 0, 0, 0, 0, 0])),
    ],
)
def test_bad_commands_raise_and_nothing_moves(command, value):
    rig = Rig(START)
    before = rig.ctl.setpoint
    with pytest.raises(ParameterError):
        if command == "track_velocity":
            rig.ctl.track_velocity(value, np.ones(7, bool))
        else:
            getattr(rig.ctl, command)(value)
    assert rig.ctl.mode == "position" and not rig.ctl.moving
    np.testing.assert_array_equal(rig.ctl.setpoint, before)
