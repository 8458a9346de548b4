"""Saved networks predict with numpy alone; training without torch says how to install it."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import require

from uvs.dynamics.dataset import Dataset, save_dataset
from uvs.dynamics.registry import load_model, make_model, save_model
from uvs.dynamics.samples import Samples
from uvs.robots import wam7

ROBOT = wam7()
HIDDEN = 16
# As if torch were not installed (``sys.modules["torch"] = None`` would break scipy's imports)
BLOCK_TORCH = """
import importlib.abc, sys

class NoTorch(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] == "torch":
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)

sys.meta_path.insert(0, NoTorch())
"""


def _samples(n: int, seed: int) -> Samples:
    rng = np.random.default_rng(seed)
    q, qd, qdd = rng.uniform(-1, 1, (3, n, 7))
    return Samples(q, qd, qdd, np.sin(q) + 0.3 * qdd)


def _network_arrays(inputs: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Random weights in the model file's layout (PyTorch ``state_dict`` names and shapes)."""
    shapes = {
        "hidden.weight": (HIDDEN, inputs),
        "hidden.bias": (HIDDEN,),
        "out.weight": (7, HIDDEN),
        "out.bias": (7,),
        "x_mean": (inputs,),
        "y_mean": (7,),
    }
    arrays = {k: rng.normal(0, 0.5, shape) for k, shape in shapes.items()}
    return arrays | {"x_std": rng.uniform(0.5, 2, inputs), "y_std": rng.uniform(0.5, 2, 7)}


def _hybrid(rng: np.random.Generator):
    model = make_model("hybrid", ROBOT, hidden=HIDDEN)
    model.physics.fit(_samples(300, 0), _samples(10, 1))
    model.weights = _network_arrays(21, rng)
    return model


@pytest.mark.parametrize("kind, inputs", [("mlp", 14), ("mlp_acc", 21), ("hybrid", 21)])
def test_numpy_predictions_equal_the_torch_network(tmp_path, kind: str, inputs: int) -> None:
    torch = require("torch")
    from uvs.dynamics.training import Network

    rng = np.random.default_rng(3)
    net = Network(inputs, HIDDEN, 7)
    net.init(torch.Generator().manual_seed(0))
    for name, values in _network_arrays(inputs, rng).items():
        if name.endswith(("mean", "std")):
            getattr(net, name).copy_(torch.as_tensor(values))
    model = _hybrid(rng) if kind == "hybrid" else make_model(kind, ROBOT, hidden=HIDDEN)
    model.weights = net.arrays()
    model = load_model(save_model(model, tmp_path / kind), ROBOT)  # through the model file
    s = _samples(500, 2)
    x = torch.as_tensor(np.concatenate([s.q, s.qd, s.qdd][: inputs // 7], axis=1))
    with torch.no_grad():
        y = net((x.float() - net.x_mean) / net.x_std) * net.y_std + net.y_mean
    expected = y.double().numpy()
    if kind == "hybrid":
        expected += model.physics.predict(s)
    np.testing.assert_allclose(model.predict(s), expected, rtol=1e-5, atol=1e-5 * expected.std())


def _python_without_torch(code: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", BLOCK_TORCH + code, *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_a_saved_hybrid_predicts_without_torch(tmp_path) -> None:
    model = _hybrid(np.random.default_rng(4))
    path = save_model(model, tmp_path / "hybrid")
    s = _samples(200, 5)
    np.savez(tmp_path / "states.npz", q=s.q, qd=s.qd, qdd=s.qdd)
    code = """
import numpy as np
from uvs.dynamics.registry import load_model
from uvs.dynamics.samples import Samples
from uvs.robots import wam7

states = np.load(sys.argv[2])
tau = load_model(sys.argv[1], wam7()).predict(Samples(states["q"], states["qd"], states["qdd"]))
np.save(sys.argv[3], tau)
assert "torch" not in sys.modules
"""
    result = tmp_path / "tau.npy"
    out = _python_without_torch(code, str(path), str(tmp_path / "states.npz"), str(result))
    assert out.returncode == 0, out.stderr[-2000:]
    np.testing.assert_array_equal(np.load(result), model.predict(s))


def test_cli_evaluates_without_torch_and_asks_for_it_to_train(tmp_path) -> None:
    rng = np.random.default_rng(6)
    t = np.arange(800) / 400.0
    q, qd, tau = rng.normal(0, 0.3, (3, 800, 7))
    data = save_dataset(Dataset("wam7", ROBOT.names, t, q, qd, tau), tmp_path / "d.json")
    model = save_model(_hybrid(rng), tmp_path / "hybrid")
    cli = "from uvs.cli.main import main; sys.exit(main(sys.argv[1:]))"

    evaluated = _python_without_torch(cli, "dynamics", "evaluate", str(model), str(data))
    assert evaluated.returncode == 0, evaluated.stderr[-2000:]
    assert "range-NRMSE" in evaluated.stdout

    args = ("dynamics", "train", str(data), "--model", "mlp", "--out", str(tmp_path / "m"))
    trained = _python_without_torch(cli, *args)
    assert trained.returncode == 2
    assert trained.stderr.count("\n") == 1 and "Traceback" not in trained.stderr
    assert "pip install 'uvs-servo[dynamics]'" in trained.stderr
    assert not (tmp_path / "m.json").exists()
