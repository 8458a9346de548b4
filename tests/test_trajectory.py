import numpy as np
import pytest

from uvs.control.trajectory import (
    TRAJECTORIES,
    bezier_waypoints,
    convergence_target,
    line_waypoints,
    waypoints,
)
from uvs.errors import ParameterError

START = np.array([100.0, 400.0])
GOAL = np.array([500.0, 300.0])
UP = np.array([0.0, -1.0])


def _steps(points):
    return np.linalg.norm(np.diff(points, axis=0), axis=1)


def _unit(v):
    return v / np.linalg.norm(v)


@pytest.mark.parametrize("n", [2, 3, 15, 40])
def test_line(n):
    start, goal = np.array([1.0, 2.0, 0.5]), np.array([4.0, -2.0, 0.9])
    pts = line_waypoints(start, goal, n)
    assert pts.shape == (n, 3)
    np.testing.assert_array_equal(pts[0], start)
    np.testing.assert_array_equal(pts[-1], goal)
    steps = _steps(pts)
    np.testing.assert_allclose(steps, np.linalg.norm(goal - start) / (n - 1))
    # every point on the segment
    t = (pts - start) @ (goal - start) / np.sum((goal - start) ** 2)
    np.testing.assert_allclose(start + t[:, None] * (goal - start), pts, atol=1e-12)


def test_line_default_count():
    assert line_waypoints(START, GOAL).shape == (15, 2)


