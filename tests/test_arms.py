"""The UR5e, Panda and Gen3 descriptions: FK against independent products of the vendors' DH
tables and their published poses, Jacobians against finite differences, and the MuJoCo model
(the libbarrett-like controller holds, tracks and moves; its kinematics: test_arm_records)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import require

from uvs.robots import ROBOTS, gen3, panda, robot, ur5e

PI = np.pi
NEW_ARMS = ("ur5e", "panda", "gen3")


def _rx(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def _rz(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1]])


def _t(x: float = 0.0, z: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[0, 3], T[2, 3] = x, z
    return T


def _standard(rows, q, base=None) -> np.ndarray:
    """Rz(theta) Tz(d) Tx(a) Rx(alpha) per (a, alpha, d, offset) row."""
    T = np.eye(4) if base is None else base
    for (a, alpha, d, offset), qi in zip(rows, q, strict=True):
        T = T @ _rz(qi + offset) @ _t(z=d) @ _t(x=a) @ _rx(alpha)
    return T


# The vendors' tables as published (a, alpha, d, theta offset)
UR5E = [
    (0, PI / 2, 0.1625, 0),
    (-0.425, 0, 0, 0),
    (-0.3922, 0, 0, 0),
    (0, PI / 2, 0.1333, 0),
    (0, -PI / 2, 0.0997, 0),
    (0, 0, 0.0996, 0),
]
PANDA_CRAIG = [  # a_{i-1}, alpha_{i-1}, d_i
    (0, 0, 0.333),
    (0, -PI / 2, 0),
    (0, PI / 2, 0.316),
    (0.0825, PI / 2, 0),
    (-0.0825, -PI / 2, 0.384),
    (0, PI / 2, 0),
    (0.088, PI / 2, 0),
]
GEN3 = [
    (0, PI / 2, -0.2848, 0),
    (0, PI / 2, -0.0118, PI),
    (0, PI / 2, -0.4208, PI),
    (0, PI / 2, -0.0128, PI),
    (0, PI / 2, -0.3143, PI),
    (0, PI / 2, 0, PI),
    (0, PI, -0.1674, PI),
]


def _panda_reference(q: np.ndarray) -> np.ndarray:
    """Craig's product Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i) Tz(d_i), then the flange."""
    T = np.eye(4)
    for (a, alpha, d), qi in zip(PANDA_CRAIG, q, strict=True):
        T = T @ _rx(alpha) @ _t(x=a) @ _rz(qi) @ _t(z=d)
    return T @ _t(z=0.107)


REFERENCES = {
    "ur5e": lambda q: _standard(UR5E, q),
    "panda": _panda_reference,
    "gen3": lambda q: _standard(GEN3, q, base=_rx(PI)),
}


def test_the_arms_are_registered():
    assert {"ur5e", "panda", "gen3"} <= set(ROBOTS)
    assert (robot("ur5e").dof, robot("panda").dof, robot("gen3").dof) == (6, 7, 7)


@pytest.mark.parametrize("name", NEW_ARMS)
def test_fk_equals_the_vendor_table(name):
    r = robot(name)
    chain = r.chain()
    rng = np.random.default_rng(5)
    for _ in range(50):
        q = rng.uniform(r.lower, r.upper)
        np.testing.assert_allclose(chain.fk(q), REFERENCES[name](q), atol=1e-12)


def test_published_poses():
    # zero configurations, hand-derived from the tables
    np.testing.assert_allclose(
        ur5e().chain().tool_position(np.zeros(6)),
        [-0.425 - 0.3922, -(0.1333 + 0.0996), 0.1625 - 0.0997],
        atol=1e-12,
    )
    T = panda().chain().fk(np.zeros(7))
    np.testing.assert_allclose(T[:3, 3], [0.088, 0, 0.333 + 0.316 + 0.384 - 0.107], atol=1e-12)
    np.testing.assert_allclose(T[:3, 2], [0, 0, -1], atol=1e-12)  # the flange looks down
    np.testing.assert_allclose(
        gen3().chain().tool_position(np.zeros(7)),
        [0, -(0.0118 + 0.0128), 0.2848 + 0.4208 + 0.3143 + 0.1674],
        atol=1e-12,
    )
    # the vendors' named poses: Franka's "ready" flange, Kinova's Home tool position
    np.testing.assert_allclose(
        panda().chain().tool_position(panda().home), [0.307, 0, 0.590], atol=2e-3
    )
    np.testing.assert_allclose(
        gen3().chain().tool_position(gen3().home), [0.457, 0.001, 0.434], atol=2e-3
    )


@pytest.mark.parametrize("name", NEW_ARMS)
def test_jacobian_matches_finite_differences(name):
    r = robot(name)
    chain = r.chain()
    rng = np.random.default_rng(6)
    h = 1e-6
    for _ in range(5):
        q = rng.uniform(r.lower, r.upper)
        numeric = np.column_stack(
            [
                (chain.tool_position(q + h * e) - chain.tool_position(q - h * e)) / (2 * h)
                for e in np.eye(r.dof)
            ]
        )
        np.testing.assert_allclose(chain.jacobian(q)[:3], numeric, atol=1e-8)


