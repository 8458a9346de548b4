"""Tests for uvs.robots: WAM descriptions, the 3-axis arm and active joint subsets."""

from __future__ import annotations

import numpy as np
import pytest

from uvs.errors import ParameterError
from uvs.robots import ActiveSubset, ThreeAxisArm, wam4, wam7

PI = np.pi

# shared/reference/wam.md
WAM_LOWER = (-2.6, -2.0, -2.8, -0.9, -4.76, -1.6, -3.0)
WAM_UPPER = (2.6, 2.0, 2.8, 3.1, 1.24, 1.6, 3.0)
WAM_HOME = (0.0, -2.0, 0.0, 3.13, 0.0, 0.0, 0.0)
# (a, alpha, d) per joint
WAM_DH = (
    (0.0, -PI / 2, 0.0),
    (0.0, PI / 2, 0.0),
    (0.045, -PI / 2, 0.55),
    (-0.045, PI / 2, 0.0),
    (0.0, -PI / 2, 0.30),
    (0.0, PI / 2, 0.0),
    (0.0, 0.0, 0.0609),
)


def _dh(a: float, alpha: float, d: float, theta: float) -> np.ndarray:
    """Rz(theta) Tz(d) Tx(a) Rx(alpha), built from elementary matrices (independent of uvs)."""
    c, s = np.cos(theta), np.sin(theta)
    rz = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    tz = np.eye(4)
    tz[2, 3] = d
    tx = np.eye(4)
    tx[0, 3] = a
    ca, sa = np.cos(alpha), np.sin(alpha)
    rx = np.array([[1.0, 0, 0, 0], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1]])
    return rz @ tz @ tx @ rx


def _reference_tool(q: np.ndarray, n: int, tool: float) -> np.ndarray:
    T = np.eye(4)
    for (a, alpha, d), qi in zip(WAM_DH[:n], q, strict=True):
        T = T @ _dh(a, alpha, d, qi)
    return (T @ np.array([0.0, 0.0, tool, 1.0]))[:3]


# ---------------------------------------------------------------- descriptions


def test_wam7_description_matches_reference():
    r = wam7()
    assert r.dof == 7
    np.testing.assert_allclose(r.lower, WAM_LOWER)
    np.testing.assert_allclose(r.upper, WAM_UPPER)
    np.testing.assert_allclose(r.home, WAM_HOME)
    for link, (a, alpha, d) in zip(r.links, WAM_DH, strict=True):
        assert (link.a, link.alpha, link.d) == pytest.approx((a, alpha, d))
    np.testing.assert_allclose(r.velocity_limits, [1.5] * 7)
    assert r.names == ("J1", "J2", "J3", "J4", "J5", "J6", "J7")


def test_wam4_description_matches_reference():
    r = wam4()
    assert r.dof == 4
    np.testing.assert_allclose(r.lower, WAM_LOWER[:4])
    np.testing.assert_allclose(r.upper, WAM_UPPER[:4])
    np.testing.assert_allclose(r.home, (0.0, -2.0, 0.0, 3.13))
    np.testing.assert_allclose(r.velocity_limits, [0.5] * 4)
    assert r.tool_offset == pytest.approx(0.35)
    # libbarrett's wam4.conf: its own position gains, the 7-DOF velocity gains of joints 1-4
    pg, vg = r.position_gains, r.velocity_gains
    assert (pg.kp, pg.ki, pg.kd) == ((900, 2500, 600, 500), (2.5, 5, 2.5, 0.5), (10, 20, 10, 2.5))
    assert pg.torque_limits == (25, 20, 15, 15)
    assert (vg.kp, vg.ki, vg.kd) == ((42, 42, 18, 18), (0, 0, 0, 0), (0, 0, 0, 0))
    assert r.inertia[3].mass == pytest.approx(1.0651)  # the 4-DOF outer link


def test_wam7_fk_sanity_values():
    chain = wam7().chain()
    # zero configuration: straight up, 0.55 + 0.30 + 0.0609 m
    np.testing.assert_allclose(chain.fk(np.zeros(7))[:3, 3], [0.0, 0.0, 0.9109], atol=1e-9)
    np.testing.assert_allclose(chain.fk(WAM_HOME)[:3, 3], [-0.212, 0.0, 0.007], atol=1.5e-3)


