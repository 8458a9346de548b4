"""What a joint_trajectory_controller makes of a trajectory_msgs/JointTrajectory: its points in
time, from the state the arm is in when it arrives.

As ros2_controllers' spline sampler: the segments (the arm's state to the first point, then point
to point) are linear when an end has positions only, cubic when both ends have velocities and
quintic when both also have accelerations; after the last point the arm holds it. As its
``validate_trajectory_msg`` (Humble to Rolling), a trajectory is refused unless it names every one
of the controller's joints (no partial goals, the default), has points (an empty one is refused,
not a stop), finite positions (velocities and accelerations, when given, for every joint),
strictly increasing ``time_from_start`` from 0, and a last point at rest
(``allow_nonzero_velocity_at_trajectory_end`` is false from Jazzy on). A trajectory starts at its
header stamp (0: on arrival), so one that took a while to arrive is followed from where it should
be by now (:func:`started`).
"""

from __future__ import annotations

import bisect
import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvs.ros2 import inputs


@dataclass(frozen=True)
class Waypoint:
    """A state at ``time`` s: positions, and velocities and accelerations when given."""

    time: float
    q: np.ndarray
    v: np.ndarray | None = None
    a: np.ndarray | None = None

    def derivatives(self) -> list[np.ndarray]:
        """The state's known derivatives, lowest first (accelerations only with velocities)."""
        known = [self.q]
        if self.v is not None:
            known.append(self.v)
            if self.a is not None:
                known.append(self.a)
        return known


def _coefficients(duration: float, start: Waypoint, end: Waypoint) -> np.ndarray:
    """Polynomial coefficients (lowest order first, a column per joint) over ``duration`` s
    matching the derivatives both ends give."""
    order = min(len(start.derivatives()), len(end.derivatives()))  # 1 linear, 2 cubic, 3 quintic
    degree = 2 * order - 1
    rows, values = [], []
    for t, point in ((0.0, start), (duration, end)):
        for k, value in enumerate(point.derivatives()[:order]):
            rows.append(
                [math.perm(j, k) * t ** (j - k) if j >= k else 0.0 for j in range(degree + 1)]
            )
            values.append(value)
    return np.linalg.solve(np.array(rows), np.array(values))


class JointPath:
    """Positions and velocities in time from ``start`` (at 0) through ``points``; what
    ``follow`` on a simulated arm takes (``at(t)``, ``duration``)."""

    def __init__(self, start: Waypoint, points: Sequence[Waypoint]) -> None:
        self.goal, self.duration = points[-1].q.copy(), points[-1].time
        self._starts, self._segments = [], []
        for a, b in zip([start, *points[:-1]], points, strict=True):
            if b.time > a.time:  # a first point at 0 s replaces the start
                self._starts.append(a.time)
                self._segments.append(_coefficients(b.time - a.time, a, b))

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities ``t`` s after the start (the last point's, at rest, after
        it)."""
        if t >= self.duration or not self._segments:
            return self.goal.copy(), np.zeros_like(self.goal)
        i = max(0, bisect.bisect_right(self._starts, t) - 1)
        c, s = self._segments[i], max(0.0, t - self._starts[i])
        powers = s ** np.arange(len(c))
        q = powers @ c
        v = (np.arange(1, len(c)) * powers[:-1]) @ c[1:]
        return q, v


def _seconds(duration) -> float:  # noqa: ANN001 (builtin_interfaces/Duration)
    return duration.sec + duration.nanosec * 1e-9


def waypoints(msg, joints: Sequence[str]) -> list[Waypoint]:  # noqa: ANN001 (JointTrajectory)
    """The points of ``msg`` in ``joints``' order (:class:`~uvs.ros2.inputs.Refused`: unknown or
    missing joints, no points, wrong lengths, NaN, times not strictly increasing from 0, a last
    point that moves)."""
    unknown = [n for n in msg.joint_names if n not in joints]
    if unknown:
        raise inputs.Refused(f"unknown joints {', '.join(unknown)}")
    index = inputs.name_index(msg.joint_names, joints, "the trajectory")
    n, points, before = len(msg.joint_names), [], 0.0
    for i, p in enumerate(msg.points):
        t = _seconds(p.time_from_start)
        if t < before or (i > 0 and t == before):
            raise inputs.Refused(f"point {i}'s time_from_start {t:g} s is not after {before:g} s")
        extra = [
            None if len(values) == 0 else inputs.finite(name, values, n)[index]
            for name, values in (("velocities", p.velocities), ("accelerations", p.accelerations))
        ]
        points.append(Waypoint(t, inputs.finite("positions", p.positions, n)[index], *extra))
        before = t
    if not points:
        raise inputs.Refused("empty trajectory received")
    if points[-1].v is not None and np.any(points[-1].v != 0):
        raise inputs.Refused("the last point's velocities are not zero")
    return points


def started(points: list[Waypoint], late: float) -> list[Waypoint]:
    """``points`` in time from the arrival of a trajectory stamped ``late`` s before it: the
    points passed by then are left out (the arm goes from its state to the next one, as the
    controller samples a trajectory at the time since its stamp); one that ended before it
    arrived is refused, as the controller's. A stamp ahead of the clock starts on arrival."""
    late = max(0.0, late)
    if points[-1].time <= late:
        raise inputs.Refused(
            f"the trajectory ends in the past (stamped {late:.3f} s before it arrived, "
            f"{points[-1].time:.3f} s long)"
        )
    return [dataclasses.replace(p, time=p.time - late) for p in points if p.time > late]
