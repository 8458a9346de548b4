"""The simulated WAM as a plant to identify: MuJoCo rigid bodies plus what rigid bodies miss.

On top of the MuJoCo model of :func:`uvs.sim.mujoco.mjcf.build_model` (whose per-joint damping
and Coulomb ``frictionloss`` stand for joint-side bearing friction) this module adds the drive
train of ``shared/reference/wam.md``, motor = R joint:

- rotor inertia reflected through the transmission, ``R^T diag(J_m) R``, written into the
  model's ``dof_armature`` (the cable-coupled pairs M2/M3 and M5/M6 use one motor type each, so
  the reflected matrix is diagonal, which is what MuJoCo's armature can hold);
- motor-side friction, ``tau = -R^T (F_c tanh(R qdot / w) + B R qdot)``, applied each step as
  ``qfrc_applied``. Through the differentials the Coulomb part couples J2/J3 and J5/J6: a
  per-joint ``sign(qdot_i)`` model cannot express it;
- sensor noise on the recorded position, velocity and effort (:class:`SensorNoise`).

All motor numbers are *assumed* (no public source gives them); they are chosen so the reflected
inertia matches :class:`~uvs.sim.mujoco.mjcf.JointDynamics`' armature.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvs.errors import ParameterError, finite_vector
from uvs.robots import RobotDescription
from uvs.sim.mujoco import mujoco
from uvs.sim.mujoco.controller import WamController
from uvs.sim.mujoco.mjcf import JointDynamics, build_model


def transmission(dof: int = 7) -> np.ndarray:
    """The WAM's motor-from-joint matrix R (motor angle = R joint angle), ``dof`` x ``dof``."""
    R = np.zeros((7, 7))
    R[0, 0] = -42.0
    R[1, 1:3] = 28.25, -16.8155
    R[2, 1:3] = -28.25, -16.8155
    R[3, 3] = -18.0
    R[4, 4:6] = 9.7, -9.7
    R[5, 4:6] = 9.7, 9.7
    R[6, 6] = -14.93
    if dof not in (4, 7):
        raise ParameterError("dof", dof, "4 or 7 (the WAM's arms)")
    return R[:dof, :dof]


def _per_motor(name: str, values: Sequence[float], dof: int) -> np.ndarray:
    arr = finite_vector(name, values)
    if arr.size < dof or np.any(arr < 0):
        raise ParameterError(name, arr, f"at least {dof} numbers >= 0")
    return arr[:dof]


@dataclass(frozen=True)
class DriveTrain:
    """Motor-side inertia (kg m^2), Coulomb (N m) and viscous (N m s/rad) friction, *assumed*.

    ``smoothing`` (motor rad/s) is the width of the tanh that stands for sign() in the Coulomb
    term (explicitly integrated, so it must not be too sharp for the 2 ms step).
    """

    motor_inertia: tuple[float, ...] = (1.02e-4, 1.0e-4, 1.0e-4, 9.3e-5, 1.06e-4, 1.06e-4, 9e-6)
    motor_coulomb: tuple[float, ...] = (0.01, 0.006, 0.006, 0.01, 0.003, 0.003, 0.002)
    motor_viscous: tuple[float, ...] = (1.7e-4, 1.9e-4, 1.9e-4, 3e-4, 1e-4, 1e-4, 5e-5)
    smoothing: float = 1.0

    def reflected_inertia(self, dof: int) -> np.ndarray:
        """``R^T diag(J_m) R`` (dof x dof)."""
        R = transmission(dof)
        return R.T @ np.diag(_per_motor("motor_inertia", self.motor_inertia, dof)) @ R

    def apply(self, model: mujoco.MjModel) -> None:
        """Write the reflected rotor inertia into ``model.dof_armature``."""
        J = self.reflected_inertia(model.nv)
        if np.abs(J - np.diag(np.diag(J))).max() > 1e-12:
            raise ParameterError(
                "motor_inertia", self.motor_inertia, "equal values for M2/M3 and M5/M6"
            )
        model.dof_armature[:] = np.diag(J)

    def friction(self, qvel: np.ndarray) -> np.ndarray:
        """Joint torques of the motors' friction at joint velocities ``qvel`` (..., dof)."""
        dof = qvel.shape[-1]
        R = transmission(dof)
        w = qvel @ R.T
        fc = _per_motor("motor_coulomb", self.motor_coulomb, dof)
        fv = _per_motor("motor_viscous", self.motor_viscous, dof)
        return -(fc * np.tanh(w / self.smoothing) + fv * w) @ R


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the recorded signals' noise: rad, rad/s, N m (per joint)."""

    position: float = 2e-5
    velocity: float = 5e-3
    effort: tuple[float, ...] = (0.03, 0.03, 0.02, 0.02, 0.002, 0.002, 0.001)

    def apply(
        self, rng: np.random.Generator, q: np.ndarray, qd: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Noisy copies of (N, dof) position, velocity and effort arrays."""
        effort = _per_motor("effort", self.effort, q.shape[-1])
        return (
            q + self.position * rng.standard_normal(q.shape),
            qd + self.velocity * rng.standard_normal(qd.shape),
            tau + effort * rng.standard_normal(tau.shape),
        )


DEFAULT_NOISE = SensorNoise()


class SimulatedWam:
    """A WAM model with its drive train, under the libbarrett-like controller, stepped at 500 Hz.

    ``drive=None`` leaves the model's own joint dynamics alone (with a zero ``JointDynamics``:
    a friction-free, armature-free rigid-body arm).
    """

    def __init__(
        self,
        robot: RobotDescription,
        *,
        drive: DriveTrain | None = DriveTrain(),
        dynamics: JointDynamics | None = None,
        start: Sequence[float] | None = None,
        move_speed: float = 1.0,
        move_accel: float = 1.5,
    ) -> None:
        self.robot = robot
        self.model = build_model(robot, props=False, dynamics=dynamics)
        self.drive = drive
        if drive is not None:
            drive.apply(self.model)
        self.data = mujoco.MjData(self.model)
        q0 = np.zeros(robot.dof) if start is None else finite_vector("start", start, robot.dof)
        self.data.qpos[:] = q0
        mujoco.mj_forward(self.model, self.data)
        self.controller = WamController(
            self.model, self.data, robot, move_speed=move_speed, move_accel=move_accel
        )

    @property
    def dt(self) -> float:
        return float(self.model.opt.timestep)

    def step(self) -> np.ndarray:
        """One control tick and physics step; returns the commanded joint torques."""
        tau = self.controller.update()
        if self.drive is not None:
            self.data.qfrc_applied[:] = self.drive.friction(self.data.qvel)
        mujoco.mj_step(self.model, self.data)
        return tau