def test_wam4_tool_is_035_m_beyond_joint_4():
    r = wam4()
    chain = r.chain()
    np.testing.assert_allclose(chain.fk(np.zeros(4))[:3, 3], [0.0, 0.0, 0.55 + 0.35], atol=1e-9)
    rng = np.random.default_rng(11)
    for _ in range(10):
        q = rng.uniform(r.lower, r.upper)
        T = chain.fk(q)
        F = chain.frames(q)[-1]
        # the tool frame is joint 4's frame moved 0.35 m along its z axis
        np.testing.assert_allclose(T[:3, 3], F[:3, 3] + 0.35 * F[:3, 2], atol=1e-12)
        np.testing.assert_allclose(T[:3, 3], _reference_tool(q, 4, 0.35), atol=1e-12)


def test_wam7_fk_matches_independent_dh_product():
    r = wam7()
    chain = r.chain()
    rng = np.random.default_rng(12)
    for _ in range(10):
        q = rng.uniform(r.lower, r.upper)
        np.testing.assert_allclose(chain.fk(q)[:3, 3], _reference_tool(q, 7, 0.0), atol=1e-12)


def test_joint_index_by_name_and_number():
    r = wam7()
    assert r.joint_index("J2") == 1 == r.joint_index(2)
    assert r.joint_index("J7") == 6 == r.joint_index(7)
    for bad in ("J8", "shoulder", 0, 8, -1):
        with pytest.raises(ParameterError) as info:
            r.joint_index(bad)
        assert info.value.name == "joint"


# ---------------------------------------------------------------- three-axis arm


@pytest.fixture(params=["wam4", "wam7"])
def arm(request) -> ThreeAxisArm:
    return ThreeAxisArm(wam4() if request.param == "wam4" else wam7())


def test_three_axis_fk_equals_dh_chain(arm: ThreeAxisArm):
    rng = np.random.default_rng(1)
    assert np.allclose(arm.subset.marker, 0.0)
    n = arm.robot.dof
    for _ in range(50):
        q = rng.uniform(arm.lower, arm.upper)
        expected = arm.subset.marker_position(q)
        np.testing.assert_allclose(arm.fk(q), expected, atol=1e-12)
        # and against an independent DH product with joint 3 (and the wrist) locked at zero
        full = np.zeros(n)
        full[[0, 1, 3]] = q
        np.testing.assert_allclose(
            arm.fk(q), _reference_tool(full, n, arm.robot.tool_offset), atol=1e-12
        )


def test_three_axis_limits_are_joints_1_2_4(arm: ThreeAxisArm):
    np.testing.assert_allclose(arm.lower, np.array(WAM_LOWER)[[0, 1, 3]])
    np.testing.assert_allclose(arm.upper, np.array(WAM_UPPER)[[0, 1, 3]])


def test_three_axis_ik_round_trip(arm: ThreeAxisArm):
    rng = np.random.default_rng(2)
    for _ in range(100):
        q = rng.uniform(arm.lower, arm.upper)
        p = arm.fk(q)
        result = arm.ik(p)
        assert result.success, result.message
        np.testing.assert_allclose(arm.fk(result.q), p, atol=1e-9)
        for s in result.solutions:
            assert np.all(s >= arm.lower) and np.all(s <= arm.upper)
            np.testing.assert_allclose(arm.fk(s), p, atol=1e-9)
        # q itself is a solution, so it is among them (nearest to itself as reference)
        assert any(np.allclose(s, q, atol=1e-7) for s in result.solutions)
        nearest = arm.ik(p, reference=q)
        np.testing.assert_allclose(nearest.q, q, atol=1e-7)
        dists = [np.linalg.norm(s - q) for s in nearest.solutions]
        assert dists == sorted(dists)


def test_three_axis_ik_agrees_with_numerical_ik(arm: ThreeAxisArm):
    rng = np.random.default_rng(3)
    chain = arm.subset.chain
    n = arm.robot.dof
    # keep the elbow bent: near the straight arm the two elbow solutions merge
    straight = np.arctan2(0.045, 0.55) + np.arctan2(0.045, arm.forearm)
    tested = 0
    while tested < 15:
        q = rng.uniform(arm.lower + 0.1, arm.upper - 0.1)
        if abs(q[2] - straight) < 0.3:
            continue
        tested += 1
        p = arm.fk(q)
        closed = arm.ik(p)
        assert closed.success
        numeric = chain.ik(
            p, np.zeros(n), joints=[0, 1, 3], restarts=10, rng=np.random.default_rng(4)
        )
        assert numeric.success, numeric.message
        np.testing.assert_allclose(chain.tool_position(numeric.q), p, atol=1e-5)
        # locked joints did not move
        locked = np.setdiff1d(np.arange(n), [0, 1, 3])
        np.testing.assert_allclose(numeric.q[locked], 0.0)
        # the numerical solution is one of the (finitely many) closed-form ones
        gaps = [np.max(np.abs(s - numeric.q[[0, 1, 3]])) for s in closed.solutions]
        assert min(gaps) < 1e-3
        # started near the closed-form solution, the numerical IK converges to it
        for s in closed.solutions:
            start = arm.subset.expand(s + rng.uniform(-0.05, 0.05, 3))
            near = chain.ik(p, start, joints=[0, 1, 3])
            assert near.success
            np.testing.assert_allclose(near.q[[0, 1, 3]], s, atol=1e-3)


