"""Inverse-dynamics models, splits and metrics of uvs.dynamics."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import require

mujoco = require("mujoco")
torch = require("torch")

from uvs.dynamics.evaluation import Metrics, segment_split, shuffled_split, table_41  # noqa: E402
from uvs.dynamics.registry import load_model, make_model, save_model  # noqa: E402
from uvs.dynamics.regressor import nominal_parameters, rigid_body_regressor  # noqa: E402
from uvs.dynamics.samples import Samples  # noqa: E402
from uvs.errors import ParameterError  # noqa: E402
from uvs.robots import wam4, wam7  # noqa: E402
from uvs.sim.mujoco.mjcf import JointDynamics, build_model  # noqa: E402

ROBOT = wam7()
ZERO = (0.0,) * 7


def _states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    lo, hi = np.array(ROBOT.lower) + 0.1, np.array(ROBOT.upper) - 0.1
    return rng.uniform(lo, hi, (n, 7)), rng.normal(0, 1, (n, 7)), rng.normal(0, 3, (n, 7))


def _mj_inverse(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Friction- and armature-free MuJoCo WAM: the rigid body alone."""
    model = build_model(ROBOT, props=False, dynamics=JointDynamics(ZERO, ZERO, ZERO, (50.0,) * 7))
    data, out = mujoco.MjData(model), []
    for row in zip(q, qd, qdd, strict=True):
        data.qpos[:], data.qvel[:], data.qacc[:] = row
        mujoco.mj_inverse(model, data)
        out.append(data.qfrc_inverse.copy())
    return np.array(out)


def test_regressor_reproduces_mj_inverse() -> None:
    q, qd, qdd = _states(200, 0)
    Y = rigid_body_regressor(ROBOT, q, qd, qdd)
    np.testing.assert_allclose(Y @ nominal_parameters(ROBOT), _mj_inverse(q, qd, qdd), atol=1e-9)


def test_physics_least_squares_recovers_rigid_body_and_friction() -> None:
    viscous, coulomb = np.linspace(0.1, 0.7, 7), np.linspace(0.05, 0.35, 7)

    def samples(seed: int) -> Samples:
        q, qd, qdd = _states(600, seed)
        tau = _mj_inverse(q, qd, qdd) + viscous * qd + coulomb * np.tanh(qd / 0.01)
        return Samples(q, qd, qdd, tau)

    train, test = samples(1), samples(2)
    model = make_model("physics", ROBOT).fit(train, train)
    np.testing.assert_allclose(model.predict(test), test.tau, atol=1e-6)
    np.testing.assert_allclose(model.theta[70:77], viscous, atol=1e-6)
    np.testing.assert_allclose(model.theta[77:], coulomb, atol=1e-6)


def _toy(n: int, seed: int) -> Samples:
    """A smooth known function of the state: the networks must learn it."""
    rng = np.random.default_rng(seed)
    q, qd, qdd = rng.uniform(-1, 1, (3, n, 7))
    tau = np.sin(q) + 0.5 * qd * np.roll(q, 1, axis=1) + 0.3 * qdd
    return Samples(q, qd, qdd, tau)


@pytest.mark.parametrize("kind, limit", [("mlp_acc", 0.1), ("linear", 0.4), ("mean", 1.05)])
def test_models_learn_a_known_function(kind: str, limit: float) -> None:
    torch.set_num_threads(1)
    train, val, test = _toy(4000, 0), _toy(1000, 1), _toy(1000, 2)
    model = make_model(kind, ROBOT, **({"max_epochs": 200} if kind == "mlp_acc" else {}))
    model.fit(train, val, seed=0)
    rel = np.sqrt(((model.predict(test) - test.tau) ** 2).mean()) / test.tau.std()
    assert rel < limit


@pytest.mark.parametrize("kind", ["mean", "linear", "physics", "mlp", "hybrid"])
def test_saved_models_reload_identically(tmp_path, kind: str) -> None:
    torch.set_num_threads(1)
    train = _toy(500, 0)
    config = {"max_epochs": 2} if kind in ("mlp", "hybrid") else {}
    model = make_model(kind, ROBOT, **config).fit(train, _toy(200, 1), seed=3)
    back = load_model(save_model(model, tmp_path / kind), ROBOT)
    test = _toy(100, 2)
    np.testing.assert_array_equal(back.predict(test), model.predict(test))
    assert back.config() == model.config()


