"""Excitation, the simulated plant, recording and the dataset files of uvs.dynamics."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import require

require("mujoco")

from uvs.dynamics.dataset import Dataset, load_dataset, save_dataset  # noqa: E402
from uvs.dynamics.excitation import fourier_trajectory, gaussian_setpoints  # noqa: E402
from uvs.dynamics.plant import DriveTrain, SimulatedWam, transmission  # noqa: E402
from uvs.dynamics.recording import record_fourier, record_setpoints  # noqa: E402
from uvs.dynamics.samples import estimate_acceleration  # noqa: E402
from uvs.errors import ParameterError  # noqa: E402
from uvs.robots import wam4, wam7  # noqa: E402

ROBOT = wam7()
LOWER, UPPER = np.array(ROBOT.lower), np.array(ROBOT.upper)


def test_gaussian_setpoints_statistics_and_limits() -> None:
    centre = np.array([0.3, 0.2, -0.1, 1.0, -1.5, 0.0, 0.5])
    points = gaussian_setpoints(ROBOT, np.random.default_rng(0), 20000, centre=centre, spread=0.1)
    assert points.shape == (20000, 7)
    assert np.all(points >= LOWER + 0.05) and np.all(points <= UPPER - 0.05)
    std = 0.1 * (UPPER - LOWER) / 2
    assert np.all(np.abs(points.mean(0) - centre) < 4 * std / np.sqrt(20000))
    np.testing.assert_allclose(points.std(0), std, rtol=0.03)  # little clipping at spread 0.1
    wide = gaussian_setpoints(ROBOT, np.random.default_rng(1), 5000, spread=1.0)
    assert np.all(wide >= LOWER + 0.05) and np.all(wide <= UPPER - 0.05)
    assert np.any(np.isclose(wide, UPPER - 0.05))  # clipped, not resampled


def test_single_joint_setpoints_move_one_joint() -> None:
    points = gaussian_setpoints(ROBOT, np.random.default_rng(0), 100, joint=3)
    assert np.ptp(points[:, 3]) > 0.5
    np.testing.assert_array_equal(np.delete(points, 3, axis=1), 0.0)


@pytest.mark.parametrize(
    "kwargs",
    [{"count": 0}, {"spread": 0.0}, {"spread": 2.0}, {"joint": 7}, {"centre": [0.0] * 6}],
)
def test_setpoint_bad_input(kwargs: dict) -> None:
    with pytest.raises(ParameterError):
        gaussian_setpoints(ROBOT, np.random.default_rng(0), **kwargs)


def test_fourier_trajectory_derivatives_limits_and_speed() -> None:
    traj = fourier_trajectory(ROBOT, np.random.default_rng(3), speed=0.5)
    t = np.linspace(0, traj.period, 20001)
    q, qd, qdd = traj.position(t), traj.velocity(t), traj.acceleration(t)
    h = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(q, h, axis=0)[1:-1], qd[1:-1], atol=1e-5)
    np.testing.assert_allclose(np.gradient(qd, h, axis=0)[1:-1], qdd[1:-1], atol=1e-4)
    assert np.all(q >= LOWER + 0.1 - 1e-9) and np.all(q <= UPPER - 0.1 + 1e-9)
    np.testing.assert_allclose(np.abs(qd).max(0), 0.5 * 1.5, rtol=1e-3)  # joints not at their limit
    np.testing.assert_allclose(q.mean(0), traj.centre, atol=1e-3)  # zero-mean around the centre
    np.testing.assert_allclose(q[0], q[-1], atol=1e-9)  # periodic


def test_transmission_coupling_of_motor_friction() -> None:
    assert transmission(7)[1, 2] == pytest.approx(-16.8155) and transmission(4).shape == (4, 4)
    drive = DriveTrain(smoothing=1e-6)
    alone = drive.friction(np.array([0.0, 0.1, 0, 0, 0, 0, 0]))
    assert alone[1] < -0.2 and abs(alone[2]) < 1e-9  # J2 alone: both motors resist J2
    with_j3 = drive.friction(np.array([0.0, 0.01, 0.1, 0, 0, 0, 0]))
    assert abs(with_j3[1]) < 0.01  # J3 dominates M2 and M3: J2's Coulomb part cancels
    J = drive.reflected_inertia(7)
    np.testing.assert_allclose(J, np.diag(np.diag(J)), atol=1e-12)
    with pytest.raises(ParameterError, match="motor_inertia"):
        DriveTrain(motor_inertia=(1e-4, 1e-4, 2e-4, 1e-4, 1e-4, 1e-4, 1e-5)).apply(
            SimulatedWam(ROBOT, drive=None).model
        )


def test_acceleration_estimate_on_uneven_samples() -> None:
    t = np.cumsum(np.tile([0.002, 0.002, 0.002, 0.004], 500))
    v = np.column_stack([np.sin(2 * t), np.cos(3 * t)])
    a = estimate_acceleration(t, v)
    truth = np.column_stack([2 * np.cos(2 * t), -3 * np.sin(3 * t)])
    np.testing.assert_allclose(a[20:-20], truth[20:-20], atol=5e-3)


def test_recording_setpoints_at_400_hz() -> None:
    wam = SimulatedWam(ROBOT)
    points = gaussian_setpoints(ROBOT, np.random.default_rng(0), 3, spread=0.1)
    data = record_setpoints(wam, points, noise=None, dwell=0.2)
    steps = np.diff(data.time)
    assert set(np.round(steps, 6)) <= {0.002, 0.004}
    assert len(data) / data.time[-1] == pytest.approx(400, rel=0.01)
    np.testing.assert_allclose(data.position[-1], points[-1], atol=2e-3)
    assert data.meta["excitation"] == "setpoints" and data.dof == 7
    assert np.abs(data.effort[:, 1]).max() > 2  # J2 carries the arm's weight


def test_recording_fourier_tracks_the_trajectory() -> None:
    traj = fourier_trajectory(ROBOT, np.random.default_rng(2), frequency=0.5, speed=0.3)
    data = record_fourier(SimulatedWam(ROBOT), traj, 2.0, rng=np.random.default_rng(0))
    assert np.abs(data.position - traj.position(data.time)).max() < 0.03
    assert data.time[-1] == pytest.approx(2.0, abs=0.01)


def _small() -> Dataset:
    rng = np.random.default_rng(0)
    t = np.arange(10) * 0.0025
    return Dataset("wam7", ROBOT.names, t, *(rng.normal(size=(10, 7)) for _ in range(3)), {"a": 1})


@pytest.mark.parametrize("suffix", [".json", ".json.gz"])
def test_dataset_round_trip(tmp_path, suffix: str) -> None:
    data = _small()
    back = load_dataset(save_dataset(data, tmp_path / f"d{suffix}"), ROBOT)
    for name in ("time", "position", "velocity", "effort"):
        np.testing.assert_allclose(getattr(back, name), getattr(data, name), atol=1e-6)
    assert back.meta == {"a": 1} and back.joint_names == ROBOT.names


def _write(tmp_path, **changes) -> str:
    path = save_dataset(_small(), tmp_path / "d.json")
    doc = json.loads(path.read_text())
    doc.update(changes)
    for key in [k for k, v in changes.items() if v is None]:
        del doc[key]
    path.write_text(json.dumps(doc).replace('"NaN"', "NaN"))
    return str(path)


@pytest.mark.parametrize(
    "changes, field",
    [
        ({"effort": None}, "effort"),
        ({"time": [0.0, 0.1, 0.1] + [0.2 + i for i in range(7)]}, "time"),
        ({"velocity": [["NaN"] * 7] + [[0.0] * 7] * 9}, "velocity"),
        ({"position": [[0.0] * 6] * 10}, "position"),
        ({"position": [[0.0] * 7] * 9 + [[0.0] * 6]}, "position"),
        ({"robot": "wam4"}, "robot"),
        ({"joint_names": ["J1", "J2", "J3", "J4"]}, "robot"),
    ],
)
def test_dataset_validation_names_file_and_field(tmp_path, changes: dict, field: str) -> None:
    path = _write(tmp_path, **changes)
    with pytest.raises(ParameterError) as err:
        load_dataset(path, ROBOT)
    assert path in str(err.value) and field in str(err.value)


def test_dataset_unreadable_and_missing(tmp_path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ParameterError, match="bad.json"):
        load_dataset(bad)
    with pytest.raises(ParameterError, match="existing file"):
        load_dataset(tmp_path / "none.json")
    with pytest.raises(ParameterError, match="robot"):
        load_dataset(save_dataset(_small(), tmp_path / "d.json"), wam4())