def test_three_axis_ik_out_of_reach(arm: ThreeAxisArm):
    for p in ([2.0, 0.0, 0.0], [0.0, 0.5, 1.5], [0.0, 0.0, 0.01]):
        result = arm.ik(p)
        assert result.success is False
        assert result.q is None
        assert "reach" in result.message


# ---------------------------------------------------------------- active subsets


def test_subset_expand_reduce_round_trip():
    r = wam7()
    locked = np.array([0.1, -0.2, 0.3, 1.0, -0.5, 0.4, 0.7])
    sub = ActiveSubset(r, (0, 1, 3), locked=locked)
    rng = np.random.default_rng(5)
    q = rng.uniform(sub.lower, sub.upper)
    full = sub.expand(q)
    assert full.shape == (7,)
    np.testing.assert_array_equal(sub.reduce(full), q)
    np.testing.assert_array_equal(full[[2, 4, 5, 6]], locked[[2, 4, 5, 6]])
    np.testing.assert_array_equal(full[[0, 1, 3]], q)
    # reduce then expand restores a full vector whose locked entries match
    np.testing.assert_array_equal(sub.expand(sub.reduce(locked)), locked)
    # expanding does not change the stored locked values
    np.testing.assert_array_equal(sub.locked, locked)
    assert sub.names == ("J1", "J2", "J4")
    np.testing.assert_allclose(sub.lower, [-2.6, -2.0, -0.9])
    np.testing.assert_allclose(sub.upper, [2.6, 2.0, 3.1])


def test_subset_defaults_lock_at_home():
    sub = ActiveSubset(wam7(), (1, 3))
    np.testing.assert_array_equal(sub.expand(np.array([0.5, 0.6]))[[0, 2, 4, 5, 6]], 0.0)
    np.testing.assert_allclose(sub.locked, WAM_HOME)


def test_marker_position_is_fixed_in_the_tool_frame():
    r = wam7()
    sub = ActiveSubset(r, (1, 3), locked=np.zeros(7), marker=(0.05, 0.0, 0.1))
    q = np.array([0.3, 1.0])
    full = np.zeros(7)
    full[[1, 3]] = q
    T = r.chain().fk(full)
    np.testing.assert_allclose(
        sub.marker_position(q), T[:3, :3] @ [0.05, 0.0, 0.1] + T[:3, 3], atol=1e-12
    )


def test_marker_jacobian_matches_finite_differences():
    r = wam7()
    rng = np.random.default_rng(6)
    for active in ((0, 1, 3), tuple(range(7)), (4, 5, 6)):
        locked = rng.uniform(np.array(r.lower) + 0.2, np.array(r.upper) - 0.2)
        sub = ActiveSubset(r, active, locked=locked, marker=(0.06, -0.03, 0.15))
        for _ in range(5):
            q = rng.uniform(sub.lower + 0.1, sub.upper - 0.1)
            J = sub.marker_jacobian(q)
            assert J.shape == (3, len(active))
            h = 1e-6
            fd = np.column_stack(
                [
                    (sub.marker_position(q + h * e) - sub.marker_position(q - h * e)) / (2 * h)
                    for e in np.eye(len(active))
                ]
            )
            np.testing.assert_allclose(J, fd, atol=1e-7)


@pytest.mark.parametrize("active", [(), (0, 0), (0, 7), (-1, 2)])
def test_bad_active_joints_raise(active):
    with pytest.raises(ParameterError) as info:
        ActiveSubset(wam7(), active)
    assert info.value.name == "active_joints"


def test_bad_locked_or_marker_raise():
    with pytest.raises(ParameterError):
        ActiveSubset(wam7(), (0,), locked=np.zeros(3))
    with pytest.raises(ParameterError):
        ActiveSubset(wam7(), (0,), marker=(0.0, np.nan, 0.0))
