"""The arm as fast as the tracker can follow: speeds from the camera's frames, not a fixed rate.

A tracker follows its target from one frame to the next only if it moved less than the tracker's
reach (pixels per frame: a registration tracker's search converges from a few pixels away).
:class:`Governor` learns, for each set of joints that moves, how many pixels per tracked frame a
motion at a given speed makes and gives the speed (a fraction of the joint speed limits) at
which the next one makes half the reach; a set's first motion goes at ``first``, slowly.
:class:`PacedArm` puts it between an arm driver with a settable ``speed`` (``Ros2Arm``) and the
servo: each move (the exploration's, position mode's) is timed at the governed speed, and what
the tracker saw of it (:meth:`uvs.features.live.LiveFeatures.peak_motion`) teaches the governor.
Velocity commands pass unchanged: the servo's own clip (``servo.max_joint_speed``) bounds them,
and what the supervisor records as sent is what the driver gets.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np

from uvs.errors import in_range

log = logging.getLogger(__name__)

REACH = 8.0  # px per frame a registration tracker follows (16 px/frame lost ESM over ROS 2)
FIRST = 0.1  # the speed fraction of a set of joints' first motion
LOWEST = 0.02  # the slowest speed fraction
GROWTH = 2.0  # a motion goes at most this many times faster than the last one of its joints
MOVED = 1e-6  # rad: a joint that moves less is not moving
STILL = 0.5  # px per frame: less is no measurable motion (the speed may only grow)


class Governor:
    """Speed fractions (0, 1] per set of moving joints, from the pixels per frame a motion made:
    the next motion aims at ``reach / 2`` px per frame."""

    def __init__(self, reach: float = REACH, first: float = FIRST, highest: float = 1.0) -> None:
        self.reach = in_range("reach", reach, 0.0, 1e3, low_open=True)
        self.first = in_range("first", first, LOWEST, 1.0)
        self.highest = in_range("highest", highest, LOWEST, 1.0)
        self.speeds: dict[tuple[int, ...], float] = {}

    def speed(self, joints: tuple[int, ...]) -> float:
        """The speed fraction for a motion of ``joints`` (0-based active joints)."""
        key = tuple(sorted(joints))
        if key in self.speeds:
            return self.speeds[key]
        # never moved together: as slow as the slowest of them alone (or its first motion)
        return min((self.speeds.get((j,), self.first) for j in key), default=self.first)

    def observe(self, joints: tuple[int, ...], speed: float, px_per_frame: float) -> float:
        """Learn from a motion of ``joints`` at ``speed`` whose tracked point moved up to
        ``px_per_frame`` between two tracked frames; returns their next speed."""
        if px_per_frame < STILL:
            wanted = self.highest
        else:
            wanted = speed * (self.reach / 2) / px_per_frame
        new = float(np.clip(wanted, LOWEST, min(self.highest, GROWTH * speed)))
        if px_per_frame > self.reach:
            log.warning(
                "joints %s at %.0f %% of their speed limits moved the target %.1f px per "
                "frame, over the tracker's reach (%.1f px): now %.0f %%",
                [j + 1 for j in joints],
                100 * speed,
                px_per_frame,
                self.reach,
                100 * new,
            )
        self.speeds[tuple(sorted(joints))] = new
        return new


class PacedArm:
    """An arm driver (with a settable ``speed``) whose motions go at ``governor``'s speeds,
    learnt from ``peak_motion()``: the most pixels the tracked point moved between two tracked
    frames since the last call (:meth:`uvs.features.live.LiveFeatures.peak_motion`)."""

    def __init__(self, arm, governor: Governor, peak_motion: Callable[[], float]) -> None:  # noqa: ANN001
        self.arm, self.governor, self.peak_motion = arm, governor, peak_motion
        self._last: tuple[tuple[int, ...], float] | None = None  # the last motion's joints, speed

    def __getattr__(self, name: str):  # noqa: ANN204 (the driver's dof, limits, clock, ...)
        return getattr(self.arm, name)

    def _start(self, moving: np.ndarray) -> float:
        """Learn from the last motion (its frames are tracked: the servo measured since), set
        and return the speed of this one, of the joints ``moving``."""
        peak = self.peak_motion()
        if self._last is not None:
            self.governor.observe(*self._last, peak)
        joints = tuple(int(j) for j in np.flatnonzero(moving))
        speed = self.governor.speed(joints)
        self.arm.speed = speed
        self._last = (joints, speed) if joints else None
        return speed

    def move_to(self, q: np.ndarray, blocking: bool = True) -> None:
        self._start(np.abs(np.asarray(q, float) - self.arm.joint_positions()) > MOVED)
        self.arm.move_to(q, blocking)

    def command_velocity(self, qdot: np.ndarray) -> None:
        self.arm.command_velocity(qdot)  # the servo's speed (the next move learns from more)