@pytest.mark.parametrize("name", NEW_ARMS)
def test_limits_and_data(name):
    r = robot(name)
    assert len(r.lower) == len(r.upper) == len(r.home) == len(r.velocity_limits) == r.dof
    assert np.all(np.asarray(r.lower) < r.home) and np.all(np.asarray(r.home) < r.upper)
    assert len(r.inertia) == r.dof and all(link.mass > 0 for link in r.inertia)
    assert len(set(r.names)) == r.dof


# ---------------------------------------------------------------- the MuJoCo model

mujoco = require("mujoco")


@pytest.mark.parametrize("name", NEW_ARMS)
def test_controller_holds_tracks_velocity_and_moves(name):
    from uvs.sim.mujoco.controller import WamController
    from uvs.sim.mujoco.mjcf import build_model

    r = robot(name)
    model = build_model(r, props=False)
    data = mujoco.MjData(model)
    data.qpos[:] = r.home
    mujoco.mj_forward(model, data)
    controller = WamController(model, data, r)

    def run(seconds: float) -> None:
        for _ in range(round(seconds / model.opt.timestep)):
            controller.update()
            mujoco.mj_step(model, data)

    run(2.0)  # holding home under gravity
    np.testing.assert_allclose(data.qpos, r.home, atol=1e-3)
    for j in range(r.dof):
        controller.hold()
        run(0.3)
        start = data.qpos.copy()
        mask = np.arange(r.dof) == j
        for _ in range(50):  # 0.2 rad/s for 1 s, commands at 50 Hz
            controller.track_velocity(0.2 * mask, mask)
            run(0.02)
        assert 0.9 * 0.2 <= data.qpos[j] - start[j] <= 1.02 * 0.2
        np.testing.assert_allclose(data.qpos[~mask], start[~mask], atol=5e-3)
    goal = np.clip(np.asarray(r.home) + 0.3, r.lower, r.upper)
    controller.move_to(goal)
    run(4.0)
    np.testing.assert_allclose(data.qpos, goal, atol=2e-3)


# ---------------------------------------------------------------- the scenes on these arms


@pytest.mark.parametrize("name", NEW_ARMS)
def test_scenes_carry_over_with_targets_in_view_and_inside_the_limits(name):
    from uvs.sim.scenes import LIMIT_MARGIN, SCENES, scene

    r = robot(name)
    wam = SCENES["3dof-near"]
    arm = scene("3dof-near", name)
    assert arm.robot_name == name and len(arm.active) == 3
    # the hand starts where the WAM's does, and each mapped joint moves it the same way
    wam_subset, arm_subset = wam.subset(), arm.subset()
    np.testing.assert_allclose(
        arm_subset.marker_position(arm.start_active()),
        wam_subset.marker_position(wam.start_active()),
        atol=0.1,
    )
    for k, i in enumerate(wam.active):
        wam_moved = wam_subset.marker_jacobian(wam.start_active())[:, k]
        arm_moved = r.scenes.signs[i] * arm_subset.marker_jacobian(arm.start_active())[:, k]
        assert wam_moved @ arm_moved > 0.9 * np.linalg.norm(wam_moved) * np.linalg.norm(arm_moved)
    for j, (low, high) in zip(arm.active, arm.target_ranges, strict=True):
        assert r.lower[j] + LIMIT_MARGIN <= low < high <= r.upper[j] - LIMIT_MARGIN
    rng = np.random.default_rng(1)
    camera = arm.cameras(1)[0]
    uv, _ = camera.project(
        np.array([arm_subset.marker_position(arm.sample_joints(rng)) for _ in range(200)])
    )
    inside = (uv[:, 0] > 20) & (uv[:, 0] < 620) & (uv[:, 1] > 20) & (uv[:, 1] < 460)
    assert inside.mean() >= 0.95


@pytest.mark.parametrize("name", NEW_ARMS)
def test_the_demo_pick_finds_the_cube_face(name):
    from uvs.runs.build import auto_task
    from uvs.sim.mujoco.world import MujocoWorld
    from uvs.sim.scenes import scene

    world = MujocoWorld.build(scene("3dof-near", name), cameras=1, depth=True, hand="box")
    try:
        task, tool_point = auto_task(world, seed=0)
        corners = task.regions[0]
        assert corners.shape == (4, 2)
        assert np.all((corners > 0) & (corners < [640, 480]))
        side = np.linalg.norm(np.diff(corners[[0, 1, 2, 3, 0]], axis=0), axis=1)
        assert np.all(side > 15)  # a face seen from the front, not edge-on
        assert np.linalg.norm(tool_point) < 0.3
    finally:
        world.close()


@pytest.mark.slow
@pytest.mark.parametrize("name", NEW_ARMS)
def test_demo_reaches_on_each_arm(name, tmp_path):
    import json

    from uvs.cli.main import main
    from uvs.sim.scenes import scene

    assert main(["demo", "--robot", name, "--headless", "--out", str(tmp_path)]) == 0
    (folder,) = tmp_path.iterdir()
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["success"] and summary["config"]["arm"]["robot"] == name
    assert summary["final_error_px"] < 2.0 and (folder / "run.mp4").stat().st_size > 0
    first = json.loads((folder / "steps.jsonl").read_text().splitlines()[0])
    # from the arm's own start of the scene (the exploration moved it a little)
    np.testing.assert_allclose(first["q"], scene("3dof-near", name).start_active(), atol=0.1)
