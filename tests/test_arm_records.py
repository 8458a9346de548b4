"""Every registered arm's record (and the template's example) passes the same checks: the MuJoCo
model built from the record puts its frames where the DH chain does, the limits and the scenes'
starts are consistent, its ROS 2 presets name one joint per joint, and (registered arms) a short
servo run in the geometric world reaches. A record without an entry raises naming both."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import require

from uvs.errors import ParameterError
from uvs.robots import ROBOTS, RobotDescription, robot
from uvs.robots._template import example
from uvs.sim.scenes import LIMIT_MARGIN, SCENES

mujoco = require("mujoco")

RECORDS = {**{name: robot(name) for name in ROBOTS}, "example": example()}
EVERY = pytest.mark.parametrize("name", sorted(RECORDS))
WAM_DOF = 7  # the scenes are written for the 7-DOF WAM's joints


def _rz(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1]])


def _rx(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def _moved(x: float = 0.0, z: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[0, 3], T[2, 3] = x, z
    return T


def _frames(r: RobotDescription, q: np.ndarray) -> list[np.ndarray]:
    """DH frames 0..n and the tool frame, multiplied out here (independent of uvs.geometry)."""
    T = np.eye(4)
    if r.mount is not None:
        m = r.mount
        T = _rz(m.offset) @ _moved(z=m.d) @ _moved(x=m.a) @ _rx(m.alpha)
    frames = [T]
    for link, qi in zip(r.links, q, strict=True):
        T = T @ _rz(qi + link.offset) @ _moved(z=link.d) @ _moved(x=link.a) @ _rx(link.alpha)
        frames.append(T)
    return [*frames, T @ _moved(z=r.tool_offset)]


@EVERY
def test_the_mujoco_model_puts_every_frame_where_the_dh_table_does(name):
    from uvs.sim.mujoco.mjcf import build_model

    r = RECORDS[name]
    marker = np.array([0.06, 0.0, 0.15])
    model = build_model(r, props=False, marker=marker)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(11)
    for _ in range(200):
        q = rng.uniform(r.lower, r.upper)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        *frames, tool = _frames(r, q)
        for i in range(1, r.dof + 1):
            site = data.site(f"frame{i}")
            np.testing.assert_allclose(site.xpos, frames[i][:3, 3], atol=1e-9)
            np.testing.assert_allclose(site.xmat.reshape(3, 3), frames[i][:3, :3], atol=1e-9)
        np.testing.assert_allclose(data.site("tool").xpos, tool[:3, 3], atol=1e-9)
        np.testing.assert_allclose(data.site("tool").xmat.reshape(3, 3), tool[:3, :3], atol=1e-9)
        np.testing.assert_allclose(data.site("marker").xpos, (tool @ [*marker, 1])[:3], atol=1e-9)
        np.testing.assert_allclose(r.chain().fk(q), tool, atol=1e-12)
    peaks = [model.actuator(joint).ctrlrange[1] for joint in r.names]
    np.testing.assert_allclose(peaks, r.dynamics.peak_torque)


def _scenes_on(r: RobotDescription) -> list:
    """Every scene the arm takes, as a run configures it (a WAM takes those of its joints)."""
    from uvs.runs.config import RunConfig

    return [
        RunConfig(scene=name, arm={"robot": r.name}).servo_scene()
        for name, base in SCENES.items()
        if not r.scenes.native or max(base.active) < r.dof
    ]


@EVERY
def test_limits_dynamics_and_scene_starts_are_consistent(name):
    r = RECORDS[name]
    lower, upper = np.asarray(r.lower), np.asarray(r.upper)
    assert len(r.lower) == len(r.upper) == len(r.home) == len(r.velocity_limits) == r.dof
    assert np.all(lower < upper) and np.all(np.asarray(r.velocity_limits) > 0)
    assert len(set(r.names)) == r.dof and len(r.inertia) == r.dof
    for gains in (r.position_gains, r.velocity_gains):
        assert len(gains.kp) == len(gains.ki) == len(gains.kd) == r.dof
    for values in dataclasses.astuple(r.dynamics):
        assert len(values) == r.dof and min(values) >= 0
    mapping = r.scenes
    if not mapping.native:
        assert len(mapping.start) == r.dof and len(mapping.joints) == WAM_DOF
        mapped = [j for j in mapping.joints if j is not None]
        assert len(set(mapped)) == len(mapped) and all(0 <= j < r.dof for j in mapped)
        assert np.all(lower < mapping.start) and np.all(np.asarray(mapping.start) < upper)
    if name not in ROBOTS:
        return  # the scenes run on registered arms only
    for sc in _scenes_on(r):
        start = np.asarray(sc.start)
        assert sc.robot().dof == r.dof and np.all(lower < start) and np.all(start < upper)
        for j, (low, high) in zip(sc.active, sc.target_ranges, strict=True):
            assert lower[j] <= low < high <= upper[j]
            if not mapping.native:
                assert lower[j] + LIMIT_MARGIN <= low and high <= upper[j] - LIMIT_MARGIN


@EVERY
def test_the_ros2_presets_name_one_joint_per_joint(name):
    from uvs.ros2.controllers import PRESETS, Controllers, robot_preset

    r = RECORDS[name]
    for given in r.ros2:
        controllers = PRESETS.get(given.name) or Controllers(given.joints or r.names)
        assert len(controllers.joints) == r.dof == len(set(controllers.joints))
    if name in ROBOTS:
        assert robot_preset(name) == r.ros2[0].name
        assert all(PRESETS[given.name].trajectory == given.trajectory for given in r.ros2)


def test_the_presets_are_the_records_and_their_names_unique():
    from uvs.ros2.controllers import PRESETS

    names = [given.name for name in ROBOTS for given in robot(name).ros2]
    assert sorted(names) == sorted(PRESETS) and len(set(names)) == len(names)
    assert {"wam7", "wam4", "ur", "panda", "fr3", "kortex"} <= set(PRESETS)
    assert all(name == robot(name).name for name in ROBOTS)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_a_short_geometric_run_reaches(name):
    from uvs.control.records import Outcome
    from uvs.runs.build import build
    from uvs.runs.config import RunConfig

    config = RunConfig(world="geometric", scene="3dof", seed=1, arm={"robot": name})
    with build(config) as run:
        result = run.execute()
    assert result.outcome == Outcome.REACHED, result.reason
    assert result.success and result.commands_refused == 0


@pytest.mark.parametrize("entry", ["dynamics", "scenes", "ros2"])
def test_a_record_without_an_entry_raises_naming_the_arm_and_the_entry(entry, monkeypatch):
    from uvs.ros2.controllers import robot_preset
    from uvs.sim.mujoco.mjcf import build_model
    from uvs.sim.scenes import scene

    lacking = dataclasses.replace(robot("ur5e"), **{entry: None if entry != "ros2" else ()})
    monkeypatch.setitem(ROBOTS, "ur5e", lambda: lacking)
    use = {
        "dynamics": lambda: build_model(lacking),
        "scenes": lambda: scene("3dof", "ur5e"),
        "ros2": lambda: robot_preset("ur5e"),
    }[entry]
    with pytest.raises(ParameterError, match=rf"ur5e\.{entry}=.*the ur5e record's {entry}"):
        use()
