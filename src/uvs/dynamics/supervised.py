"""A real arm driven through an excitation, every command through the safety supervisor.

The simulated plant (:mod:`uvs.dynamics.recording`) is the robot side and drives its model
directly; a real arm (the WAM over ROS) is driven only through :class:`~uvs.safety.SafeArm`:

- :func:`drive_setpoints`: each set-point reached by blocking moves along the joint-space line,
  none farther than the supervisor's ``max_step`` from the measured position;
- :func:`stream_fourier`: the trajectory followed in velocity mode, ``qdot(t) + gain (q(t) - q)``
  from the supervised reading, clipped to the speed limits; each command lasts one period of the
  stream, so the supervisor stops the arm if the next one does not come in time.

Either stops the arm when it ends, however it ends (a refused command, Ctrl-C).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from uvs.dynamics.excitation import FourierTrajectory
from uvs.errors import positive
from uvs.safety import SafeArm

STEP_MARGIN = 0.9  # moves of at most this fraction of max_step: the reading may lag a little


def drive_setpoints(arm: SafeArm, setpoints: Iterable[np.ndarray]) -> int:
    """Move ``arm`` to every set-point in turn (active-joint vectors); the number of moves."""
    step = arm.config.max_step * STEP_MARGIN
    moves = 0
    try:
        for target in setpoints:
            target = np.asarray(target, dtype=float)
            start = arm.joint_positions()
            n = max(1, math.ceil(float(np.linalg.norm(target - start)) / step))
            for k in range(1, n + 1):  # the last move to the set-point itself
                arm.move_to(target if k == n else start + (target - start) * (k / n))
                moves += 1
    finally:
        arm.stop()
    return moves


def stream_fourier(
    arm: SafeArm,
    trajectory: FourierTrajectory,
    duration: float,
    *,
    rate: float = 50.0,
    position_gain: float = 5.0,
) -> int:
    """Follow ``trajectory`` for ``duration`` s of the arm's clock (after a supervised move to
    its start); the number of velocity commands sent."""
    positive("duration", duration)
    period = 1.0 / positive("rate", rate)
    positive("position_gain", position_gain)
    limits = arm.limits
    start = np.clip(trajectory.position(0.0)[0], limits.lower, limits.upper)
    drive_setpoints(arm, [start])
    clock, sent = arm.clock, 0
    t0 = clock.now()
    try:
        while (t := clock.now() - t0) < duration:
            q = arm.joint_positions()
            qdot = trajectory.velocity(t)[0] + position_gain * (trajectory.position(t)[0] - q)
            arm.command_velocity(np.clip(qdot, -limits.velocity, limits.velocity), period)
            sent += 1
            clock.sleep(period)
    finally:
        arm.stop()
    return sent
