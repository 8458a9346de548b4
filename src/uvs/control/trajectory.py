"""Waypoints in feature space and convergence-step sub-goals (seed 3.5).

Points may have any dimension d: (u, v), (u, v, z), stereo (u1, v1, u2, v2), ...
"""

from __future__ import annotations

from typing import Any

import numpy as np

from uvs.errors import ParameterError, choice, finite_vector, in_range

TRAJECTORIES = ("line", "bezier")

_BEZIER_OPTIONS = ("turn", "uniformity", "direction")
_DENSE = 4097  # samples of the curve used for the arc-length reparameterisation


def line_waypoints(start: Any, goal: Any, n: int = 15) -> np.ndarray:
    """``n`` equidistant points on the segment from ``start`` to ``goal`` (both included)."""
    start, goal = _endpoints(start, goal)
    t = np.linspace(0.0, 1.0, _count(n))[:, None]
    points = start + t * (goal - start)
    points[-1] = goal
    return points


def bezier_waypoints(
    start: Any,
    goal: Any,
    n: int = 15,
    *,
    turn: float = 0.5,
    uniformity: float = 1.0,
    direction: Any = None,
) -> np.ndarray:
    """``n`` points on a cubic Bezier curve from ``start`` to ``goal`` (both included).

    With a ``direction`` (a vector in feature space, normalised here) the control points are
    ``start + turn L u`` and ``goal + turn L u`` (``L = ||goal - start||``, ``u`` the unit
    direction): the curve leaves along ``+u`` and arrives moving along ``-u``, turning more for a
    larger ``turn``. Without one the curve is the straight line. ``uniformity`` = 1 spaces the
    points at equal arc length, 0 clusters them at both ends (ease ``(1 - cos(pi s)) / 2``);
    values in between blend the two arc-length fractions.
    """
    start, goal = _endpoints(start, goal)
    n = _count(n)
    if not (np.isfinite(turn) and turn >= 0):
        raise ParameterError("turn", turn, "a finite number >= 0")
    uniformity = in_range("uniformity", uniformity, 0.0, 1.0)
    delta = goal - start
    if direction is None:
        p1, p2 = start + delta / 3.0, start + 2.0 * delta / 3.0
    else:
        u = finite_vector("direction", direction, start.size)
        norm = np.linalg.norm(u)
        if norm == 0:
            raise ParameterError("direction", direction, "a non-zero vector")
        offset = turn * np.linalg.norm(delta) * (u / norm)
        p1, p2 = start + offset, goal + offset

    t_dense = np.linspace(0.0, 1.0, _DENSE)
    dense = _cubic(start, p1, p2, goal, t_dense)
    arc = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))))
    if arc[-1] == 0:
        return np.tile(start, (n, 1))

    s = np.linspace(0.0, 1.0, n)
    fraction = uniformity * s + (1.0 - uniformity) * (1.0 - np.cos(np.pi * s)) / 2.0
    t = np.interp(fraction * arc[-1], arc, t_dense)
    points = _cubic(start, p1, p2, goal, t)
    points[0], points[-1] = start, goal
    return points


def waypoints(kind: str, start: Any, goal: Any, n: int = 15, **kw: Any) -> np.ndarray:
    """Waypoints of trajectory ``kind`` (one of :data:`TRAJECTORIES`).

    ``kw`` are the Bezier options (``turn``, ``uniformity``, ``direction``); a line ignores them.
    """
    choice("kind", kind, TRAJECTORIES)
    for key in kw:
        choice("trajectory option", key, _BEZIER_OPTIONS)
    if kind == "line":
        return line_waypoints(start, goal, n)
    return bezier_waypoints(start, goal, n, **kw)


def convergence_target(y: Any, goal: Any) -> np.ndarray:
    """Convergence-step sub-goal: the point halfway between the features ``y`` and ``goal``."""
    y = finite_vector("y", y)
    goal = finite_vector("goal", goal, y.size)
    return (y + goal) / 2.0


def _endpoints(start: Any, goal: Any) -> tuple[np.ndarray, np.ndarray]:
    start = finite_vector("start", start)
    return start, finite_vector("goal", goal, start.size)


def _count(n: Any) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
        raise ParameterError("n", n, "an integer >= 2")
    return int(n)


def _cubic(
    p0: np.ndarray, p1: np.ndarray, p2: np.ndarray, p3: np.ndarray, t: np.ndarray
) -> np.ndarray:
    t = t[:, None]
    s = 1.0 - t
    return s**3 * p0 + 3.0 * s**2 * t * p1 + 3.0 * s * t**2 * p2 + t**3 * p3
