"""The control law apart from the loop (uvs.control.law), against independent computations:
numpy's least squares for the solve, the Broyden formula and the joint limits written here; and
the loop's steps are the law's."""

from __future__ import annotations

import numpy as np
import pytest

from uvs.control.law import ControlLaw, row_weights
from uvs.control.records import StepLog
from uvs.control.servo import Servo, ServoConfig
from uvs.features.layout import FeatureLayout
from uvs.protocols import JointLimits
from uvs.sim.geometric import GeometricWorld
from uvs.sim.scenes import scene

WIDE = JointLimits(np.full(3, -3.0), np.full(3, 3.0), np.full(3, 1.0))


def _law(
    limits: JointLimits = WIDE, used: np.ndarray | None = None, rows: int = 4, **config
) -> ControlLaw:
    config = {"rcond": 1e-6, "max_joint_step": 3.0} | config
    return ControlLaw(ServoConfig(**config), limits, np.ones(rows), used)


def _problem(seed: int = 0, m: int = 4, n: int = 3):
    rng = np.random.default_rng(seed)
    return np.zeros(n), rng.normal(size=m) * 10, rng.normal(size=(m, n)) * 50, rng.normal(size=m)


@pytest.mark.parametrize("solver", ["pinv", "qr", "svd"])
@pytest.mark.parametrize("m", [2, 4])  # fewer features than joints (minimum norm), more
def test_the_step_is_the_least_squares_solution(solver: str, m: int) -> None:
    q, y, J, target = _problem(m=m)
    law = ControlLaw(ServoConfig(solver=solver, rcond=1e-6, max_joint_step=3.0), WIDE, np.ones(m))
    command = law.step(q, y, J, target)
    expected = np.linalg.lstsq(J, target - y, rcond=None)[0]
    np.testing.assert_allclose(command.requested, expected, atol=1e-9)
    np.testing.assert_allclose(command.dq, expected, atol=1e-9)  # within every limit
    s = np.linalg.svd(J, compute_uv=False)
    assert command.condition == pytest.approx(s[0] / s[-1])


def test_damped_least_squares_is_the_damped_formula() -> None:
    q, y, J, target = _problem()
    command = _law(solver="dls", damping=20.0).step(q, y, J, target)
    expected = J.T @ np.linalg.solve(J @ J.T + 20.0**2 * np.eye(4), target - y)
    np.testing.assert_allclose(command.requested, expected, atol=1e-9)


def test_depth_rows_weigh_depth_weight_px_per_metre() -> None:
    layout = FeatureLayout.points([(640, 480)], depth=True)
    weights = row_weights(layout, 500.0)
    np.testing.assert_array_equal(weights, [1.0, 1.0, 500.0])
    J = np.array([[30.0, 5.0], [-4.0, 20.0], [0.02, 0.01]])  # px/rad, px/rad, m/rad
    e = np.array([12.0, -3.0, 0.004])
    limits = JointLimits(np.full(2, -3.0), np.full(2, 3.0), np.ones(2))
    law = ControlLaw(ServoConfig(rcond=1e-6, max_joint_step=3.0), limits, weights)
    command = law.step(np.zeros(2), np.zeros(3), J, e)
    W = np.diag(weights)
    np.testing.assert_allclose(command.requested, np.linalg.lstsq(W @ J, W @ e)[0], atol=1e-12)


def test_joints_left_out_do_not_move_and_the_others_solve_alone() -> None:
    q, y, J, target = _problem()
    used = np.array([True, False, True])
    command = _law(used=used).step(q, y, J, target)
    expected = np.linalg.lstsq(J[:, used], target - y, rcond=None)[0]
    assert command.requested[1] == 0 and command.dq[1] == 0
    np.testing.assert_allclose(command.requested[used], expected, atol=1e-9)


def test_a_long_step_is_clipped_to_max_joint_step_in_its_direction() -> None:
    q, y, J, target = _problem()
    target = y + 100 * (target - y)
    command = _law(max_joint_step=0.25).step(q, y, J, target)
    requested = np.linalg.lstsq(J, target - y, rcond=None)[0]
    assert np.linalg.norm(requested) > 0.25
    np.testing.assert_allclose(command.dq, 0.25 * requested / np.linalg.norm(requested))


def test_a_step_towards_a_limit_stops_short_of_it_in_its_direction() -> None:
    limits = JointLimits(np.full(3, -1.0), np.array([1.0, 0.5, 1.0]), np.ones(3))
    q = np.array([0.0, 0.45, 0.0])
    J = np.eye(3)[:2] * 100.0  # features move with joints 1 and 2
    y, target = np.zeros(2), np.array([5.0, 20.0])  # asks for (0.05, 0.2) rad
    command = _law(limits=limits, rows=2).step(q, y, J, target)
    np.testing.assert_allclose(command.requested, [0.05, 0.2, 0.0], atol=1e-12)
    room = 0.5 - 0.02 - 0.45  # 2 cm of margin inside the limit
    np.testing.assert_allclose(command.dq, command.requested * room / 0.2, atol=1e-12)
    assert limits.contains(q + command.dq)


def test_the_update_is_broydens_formula() -> None:
    _, _, J, _ = _problem()
    dq, dy = np.array([0.1, -0.05, 0.02]), np.array([3.0, -1.0, 2.0, 0.5])
    updated, changed = _law(alpha=0.4, epsilon=0.01).update(J, dq, dy)
    expected = J + 0.4 * np.outer(dy - J @ dq, dq) / (dq @ dq + 0.01)
    assert changed
    np.testing.assert_allclose(updated, expected, atol=1e-12)


def test_no_update_when_it_is_off_or_nothing_moved() -> None:
    _, _, J, _ = _problem()
    dy = np.ones(4)
    same, changed = _law(update_jacobian=False).update(J, np.full(3, 0.1), dy)
    assert not changed and np.array_equal(same, J)
    same, changed = _law().update(J, np.zeros(3), dy)
    assert not changed and np.array_equal(same, J)


def test_the_law_is_pure() -> None:
    q, y, J, target = _problem()
    inputs = [a.copy() for a in (q, y, J, target)]
    law = _law()
    first, second = law.step(q, y, J, target), law.step(q, y, J, target)
    np.testing.assert_array_equal(first.dq, second.dq)
    for before, after in zip(inputs, (q, y, J, target), strict=True):
        np.testing.assert_array_equal(before, after)


def test_every_step_of_the_loop_is_the_laws_least_squares_step_and_update() -> None:
    """The loop's records, recomputed from the record before each: the requested step is the
    least-squares solution of the Jacobian it had, and the Jacobian after it is Broyden's."""
    world = GeometricWorld.build(scene("3dof"), cameras=2, pixel_noise=0.0)
    config = ServoConfig(mode="position", solver="svd", rcond=1e-6, max_steps=12)
    goal = world.sample_target(np.random.default_rng(4))[1]
    log = StepLog()
    result = Servo(world.arm, world.sensor, world.layout, config, [log]).run(goal)
    records = [r for r in log.records if r.phase == "waypoint"]
    assert len(records) >= 5, result.reason
    for before, after in zip(records, records[1:], strict=False):
        e = after.target - before.y
        requested = np.linalg.lstsq(before.jacobian, e, rcond=None)[0]
        np.testing.assert_allclose(after.dq_requested, requested, atol=1e-9)
        dq, dy = after.q - before.q, after.y - before.y
        J = before.jacobian
        expected = J + config.alpha * np.outer(dy - J @ dq, dq) / (dq @ dq + config.epsilon)
        np.testing.assert_allclose(after.jacobian, expected, atol=1e-9)
