"""A libbarrett-like joint controller acting on the MuJoCo model through joint torques (500 Hz).

Every tick the torque is the active controller's output, clipped to the reference's torque
limits (libbarrett's ``control_signal_limit``), plus gravity compensation computed from the
model (and an optional ``feedforward`` torque of the references), clipped to the motors' peak
torque (the model's actuator range):

- *position*: joint PID on the set-point (``move_to`` trapezoid, then hold);
- *velocity*: joint velocity PID followed by a first-order low-pass filter (libbarrett's
  ``jv`` controller); joints not under velocity control keep their position set-points. After
  ``velocity_timeout`` s without a command the arm holds where it is (wam_node's semantics);
- *idle*: gravity compensation only.

Velocity references are slowed near the joint limits so a joint can always stop before its
limit (each such intervention is counted in ``limit_interventions``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np

from uvs.errors import ParameterError, finite_vector, positive
from uvs.robots import RobotDescription
from uvs.sim.base import Trapezoid
from uvs.sim.mujoco import mujoco

# libbarrett's joint-velocity controller output filter and velocity feedback filter (rad/s).
VELOCITY_CUTOFF = (180.0, 180.0, 56.0, 56.0, 10.0, 30.0, 3.0)
FEEDBACK_CUTOFF = 180.0

Mode = Literal["idle", "position", "velocity"]
# Optional model torque added to gravity compensation: f(q_ref, qd_ref) -> torques (N m).
FeedForward = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _clip(x: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """``x`` clipped to ``[-limit, limit]`` (cheaper than ``np.clip`` on small vectors)."""
    return np.minimum(np.maximum(x, -limit), limit)


def _low_pass_gain(cutoff: np.ndarray | float, dt: float) -> np.ndarray:
    return 1.0 - np.exp(-np.asarray(cutoff, float) * dt)


class GravityModel:
    """Gravity torques g(q) of a model, computed on a private MjData with zero velocity."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model, self._data = model, mujoco.MjData(model)
        self._out = np.zeros(model.nv)

    def __call__(self, q: np.ndarray) -> np.ndarray:
        d = self._data
        d.qpos[:] = q
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_comPos(self.model, d)
        mujoco.mj_rne(self.model, d, 0, self._out)  # C(q, 0) 0 + g(q)
        return self._out.copy()