def test_loading_refuses_other_arms_formats_and_bad_weights(tmp_path) -> None:
    path = save_model(
        make_model("mlp", ROBOT, max_epochs=1).fit(_toy(300, 0), _toy(100, 1)), tmp_path / "m"
    )
    with pytest.raises(ParameterError, match="robot"):
        load_model(path, wam4())
    doc = json.loads(path.read_text())
    doc["parameters"]["hidden.weight"] = doc["parameters"]["hidden.weight"][:-1]
    path.write_text(json.dumps(doc))
    with pytest.raises(ParameterError, match="hidden.weight"):
        load_model(path, ROBOT)
    path.write_text('{"format": "uvs-dynamics-model/1"}')  # weights in a .pt file: train again
    with pytest.raises(ParameterError, match="format"):
        load_model(path, ROBOT)


def test_bad_model_input() -> None:
    with pytest.raises(ParameterError, match="model"):
        make_model("svm", ROBOT)
    with pytest.raises(ParameterError, match="hidden"):
        make_model("mlp", ROBOT, hidden=0)
    with pytest.raises(ParameterError, match="samples"):
        make_model("linear", wam4()).fit(_toy(50, 0), _toy(50, 1))


def test_segment_split_keeps_segments_apart() -> None:
    lengths = [5000, 3000]
    split = segment_split(lengths, np.random.default_rng(0), segments=10, guard=25)
    parts = [split.train, split.val, split.test]
    for a in range(3):
        for b in range(a + 1, 3):
            assert not np.intersect1d(parts[a], parts[b]).size
            # no sample of one part within the guard of another part's sample
            gaps = np.abs(parts[a][:, None] - parts[b][None, : 50000 // len(parts[b])]).min()
            assert gaps > 2 * 25 - 1
    assert sum(p.size for p in parts) == sum(lengths) - 2 * 25 * (2 * 9)
    assert split.val.size > 0 and split.test.size > 0
    assert [len(np.flatnonzero(np.diff(p) > 1)) for p in parts] != [0, 0, 0]  # whole segments


def test_shuffled_split_partitions_all_samples() -> None:
    split = shuffled_split(1000, np.random.default_rng(0))
    together = np.concatenate([split.train, split.val, split.test])
    np.testing.assert_array_equal(np.sort(together), np.arange(1000))
    assert (split.train.size, split.val.size, split.test.size) == (700, 150, 150)
    with pytest.raises(ParameterError, match="fractions"):
        shuffled_split(10, np.random.default_rng(0), (0.5, 0.5, 0.5))


def test_metrics_match_hand_computation() -> None:
    measured = np.array([[0.0, 1.0], [2.0, 1.0], [4.0, 3.0]])
    predicted = np.array([[1.0, 1.0], [2.0, 1.0], [4.0, 1.0]])
    m = Metrics.of(predicted, measured)
    np.testing.assert_allclose(m.rmse, [np.sqrt(1 / 3), np.sqrt(4 / 3)])
    np.testing.assert_allclose(m.nrmse, [100 * np.sqrt(1 / 3) / 4, 100 * np.sqrt(4 / 3) / 2])
    np.testing.assert_allclose(m.nmse, [100 * (1 / 3) / (8 / 3), 100 * (4 / 3) / (8 / 9)])


def test_table_41_layout() -> None:
    from uvs.dynamics.evaluation import Trial

    trials = [
        Trial("multi-joint", "segment", "mlp", s, {"test": Metrics(*(np.full(7, v),) * 3)}, 1.0)
        for s, v in enumerate((2.0, 3.0, 4.0))
    ]
    text = table_41(trials)
    assert "attempt 3" in text and "Avg" in text
    assert text.splitlines()[-1].split()[-5:] == ["2.00", "3.00", "4.00", "3.00", "1.00"]
