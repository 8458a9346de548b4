"""Computed-torque feed-forward through the controller's hook."""

from __future__ import annotations

import numpy as np
from conftest import require

require("mujoco")

from uvs.dynamics.excitation import gaussian_setpoints  # noqa: E402
from uvs.dynamics.feedforward import tracking_error  # noqa: E402
from uvs.dynamics.plant import SimulatedWam  # noqa: E402
from uvs.dynamics.regressor import nominal_parameters  # noqa: E402
from uvs.dynamics.torque_models import PhysicsModel  # noqa: E402
from uvs.robots import wam7  # noqa: E402
from uvs.sim.mujoco.mjcf import JointDynamics  # noqa: E402


def test_exact_model_feedforward_cuts_tracking_error() -> None:
    robot, zero = wam7(), (0.0,) * 7
    exact = PhysicsModel(robot)
    exact.theta = np.concatenate([nominal_parameters(robot), np.zeros(14)])
    points = gaussian_setpoints(robot, np.random.default_rng(0), 3, spread=0.3)

    def run(model):
        wam = SimulatedWam(
            robot,
            drive=None,
            dynamics=JointDynamics(zero, zero, zero, (80.0,) * 7),
            move_speed=1.5,
            move_accel=4.0,
        )
        return tracking_error(wam, points, model)

    without, with_ff = run(None), run(exact)
    assert with_ff.mean_rms < 0.5 * without.mean_rms  # the qddot filter lags at jumps
