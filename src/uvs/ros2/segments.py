"""What a ros2_control arm client sends, as numbers: trajectory points that end at rest, and the
velocity profile of a move through a forward velocity controller.

A joint trajectory controller follows a trajectory's points in time (``time_from_start``, from
its header stamp, or its arrival for a stamp 0) and replaces the trajectory it follows
with each new one, from the arm's current state; recent ros2_controllers refuse an empty
trajectory and, unless ``allow_nonzero_velocity_at_trajectory_end``, one whose last point moves.
So every trajectory here ends with a point at rest, and a velocity is held by
:func:`velocity_segment`'s short segments re-sent while the command holds: if they stop coming,
the arm comes to rest within :data:`SEGMENT` + :data:`RAMP` s of the last one's stamp.
"""

from __future__ import annotations

import numpy as np

SEGMENT = 0.2  # s a velocity segment holds its velocity (the streaming thread re-sends sooner)
RAMP = 0.1  # s from a velocity to rest at constant deceleration
REACH = (0.05, 5.0)  # s, rad/s^2: a segment reaches its velocity in this long, or at this rate
MIN_HOLD = 0.01  # s: the shortest hold of a segment (else it is a stop) and ramp of a stop
SMOOTH = 0.2  # a velocity change up to this fraction of the velocity is spread over the segment
ACCEL_TIME = 0.25  # s a velocity-controlled move takes to reach its speed
GAIN = 5.0  # 1/s: a velocity-controlled move's feedback near its target

Point = tuple[float, np.ndarray, np.ndarray]  # time_from_start (s), positions, velocities


def velocity_segment(
    q: np.ndarray, v: np.ndarray, qdot: np.ndarray, until: float = SEGMENT + RAMP
) -> list[Point]:
    """From ``q`` moving at ``v``: to ``qdot`` at constant acceleration (:data:`REACH`, in at
    most half the segment; a change up to :data:`SMOOTH` x ``qdot`` over the whole segment, so
    a small error in ``q`` is not made up at once), held until :data:`SEGMENT` s, then to rest
    in :data:`RAMP` s; at rest by ``until`` s if that is sooner (a deadline: the hold is cut,
    and with no time left to hold it is :func:`to_rest`). (A cubic between two points whose
    displacement is their mean velocity x the time is a constant acceleration.)"""
    hold = min(SEGMENT, until - RAMP)
    if hold < MIN_HOLD:
        return to_rest(q, v)
    change = float(np.max(np.abs(qdot - v)))
    zero = np.zeros_like(q)
    if change <= SMOOTH * float(np.max(np.abs(qdot))):  # at speed: an error is made up slowly
        held = q + qdot * hold
        return [(hold, held, qdot), (hold + RAMP, held + qdot * RAMP / 2, zero)]
    reach = min(max(REACH[0], change / REACH[1]), hold / 2)
    reached = q + (v + qdot) * reach / 2
    held = reached + qdot * (hold - reach)
    rest = held + qdot * RAMP / 2
    return [(reach, reached, qdot), (hold, held, qdot), (hold + RAMP, rest, zero)]


def to_rest(q: np.ndarray, qdot: np.ndarray, until: float = RAMP) -> list[Point]:
    """From ``q`` moving at ``qdot``: to rest in :data:`RAMP` s at constant deceleration, or by
    ``until`` s if that is sooner (a deadline; at least :data:`MIN_HOLD`)."""
    ramp = min(RAMP, max(MIN_HOLD, until))
    return [(ramp, q + qdot * ramp / 2, np.zeros_like(q))]


def message(kind: type, point_kind: type, names: list[str], points: list[Point], stamp: float):  # noqa: ANN201
    """A ``trajectory_msgs/JointTrajectory`` (``kind``) of ``points`` for joints ``names``,
    starting at ``stamp`` (s on the graph's clock; the controller follows it from there, so its
    flight and the sender's delays do not make it end later; 0: on arrival)."""
    msg = kind(joint_names=names)
    sec, nanosec = divmod(round(stamp * 1e9), 1_000_000_000)
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    for t, q, qdot in points:
        point = point_kind(positions=q.tolist(), velocities=qdot.tolist())
        sec, nanosec = divmod(round(t * 1e9), 1_000_000_000)
        point.time_from_start.sec, point.time_from_start.nanosec = sec, nanosec
        msg.points.append(point)
    return msg


def approach(error: np.ndarray, previous: np.ndarray, top: np.ndarray, dt: float) -> np.ndarray:
    """The next velocity of a move ``error`` from its target, ``previous`` the last one sent:
    at most ``top`` per joint, changing by at most ``top / ACCEL_TIME`` per second, slow enough
    to stop at that deceleration, and :data:`GAIN` x the error near the target."""
    accel = top / ACCEL_TIME
    brake = np.sqrt(2.0 * accel * np.abs(error))
    wanted = np.sign(error) * np.minimum.reduce([top, brake, GAIN * np.abs(error)])
    return np.clip(wanted, previous - accel * dt, previous + accel * dt)
