"""Using a torque model: computed-torque feed-forward in the simulated WAM's controller.

:class:`ComputedTorque` is the controller's ``feedforward`` hook: from the references it adds
``model(q_ref, qd_ref, qdd_ref) - model(q_ref, 0, 0)`` (the model's static part, gravity, is
already compensated by the controller), ``qdd_ref`` being the low-passed difference of the
velocity reference. :func:`tracking_error` and :func:`servo_time` measure what it buys.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvs.clock import PHYSICS
from uvs.control.records import StepLog
from uvs.dynamics.plant import DriveTrain, SimulatedWam
from uvs.dynamics.samples import Samples
from uvs.dynamics.torque_models import TorqueModel
from uvs.errors import positive
from uvs.runs.build import build, build_world
from uvs.runs.config import MARKER, RunConfig
from uvs.sim.mujoco import mujoco


class ComputedTorque:
    """Feed-forward torque of ``model`` at the controller's references (one tick per call)."""

    def __init__(self, model: TorqueModel, dt: float, accel_cutoff: float = 60.0) -> None:
        self.model, self.dt = model, positive("dt", dt)
        self._gain = 1.0 - np.exp(-positive("accel_cutoff", accel_cutoff) * dt)
        self._qd_prev: np.ndarray | None = None
        self._qdd = np.zeros(model.robot.dof)

    def __call__(self, q_ref: np.ndarray, qd_ref: np.ndarray) -> np.ndarray:
        if self._qd_prev is not None:
            raw = (qd_ref - self._qd_prev) / self.dt
            self._qdd = self._qdd + self._gain * (raw - self._qdd)
        self._qd_prev = qd_ref.copy()
        zero = np.zeros_like(q_ref)
        rows = Samples(
            np.stack([q_ref, q_ref]), np.stack([qd_ref, zero]), np.stack([self._qdd, zero])
        )
        tau = self.model.predict(rows)
        return tau[0] - tau[1]


@dataclass(frozen=True)
class Tracking:
    """Joint tracking error (reference minus measured) over a run."""

    rms: np.ndarray  # per joint (rad)
    peak: np.ndarray  # per joint (rad)

    @property
    def mean_rms(self) -> float:
        return float(self.rms.mean())


def tracking_error(
    wam: SimulatedWam, setpoints: np.ndarray, model: TorqueModel | None = None
) -> Tracking:
    """``move_to`` through ``setpoints`` and measure the position error the PID acts on at
    every tick of the moves (the controller's reference is the one for the end of the tick)."""
    ctrl = wam.controller
    ctrl.feedforward = None if model is None else ComputedTorque(model, wam.dt)
    errors = []
    for target in setpoints:
        ctrl.move_to(target)
        while ctrl.moving:
            q = wam.data.qpos.copy()
            wam.step()
            errors.append(ctrl.setpoint - q)
    e = np.array(errors)
    return Tracking(np.sqrt((e**2).mean(axis=0)), np.abs(e).max(axis=0))


def _with_drive(world, drive: DriveTrain, model: TorqueModel | None):  # noqa: ANN001, ANN202
    """The MuJoCo ``world`` with the drive train's friction and (optionally) feed-forward."""
    arm = world.arm
    drive.apply(arm.model)

    def friction(_: float) -> None:  # after the arm's step: the force for the next one
        arm.data.qfrc_applied[:] = drive.friction(arm.data.qvel)

    world.clock.subscribe(friction, PHYSICS)
    mujoco.mj_forward(arm.model, arm.data)
    if model is not None:
        arm.controller.feedforward = ComputedTorque(model, world.clock.period)
    return world


def servo_time(
    model: TorqueModel | None, seeds: Sequence[int], scene: str = "3dof"
) -> list[tuple[bool, int, float]]:
    """Velocity-mode servo episodes on the MuJoCo WAM: (success, steps, seconds from the first
    step's end to the last) per seed, with ``model``'s feed-forward or without (None)."""
    out = []
    for seed in seeds:
        config = RunConfig(
            world="mujoco",
            scene=scene,
            seed=seed,
            tracker={"name": MARKER},
            cameras={"count": 2, "depth": False},
        )
        log = StepLog()
        with build(config, _with_drive(build_world(config), DriveTrain(), model)) as run:
            result = run.execute([log])
        times = [r.time for r in log.records]
        span = times[-1] - times[0] if times else 0.0
        out.append((result.success, result.servo.steps, span))
    return out