@pytest.mark.parametrize("uniformity", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("turn", [0.0, 0.5, 2.0])
def test_bezier_endpoints_exact(turn, uniformity):
    pts = bezier_waypoints(START, GOAL, 15, turn=turn, uniformity=uniformity, direction=UP)
    assert pts.shape == (15, 2)
    np.testing.assert_array_equal(pts[0], START)
    np.testing.assert_array_equal(pts[-1], GOAL)


@pytest.mark.parametrize(
    ("start", "goal", "direction"),
    [
        (START, GOAL, UP),
        (START, GOAL, 5 * UP),  # normalised
        (np.array([1.0, 2.0, 3.0]), np.array([3.0, 1.0, 2.0]), np.array([0.0, 0.0, 1.0])),
        (
            np.array([10.0, 50.0, 12.0, 50.0]),
            np.array([60.0, 70.0, 55.0, 72.0]),
            np.array([0.0, -1.0, 0.0, -1.0]),
        ),
    ],
)
def test_bezier_end_tangents(start, goal, direction):
    pts = bezier_waypoints(start, goal, 2001, turn=1.0, direction=direction)
    u = _unit(direction)
    np.testing.assert_allclose(_unit(pts[1] - pts[0]), u, atol=2e-2)
    np.testing.assert_allclose(_unit(pts[-1] - pts[-2]), -u, atol=2e-2)


def test_bezier_leaves_and_arrives_vertically_in_image():
    pts = bezier_waypoints(START, GOAL, 15, turn=0.5, direction=UP)
    # leaves upward (v decreases), arrives from above (v increasing into the goal)
    assert pts[1, 1] < START[1] and abs(pts[1, 0] - START[0]) < abs(pts[1, 1] - START[1])
    assert pts[-2, 1] < GOAL[1] and abs(pts[-2, 0] - GOAL[0]) < abs(pts[-2, 1] - GOAL[1])


@pytest.mark.parametrize("turn", [0.0, 0.5, 3.0])
def test_bezier_without_direction_is_line(turn):
    start, goal = np.array([1.0, 2.0, 0.5]), np.array([4.0, -2.0, 0.9])
    np.testing.assert_allclose(
        bezier_waypoints(start, goal, 15, turn=turn), line_waypoints(start, goal, 15), atol=1e-9
    )


@pytest.mark.parametrize("turn", [0.0, 0.5, 1.0])
def test_bezier_uniform_spacing(turn):
    steps = _steps(bezier_waypoints(START, GOAL, 15, turn=turn, uniformity=1.0, direction=UP))
    assert (steps.max() - steps.min()) / steps.mean() < 0.02


@pytest.mark.parametrize("turn", [0.1, 0.5, 2.0])
def test_bezier_uniform_is_equal_arc_length(turn):
    # Chords shrink where the curve bends sharply, but arc lengths stay equal: a 15-point
    # trajectory is every 50th point of a 701-point one, and each block has the same length.
    coarse = bezier_waypoints(START, GOAL, 15, turn=turn, direction=UP)
    fine = bezier_waypoints(START, GOAL, 14 * 50 + 1, turn=turn, direction=UP)
    np.testing.assert_allclose(fine[::50], coarse, atol=1e-6 * np.linalg.norm(GOAL - START))
    arcs = _steps(fine).reshape(14, 50).sum(axis=1)
    assert (arcs.max() - arcs.min()) / arcs.mean() < 1e-3


@pytest.mark.parametrize("direction", [None, UP])
def test_bezier_ease_clusters_at_ends(direction):
    steps = _steps(bezier_waypoints(START, GOAL, 15, turn=0.5, uniformity=0.0, direction=direction))
    middle = steps[len(steps) // 2]
    assert steps[0] < 0.2 * middle
    assert steps[-1] < 0.2 * middle
    half = _steps(bezier_waypoints(START, GOAL, 15, turn=0.5, uniformity=0.5, direction=direction))
    assert steps[0] < half[0] < middle


@pytest.mark.parametrize("turn", [0.0, 0.5, 2.0, 10.0])
def test_bezier_within_hull_bound(turn):
    L = np.linalg.norm(GOAL - START)
    pts = bezier_waypoints(START, GOAL, 50, turn=turn, uniformity=0.3, direction=UP)
    assert np.all(np.linalg.norm(pts - START, axis=1) <= turn * L + L + 1e-9)


def test_bezier_degenerate_start_equals_goal():
    pts = bezier_waypoints(START, START, 5, direction=UP)
    np.testing.assert_array_equal(pts, np.tile(START, (5, 1)))


def test_waypoints_dispatch():
    assert TRAJECTORIES == ("line", "bezier")
    np.testing.assert_array_equal(waypoints("line", START, GOAL, 7), line_waypoints(START, GOAL, 7))
    np.testing.assert_array_equal(
        waypoints("bezier", START, GOAL, 7, turn=0.8, uniformity=0.2, direction=UP),
        bezier_waypoints(START, GOAL, 7, turn=0.8, uniformity=0.2, direction=UP),
    )
    # a line ignores Bezier options, so callers can pass one configuration to either kind
    np.testing.assert_array_equal(
        waypoints("line", START, GOAL, 7, turn=0.8, direction=UP), line_waypoints(START, GOAL, 7)
    )


def test_convergence_target():
    y, goal = np.array([0.0, 10.0, 1.0]), np.array([4.0, 2.0, 0.5])
    np.testing.assert_allclose(convergence_target(y, goal), [2.0, 6.0, 0.75])
    # repeated halving converges geometrically
    for _ in range(30):
        y = convergence_target(y, goal)
    assert np.linalg.norm(y - goal) < 1e-8


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: waypoints("spline", START, GOAL), "kind"),
        (lambda: waypoints("bezier", START, GOAL, twist=1.0), "trajectory option"),
        (lambda: line_waypoints(START, GOAL, 1), "n"),
        (lambda: line_waypoints(START, GOAL, 2.5), "n"),
        (lambda: bezier_waypoints(START, GOAL, 0), "n"),
        (lambda: waypoints("line", START, GOAL, True), "n"),
        (lambda: bezier_waypoints(START, GOAL, turn=-0.1), "turn"),
        (lambda: bezier_waypoints(START, GOAL, turn=np.nan), "turn"),
        (lambda: bezier_waypoints(START, GOAL, uniformity=1.1), "uniformity"),
        (lambda: bezier_waypoints(START, GOAL, uniformity=-0.1), "uniformity"),
        (lambda: bezier_waypoints(START, GOAL, direction=[0.0, 0.0]), "direction"),
        (lambda: bezier_waypoints(START, GOAL, direction=[0.0, 1.0, 0.0]), "direction"),
        (lambda: bezier_waypoints(START, GOAL, direction=[np.nan, 1.0]), "direction"),
        (lambda: line_waypoints([np.nan, 1.0], GOAL), "start"),
        (lambda: bezier_waypoints(START, [1.0, np.inf]), "goal"),
        (lambda: line_waypoints(START, [1.0, 2.0, 3.0]), "goal"),
        (lambda: line_waypoints(np.ones((2, 2)), GOAL), "start"),
        (lambda: convergence_target([1.0, 2.0], [1.0]), "goal"),
        (lambda: convergence_target([1.0, np.nan], [1.0, 2.0]), "y"),
    ],
)
def test_bad_input(call, name):
    with pytest.raises(ParameterError, match=name) as info:
        call()
    assert info.value.name == name
