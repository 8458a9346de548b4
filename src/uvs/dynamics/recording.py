"""Recording joint states while the simulated WAM follows an excitation.

The simulated recorder samples (time, position, velocity, effort) at ``rate`` Hz from the 500 Hz
loop, so, like the seed's ~400 Hz listener, samples are 2 or 4 ms apart; effort is the commanded
torque of the tick, as wam_node publishes it. Sensor noise is added to the recorded signals.
A real WAM is recorded over ROS by :mod:`uvs.ros.recording` (``uvs dynamics collect --source ros``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from tqdm import tqdm

from uvs.dynamics.dataset import Dataset
from uvs.dynamics.excitation import FourierTrajectory
from uvs.dynamics.plant import DEFAULT_NOISE, SensorNoise, SimulatedWam
from uvs.errors import ParameterError, in_range, positive


class _Log:
    """Samples of a running arm at ``rate`` Hz: each tick at or after the next sample time."""

    def __init__(self, rate: float) -> None:
        self.period = 1.0 / positive("rate", rate)
        self.rows: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
        self._next = -np.inf

    def offer(self, t: float, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> None:
        if t + 1e-9 >= self._next:
            self.rows.append((t, q.copy(), qd.copy(), tau.copy()))
            self._next = max(self._next + self.period, t)

    def dataset(
        self,
        robot: str,
        names: tuple[str, ...],
        noise: SensorNoise | None,
        rng: np.random.Generator,
        meta: dict,
    ) -> Dataset:
        t = np.array([r[0] for r in self.rows])
        q, qd, tau = (np.array([r[i] for r in self.rows]) for i in (1, 2, 3))
        if noise is not None:
            q, qd, tau = noise.apply(rng, q, qd, tau)
        return Dataset(robot, names, t, q, qd, tau, meta)


def _tick(wam: SimulatedWam, log_: _Log, t0: float) -> None:
    d = wam.data
    q, qd, t = d.qpos.copy(), d.qvel.copy(), d.time - t0
    log_.offer(t, q, qd, wam.step())


def record_setpoints(
    wam: SimulatedWam,
    setpoints: np.ndarray,
    *,
    rate: float = 400.0,
    noise: SensorNoise | None = DEFAULT_NOISE,
    rng: np.random.Generator | None = None,
    dwell: float = 0.0,
    progress: bool = False,
    meta: dict[str, Any] | None = None,
) -> Dataset:
    """``move_to`` every set-point in turn (then ``dwell`` s), recording the whole way."""
    setpoints = np.atleast_2d(np.asarray(setpoints, float))
    if setpoints.shape[1] != wam.robot.dof:
        raise ParameterError("setpoints", setpoints.shape, f"(count, {wam.robot.dof})")
    in_range("dwell", dwell, 0.0, 60.0)
    rng = rng if rng is not None else np.random.default_rng(0)
    log_, t0 = _Log(rate), wam.data.time
    dwell_ticks = round(dwell / wam.dt)
    for target in tqdm(setpoints, desc="set-points", disable=not progress, unit="pt"):
        wam.controller.move_to(target)
        while wam.controller.moving:
            _tick(wam, log_, t0)
        for _ in range(dwell_ticks):
            _tick(wam, log_, t0)
    info = {"excitation": "setpoints", "count": len(setpoints), "rate": rate, **(meta or {})}
    return log_.dataset(wam.robot.name, wam.robot.names, noise, rng, info)


def record_fourier(
    wam: SimulatedWam,
    trajectory: FourierTrajectory,
    duration: float | None = None,
    *,
    rate: float = 400.0,
    noise: SensorNoise | None = DEFAULT_NOISE,
    rng: np.random.Generator | None = None,
    position_gain: float = 5.0,
    progress: bool = False,
    meta: dict[str, Any] | None = None,
) -> Dataset:
    """Follow ``trajectory`` for ``duration`` s (one period by default) in velocity mode.

    The arm first moves to the trajectory's start (not recorded); then each tick commands
    ``qdot(t) + position_gain (q(t) - q)`` through the velocity controller (wam_node's
    ``jnt_vel_cmd``), which keeps the arm on the path without a position-streaming mode.
    """
    duration = trajectory.period if duration is None else positive("duration", duration)
    positive("position_gain", position_gain)
    rng = rng if rng is not None else np.random.default_rng(0)
    ctrl = wam.controller
    ctrl.move_to(np.clip(trajectory.position(0.0)[0], ctrl.lower, ctrl.upper))
    while ctrl.moving:
        wam.step()
    log_, t0, mask = _Log(rate), wam.data.time, np.ones(wam.robot.dof, bool)
    ticks = round(duration / wam.dt)
    for k in tqdm(range(ticks), desc="fourier", disable=not progress, unit="tick", miniters=500):
        t = k * wam.dt
        ref = trajectory.position(t)[0]
        qdot = trajectory.velocity(t)[0] + position_gain * (ref - wam.data.qpos)
        ctrl.track_velocity(qdot, mask)
        _tick(wam, log_, t0)
    ctrl.hold()
    info = {"excitation": "fourier", "duration": duration, "rate": rate, **(meta or {})}
    return log_.dataset(wam.robot.name, wam.robot.names, noise, rng, info)