class WamController:
    """Position / velocity / idle control of every joint of a WAM model, one ``update`` per step."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        robot: RobotDescription,
        *,
        move_speed: float = 0.5,
        move_accel: float = 0.5,
        velocity_timeout: float = 0.3,
        brake_accel: float = 2.0,
        limit_margin: float = 0.02,
        feedforward: FeedForward | None = None,
    ) -> None:
        if robot.position_gains is None or robot.velocity_gains is None:
            raise ParameterError(
                "robot", robot.name, "a description with position and velocity gains"
            )
        if model.nu != robot.dof or model.nq != robot.dof:
            raise ParameterError("model", model.nq, f"a model of {robot.name} ({robot.dof} joints)")
        self.model, self.data, self.dof = model, data, robot.dof
        self.dt = float(model.opt.timestep)
        pg, vg = robot.position_gains, robot.velocity_gains
        self.kp, self.ki, self.kd = (np.asarray(g, float) for g in (pg.kp, pg.ki, pg.kd))
        self.kvp, self.kvi, self.kvd = (np.asarray(g, float) for g in (vg.kp, vg.ki, vg.kd))
        self.torque_limits = np.asarray(pg.torque_limits, float)
        self._integral_limit = self.torque_limits / np.maximum(self.ki, 1e-12)  # anti-windup
        self.lower, self.upper = np.asarray(robot.lower, float), np.asarray(robot.upper, float)
        self.speed_limits = np.asarray(robot.velocity_limits, float)
        self.move_speed = positive("move_speed", move_speed)
        self.move_accel = positive("move_accel", move_accel)
        self.velocity_timeout = positive("velocity_timeout", velocity_timeout)
        self.brake_accel = positive("brake_accel", brake_accel)
        self.limit_margin = positive("limit_margin", limit_margin)
        self._out_gain = _low_pass_gain(VELOCITY_CUTOFF[: self.dof], self.dt)
        self._fb_gain = _low_pass_gain(FEEDBACK_CUTOFF, self.dt)
        self.gravity = GravityModel(model)
        self.limit_interventions = 0
        self.peak_torque = model.actuator_ctrlrange[:, 1].copy()
        self.control = np.zeros(self.dof)  # this tick's controller torque, before gravity
        self.feedforward = feedforward
        self.compensate_gravity = True  # wam_node's gravity_comp service switches it
        self.hold()

    # --- references -----------------------------------------------------------------------

    @property
    def mode(self) -> Mode:
        return self._mode

    @property
    def setpoint(self) -> np.ndarray:
        return self._q_ref.copy()

    @property
    def moving(self) -> bool:
        """Whether a ``move_to`` trajectory is still running."""
        return self._trajectory is not None

    def hold(self, q: np.ndarray | None = None) -> None:
        """Hold ``q`` (default: where the arm is, inside the limits) with the position PID."""
        here = np.clip(self.data.qpos, self.lower, self.upper)
        self._hold(here if q is None else self._inside("q", q))

    def _hold(self, q_ref: np.ndarray) -> None:
        self._q_ref = q_ref.copy()
        self._qd_ref = np.zeros(self.dof)
        self._trajectory = None
        self._velocity_mask = np.zeros(self.dof, bool)
        self._integral = np.zeros(self.dof)
        self._reset_velocity_loop()
        self._mode = "position"

    def idle(self) -> None:
        """Gravity compensation only."""
        self.hold()
        self._mode = "idle"

    def move_to(self, q: np.ndarray) -> None:
        """Trapezoidal joint-space move to ``q``, from the current set-point if holding."""
        goal = self._inside("q", q)
        if self._mode != "position":
            self.hold()
        self.follow(Trapezoid(self._q_ref.copy(), goal, self.move_speed, self.move_accel))

    def follow(self, path) -> None:  # noqa: ANN001 (at(t) -> (q, qdot), duration)
        """Position set-points ``path.at(t)`` (``t`` s from now) until ``path.duration``, then
        hold the last (a trajectory controller's set-points through the position PID)."""
        if self._mode != "position":
            self.hold()
        self._trajectory, self._t0 = path, self.data.time

    def track_velocity(self, qdot: np.ndarray, joints: np.ndarray) -> None:
        """Follow joint velocities ``qdot`` (rad/s) on the ``joints`` mask; the rest hold."""
        qdot = finite_vector("qdot", qdot, self.dof)
        mask = np.asarray(joints, bool)
        if self._mode != "velocity" or not np.array_equal(mask, self._velocity_mask):
            if self._mode == "position":
                self._hold(self._q_ref)
            else:
                self.hold()
            self._velocity_mask = mask
            self._mode = "velocity"
        self._v_ref = np.where(mask, _clip(qdot, self.speed_limits), 0.0)
        self._last_command = self.data.time

    # --- the 500 Hz loop ------------------------------------------------------------------

    def update(self) -> np.ndarray:
        """Compute this tick's joint torques, write them to ``data.ctrl`` and return them."""
        d = self.data
        q = d.qpos.copy()
        self._qd_f += self._fb_gain * (d.qvel - self._qd_f)
        if self._mode == "velocity" and d.time - self._last_command >= self.velocity_timeout:
            self._hold(self._q_ref)  # velocity joints' set-points follow them: hold here
        tau = np.zeros(self.dof)
        if self._mode != "idle":
            self._advance_trajectory()
            tau = self._position_pid(q)
        if self._mode == "velocity":
            mask = self._velocity_mask
            self._q_ref[mask] = q[mask]  # bumpless switch back to hold
            self._integral[mask] = 0.0
            tau = np.where(mask, self._velocity_pid(q), tau)
        self.control = _clip(tau, self.torque_limits)
        tau = self.control + (self.gravity(q) if self.compensate_gravity else 0.0)
        if self.feedforward is not None:  # reference velocity: v_ref on velocity joints
            qd_ref = np.where(self._velocity_mask, self._v_ref, self._qd_ref)
            tau = tau + self.feedforward(self._q_ref.copy(), qd_ref)
        tau = _clip(tau, self.peak_torque)
        d.ctrl[:] = tau
        return tau

    def _advance_trajectory(self) -> None:
        if self._trajectory is None:
            return
        t = self.data.time + self.dt - self._t0  # the reference for the end of this step
        self._q_ref, self._qd_ref = self._trajectory.at(t)
        if t >= self._trajectory.duration:
            self._trajectory = None

    def _position_pid(self, q: np.ndarray) -> np.ndarray:
        e = self._q_ref - q
        self._integral = _clip(self._integral + e * self.dt, self._integral_limit)
        return self.kp * e + self.ki * self._integral + self.kd * (self._qd_ref - self._qd_f)

    def _velocity_pid(self, q: np.ndarray) -> np.ndarray:
        v_ref = self._braked(q, self._v_ref)
        e = v_ref - self._qd_f
        self._v_integral += e * self.dt
        raw = self.kvp * e + self.kvi * self._v_integral + self.kvd * (e - self._v_error) / self.dt
        self._v_error = e
        self._v_out += self._out_gain * (raw - self._v_out)
        return self._v_out

    def _braked(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``v`` slowed so every joint can stop ``limit_margin`` inside its limits."""
        two_a = 2 * self.brake_accel
        up = np.sqrt(two_a * np.maximum(self.upper - self.limit_margin - q, 0.0))
        down = np.sqrt(two_a * np.maximum(q - self.lower - self.limit_margin, 0.0))
        braked = np.minimum(np.maximum(v, -down), up)
        if (braked != v).any():
            self.limit_interventions += 1
        return braked

    def _reset_velocity_loop(self) -> None:
        self._v_ref = np.zeros(self.dof)
        self._v_integral = np.zeros(self.dof)
        self._v_error = np.zeros(self.dof)
        self._v_out = np.zeros(self.dof)
        self._qd_f = self.data.qvel.copy()
        self._last_command = self.data.time

    def _inside(self, name: str, q: np.ndarray) -> np.ndarray:
        q = finite_vector(name, q, self.dof)
        if np.any(q < self.lower) or np.any(q > self.upper):
            raise ParameterError(name, q, f"joint positions within {self.lower} .. {self.upper}")
        return q.copy()
